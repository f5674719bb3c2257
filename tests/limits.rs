//! Every limit of the engine (`fluxcamp::engine::limits::Limit::ALL`) has a diagnostic: a ui
//! case whose campaign breaks it, and which `check` reports with the limit's code on a span.
//! A new limit does not compile here until it has its case.

use fluxcamp::check::{SourceContext, check_with_sources};
use fluxcamp::engine::limits::Limit;
use std::path::Path;

/// The ui case that breaks `limit`, and the code it reports.
fn case(limit: Limit) -> (&'static str, &'static str) {
    match limit {
        Limit::TrendOrder => ("limit_trend_order.camp", "camp::value::out_of_range"),
        Limit::ThermalOrder => ("limit_thermal_order.camp", "camp::value::out_of_range"),
        Limit::ThermalInputs => (
            "thermal_order_too_high.camp",
            "camp::thermal::order_too_high",
        ),
        Limit::LinearSamples => ("step_too_few_samples.camp", "camp::step::too_few_samples"),
        Limit::LinearExcitation => ("step_axis_not_excited.camp", "camp::step::axis_not_excited"),
        Limit::LinearSettle => ("step_settle_too_long.camp", "camp::step::settle_too_long"),
        Limit::OffsetSettle => ("offset_settle_too_long.camp", "camp::step::settle_too_long"),
        Limit::FrequencySegments => (
            "frequency_no_usable_segment.camp",
            "camp::frequency::no_usable_segment",
        ),
        Limit::ProgramLength => ("program_too_long.camp", "camp::program::too_long"),
        Limit::TwinRate => (
            "source_twin_contradicts.camp",
            "camp::source::twin_contradicts",
        ),
    }
}

#[test]
fn every_engine_limit_has_a_diagnostic_on_a_span() {
    let ui = Path::new("tests/ui");
    for limit in Limit::ALL {
        let (file, code) = case(limit);
        let bytes = std::fs::read(ui.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        let checked = check_with_sources(&bytes, &SourceContext::all(ui));
        let found = checked.diagnostics.iter().find(|d| d.code == code);
        let Some(d) = found else {
            panic!(
                "{limit:?}: {file} does not report {code}: {:?}",
                checked.diagnostics
            );
        };
        assert!(checked.has_errors(), "{limit:?}: {code} is an error");
        assert!(
            !d.primary_span().is_empty(),
            "{limit:?}: {code} points at the declaration"
        );
    }
}
