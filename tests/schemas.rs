//! The published JSON Schemas (`docs/results.schema.json`, `docs/calibration/*.schema.json`)
//! are the ones the result types generate, byte for byte, so the contract cannot drift from
//! the code, and they refuse what the types refuse. That the results of both campaigns meet
//! the generated schema and the results contract fluxcamp was given
//! (`tests/fixtures/results_contract.schema.json`) is held by `tests/calibration_files.rs`.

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

/// A calibration file's schema is closed: a key its format does not define, at the top, in its
/// provenance or among its parameters, is refused (a misspelt `conversion_nt_per_cont` would
/// otherwise pass while the loader takes the default); a map such as `units` stays open.
#[test]
fn a_calibration_file_with_a_key_of_no_format_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_fluxcamp"))
        .args(["run", "campaigns/tern_2026.camp", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let read = |name: &str| -> Value {
        let text = std::fs::read_to_string(dir.path().join(name)).unwrap();
        serde_json::to_value(toml::from_str::<toml::Value>(&text).unwrap()).unwrap()
    };
    let schema_of = |path: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(root().join(path)).unwrap()).unwrap()
    };
    for (file, schema) in [
        (
            "parameters/lin_m20.toml",
            "docs/calibration/linear.schema.json",
        ),
        (
            "calibration.toml",
            "docs/calibration/calibration.schema.json",
        ),
    ] {
        let validator = jsonschema::validator_for(&schema_of(schema)).unwrap();
        let good = read(file);
        assert!(validator.is_valid(&good), "{file}");
        for pointer in ["", "/provenance", "/validity"] {
            let mut bad = good.clone();
            bad.pointer_mut(pointer)
                .unwrap()
                .as_object_mut()
                .unwrap()
                .insert("conversion_nt_per_cont".into(), json!(0.25));
            assert!(
                !validator.is_valid(&bad),
                "{file}: an unknown key at `{pointer}`"
            );
        }
        let mut unit = good.clone();
        unit["units"]
            .as_object_mut()
            .unwrap()
            .insert("anything".into(), json!("nT"));
        assert!(validator.is_valid(&unit), "{file}: units is a map");
    }
    let validator =
        jsonschema::validator_for(&schema_of("docs/calibration/linear.schema.json")).unwrap();
    let mut bad = read("parameters/lin_m20.toml");
    bad["parameters"]["sigmaa"] = json!([1.0, 1.0, 1.0]);
    assert!(!validator.is_valid(&bad), "an unknown parameter");
}
