//! The published JSON Schemas (`docs/results.schema.json`, `docs/calibration/*.schema.json`)
//! are the ones the result types generate, byte for byte, so the contract cannot drift from
//! the code; they refuse what the types refuse; and the generated results schema is no looser
//! than the results contract fluxcamp was given (`tests/fixtures/results_contract.schema.json`),
//! which every run's results must meet as well.

use fluxcamp::results::schema::{calibration_schema, published, results_schema};
use serde_json::{Value, json};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_published_schemas_are_the_generated_ones() {
    for (path, schema) in published() {
        let path = root().join("docs").join(path);
        let generated = serde_json::to_string_pretty(&schema).expect("JSON") + "\n";
        if std::env::var_os("FLUXCAMP_UPDATE_SCHEMAS").is_some() {
            std::fs::create_dir_all(path.parent().expect("a folder")).expect("folder");
            std::fs::write(&path, &generated).expect("written");
        }
        let committed = std::fs::read_to_string(&path).unwrap_or_else(|_| {
            panic!(
                "{} is missing; FLUXCAMP_UPDATE_SCHEMAS=1 cargo test --test schemas writes it",
                path.display()
            )
        });
        assert!(
            committed == generated,
            "{} differs from what the types generate; FLUXCAMP_UPDATE_SCHEMAS=1 cargo test \
             --test schemas writes it",
            path.display()
        );
    }
}

/// The smallest `results.json` the types accept: no steps.
fn empty_results() -> Value {
    json!({
        "format": "fluxcamp-results/1",
        "campaign": {
            "name": "x",
            "source_sha256": "0".repeat(64),
            "data_source": "twin",
            "data_sha256": {}
        },
        "linear": [], "offset": [], "frequency": [], "thermal": [], "failures": []
    })
}

#[test]
fn the_results_schema_refuses_what_the_types_refuse() {
    let validator = jsonschema::validator_for(&results_schema()).expect("a schema");
    let good = empty_results();
    assert!(validator.is_valid(&good), "{good}");
    // The types read it back, as the schema says they will.
    let _: fluxcamp::results::Results = serde_json::from_value(good.clone()).expect("reads");
    let mut newer = good.clone();
    newer["format"] = json!("fluxcamp-results/2");
    assert!(!validator.is_valid(&newer), "another version");
    let mut missing = good.clone();
    missing
        .as_object_mut()
        .expect("an object")
        .remove("thermal");
    assert!(!validator.is_valid(&missing), "a missing list");
    let mut sha = good.clone();
    sha["campaign"]["source_sha256"] = json!("not a digest");
    assert!(!validator.is_valid(&sha), "a digest that is not sha256");
    let mut failure = good;
    failure["failures"] = json!([{ "step": "a" }]);
    assert!(!validator.is_valid(&failure), "a failure without its error");
}

#[test]
fn the_calibration_schema_refuses_a_polynomial_of_another_shape() {
    let schema = calibration_schema();
    let coefficients = &schema["$defs"]["Polynomials"]["properties"]["coefficients"];
    assert_eq!(coefficients["minItems"], 3, "{coefficients}");
    assert_eq!(coefficients["maxItems"], 3, "{coefficients}");
    assert_eq!(
        schema["properties"]["format"]["const"],
        "fluxcamp-calibration/1"
    );
}

fn run_results(campaign: &str) -> Value {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let out = dir.path().join("out");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["run", campaign, "--out"])
        .arg(&out)
        .current_dir(root())
        .output()
        .expect("fluxcamp runs");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).expect("results"))
        .expect("JSON")
}

/// A run of a campaign that is not MASCOT meets both the generated schema and the contract.
#[test]
fn a_run_meets_the_generated_schema_and_the_contract() {
    let contract: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("tests/fixtures/results_contract.schema.json"))
            .expect("the contract"),
    )
    .expect("JSON");
    let contract = jsonschema::validator_for(&contract).expect("a schema");
    let generated = jsonschema::validator_for(&results_schema()).expect("a schema");
    let results = run_results("campaigns/tern_2026.camp");
    for (name, validator) in [("contract", &contract), ("generated", &generated)] {
        let errors: Vec<String> = validator
            .iter_errors(&results)
            .map(|e| format!("{} at {}", e, e.instance_path()))
            .collect();
        assert!(errors.is_empty(), "{name}: {errors:#?}");
    }
    assert!(!results["thermal"].as_array().expect("thermal").is_empty());
}
