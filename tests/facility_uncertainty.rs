//! The facility's declared errors: the `facility_uncertainty` block is read in base units with
//! the source of each number, refused where a value is negative or too large to propagate,
//! and reaches the plan as the budget every step's systematic part is propagated from.

use fluxcamp::check::check_str;
use fluxcamp::diagnostic::Severity;

const HEADER: &str = "campaign \"f\" { source twin 't.twin.toml' }\n";

fn plan_of(block: &str) -> fluxcamp::plan::Plan {
    let checked = check_str(&format!("{HEADER}{block}"));
    let errors: Vec<&str> = checked
        .diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| d.code)
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
    fluxcamp::plan::lower(&checked.campaign.expect("a campaign")).expect("plans")
}

#[test]
fn each_error_is_read_in_base_units_with_its_source() {
    let plan = plan_of(
        "facility_uncertainty {\n\
         coil_constant 100 ppm 0.02 % 50 ppm source \"certificate MR-IGEP-TR-1009\"\n\
         coil_orthogonality 30 arcsec assumed \"Nurmijärvi: axes < 1′, as 2σ\"\n\
         alignment 1 arcmin 2 arcmin 0.01 deg\n\
         thermometer 0.1 °C assumed \"a calibrated thermometer\"\n\
         timing 1 ppm\n\
         }\n",
    );
    let facility = plan.facility.expect("declared");
    let b = facility.budget;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-12);
    assert!(close(b.coil_constant[0], 1e-4) && close(b.coil_constant[1], 2e-4));
    assert!(close(b.coil_constant[2], 5e-5));
    // One value stands for all three pairs.
    assert!(
        b.coil_orthogonality_deg
            .iter()
            .all(|v| close(*v, 30.0 / 3600.0))
    );
    assert!(close(b.alignment_deg[0], 1.0 / 60.0) && close(b.alignment_deg[2], 0.01));
    assert!(close(b.thermometer_c, 0.1) && close(b.timing, 1e-6));
    let names: Vec<&str> = facility.declared.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "coil_constant",
            "coil_orthogonality",
            "alignment",
            "thermometer",
            "timing"
        ]
    );
    assert_eq!(
        facility.declared[0].source.as_deref(),
        Some("certificate MR-IGEP-TR-1009")
    );
    assert!(!facility.declared[0].assumed && facility.declared[1].assumed);
    assert!(facility.declared[2].source.is_none());
}

#[test]
fn a_campaign_without_the_block_has_no_facility_budget() {
    assert!(plan_of("").facility.is_none());
}

fn codes(block: &str) -> Vec<(&'static str, Severity)> {
    check_str(&format!("{HEADER}{block}"))
        .diagnostics
        .iter()
        .map(|d| (d.code, d.severity))
        .collect()
}

#[test]
fn a_value_without_its_source_is_warned_of_and_impossible_values_refused() {
    assert_eq!(
        codes("facility_uncertainty { timing 1 ppm }\n"),
        [("camp::facility::no_source", Severity::Warning)]
    );
    for bad in [
        "coil_constant -100 ppm source \"x\"",
        "coil_constant 2 % source \"x\"",
        "alignment 2 deg source \"x\"",
        "thermometer 20 °C source \"x\"",
    ] {
        let found = codes(&format!("facility_uncertainty {{ {bad} }}\n"));
        assert!(
            found.contains(&("camp::value::out_of_range", Severity::Error)),
            "{bad}: {found:?}"
        );
    }
    // A ratio needs its unit, and an angle is not a ratio.
    assert!(
        codes("facility_uncertainty { coil_constant 0.0001 source \"x\" }\n")
            .iter()
            .any(|(c, _)| *c == "camp::unit::missing")
    );
    assert!(
        codes("facility_uncertainty { coil_constant 10 arcsec source \"x\" }\n")
            .iter()
            .any(|(c, _)| *c == "camp::unit::wrong_dimension")
    );
    // `source` alone says nothing, and a second block is one too many.
    assert!(
        codes("facility_uncertainty { source \"x\" }\n")
            .iter()
            .any(|(c, s)| *c == "camp::syntax::unexpected_value" && *s == Severity::Error)
    );
    let twice = "facility_uncertainty { timing 1 ppm source \"x\" }\n".repeat(2);
    assert!(codes(&twice).iter().any(|(_, s)| *s == Severity::Error));
}
