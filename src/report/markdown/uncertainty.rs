//! The closing chapter on the parts of the uncertainty: the facility's declared errors; every
//! step's 1σ in its three parts (statistical, reproducibility, systematic) and their total;
//! and, beside the statistical 1σ the design and the noise model predict, the 1σ a step's own
//! residuals give (for frequency steps, which have no residual 1σ, the measured spread).

use std::fmt::Write;

use crate::plan::facility::{DeclaredError, FacilityPlan};
use crate::results::Results;

/// Three values in the report's scientific format.
fn three(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| crate::report::format::scientific(*v, 1))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The numbers of `value[key]`, where it holds three.
fn numbers(value: &serde_json::Value, key: &str) -> Option<Vec<f64>> {
    let items = value.get(key)?.as_array()?;
    let v: Vec<f64> = items.iter().filter_map(serde_json::Value::as_f64).collect();
    (v.len() == 3).then_some(v)
}

/// Whether the chapter has anything to say: the run has a noise model or a facility budget.
pub(super) fn has_chapter(results: &Results, facility: Option<&FacilityPlan>) -> bool {
    results.noise_model.is_some() || facility.is_some()
}

/// A declared facility error's value as the campaign would write it.
fn declared_value(d: &DeclaredError) -> String {
    let (scale, unit) = match d.unit.as_str() {
        "1" => (1e6, " ppm"),
        "deg" => (3600.0, " arcsec"),
        other => (1.0, if other == "°C" { " °C" } else { "" }),
    };
    d.values
        .iter()
        .map(|v| format!("{}{unit}", (v * scale * 1e3).round() / 1e3))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The facility's declared errors, one row each, with their sources.
fn facility_table(out: &mut String, facility: &FacilityPlan) {
    let _ = writeln!(
        out,
        "The facility's own errors, as the campaign declares them (`facility_uncertainty`): each is one draw for every run of the campaign, so it does not shrink with more runs, a thermal fit takes it through all its inputs together, and a change between two runs of the campaign does not see it.\n"
    );
    let _ = writeln!(out, "| Error | 1σ | Source |\n| --- | --- | --- |");
    for d in &facility.declared {
        let source = match (&d.source, d.assumed) {
            (Some(s), true) => format!("assumed: {}", super::common::cell(s)),
            (Some(s), false) => super::common::cell(s),
            (None, _) => "not stated".to_owned(),
        };
        let _ = writeln!(out, "| `{}` | {} | {source} |", d.name, declared_value(d));
    }
    let _ = writeln!(out);
}

/// The three numbers of `part[key]`, where the part has them.
fn part_numbers(part: Option<&serde_json::Value>, key: &str) -> Option<Vec<f64>> {
    numbers(part?, key)
}

/// One table of a quantity's parts per step: statistical, reproducibility, systematic, total.
fn parts_table(out: &mut String, what: &str, rows: &[(&str, [Option<Vec<f64>>; 4])]) {
    if rows
        .iter()
        .all(|(_, parts)| parts.iter().all(Option::is_none))
    {
        return;
    }
    let _ = writeln!(
        out,
        "| Step | {what} statistical | reproducibility | systematic | total |\n| --- | --- | --- | --- | --- |"
    );
    for (id, parts) in rows {
        let cells: Vec<String> = parts
            .iter()
            .map(|p| p.as_ref().map_or_else(|| "–".to_owned(), |v| three(v)))
            .collect();
        let _ = writeln!(out, "| `{id}` | {} |", cells.join(" | "));
    }
    let _ = writeln!(out);
}

/// Every step's 1σ in its parts, per quantity.
fn parts_tables(out: &mut String, results: &Results) {
    let _ = if results.noise_model.is_some() {
        writeln!(
            out,
            "Every 1σ in its three parts and their total (`statistical`, `reproducibility`, `systematic` and `total` in `results.json`, under the same names): the noise of the run through its design; each run's own departure of σ and ξ from the instrument's polynomials (the noise model's run scatter); the facility's errors, propagated through each step's own fit (docs/uncertainty.md).\n"
        )
    } else {
        writeln!(
            out,
            "Every 1σ in its three parts and their total (`statistical`, `reproducibility`, `systematic` and `total` in `results.json`, under the same names). The campaign declares no noise model, so the statistical part is each fit's own residual-based 1σ (`\"basis\": \"residuals\"`), which correlated noise makes too small; the reproducibility part is what the data show: the scatter of the repeated runs about their thermal fit, less their statistical part, for every input of that fit; the systematic part is the facility's errors, propagated through each step's own fit (docs/uncertainty.md).\n"
        )
    };
    let linear = |key: &str| -> Vec<(&str, [Option<Vec<f64>>; 4])> {
        results
            .linear
            .iter()
            .map(|r| {
                (
                    r.id.as_str(),
                    [
                        part_numbers(r.statistical.as_ref(), key),
                        part_numbers(r.parts.reproducibility.as_ref(), key),
                        part_numbers(r.parts.systematic.as_ref(), key),
                        part_numbers(r.total.as_ref(), key),
                    ],
                )
            })
            .collect()
    };
    parts_table(out, "σ", &linear("sigma_std"));
    parts_table(out, "ξ \\[deg\\]", &linear("misalignment_std_deg"));
    parts_table(out, "λ μ ν \\[deg\\]", &linear("rotation_angles_std_deg"));
    let frequency: Vec<(&str, [Option<Vec<f64>>; 4])> = results
        .frequency
        .iter()
        .map(|r| {
            let key = "fs_error_std_hz";
            (
                r.id.as_str(),
                [
                    part_numbers(r.statistical.as_ref(), key),
                    part_numbers(r.parts.reproducibility.as_ref(), key),
                    part_numbers(r.parts.systematic.as_ref(), key),
                    part_numbers(r.total.as_ref(), key),
                ],
            )
        })
        .collect();
    parts_table(out, "f_s \\[Hz\\]", &frequency);
    // A thermal fit's slopes, per polynomial.
    for t in &results.thermal {
        let slopes = |part: Option<&serde_json::Value>, q: &str| -> Option<Vec<f64>> {
            let axes = part?.get("coefficient_std")?.get(q)?.as_array()?;
            let v: Vec<f64> = axes
                .iter()
                .filter_map(|a| a.get(1).and_then(serde_json::Value::as_f64))
                .collect();
            (v.len() == 3).then_some(v)
        };
        let names = [
            "sigma",
            "misalignment_deg",
            "b_or_ent",
            "b_off_ent",
            "f3db_hz",
        ];
        let rows: Vec<(String, [Option<Vec<f64>>; 4])> = names
            .iter()
            .filter_map(|q| {
                let parts = [
                    slopes(t.statistical.as_ref(), q),
                    slopes(t.parts.reproducibility.as_ref(), q),
                    slopes(t.parts.systematic.as_ref(), q),
                    slopes(t.total.as_ref(), q),
                ];
                parts
                    .iter()
                    .any(Option::is_some)
                    .then(|| (format!("{} {q}", t.id), parts))
            })
            .collect();
        let rows: Vec<(&str, [Option<Vec<f64>>; 4])> =
            rows.iter().map(|(n, p)| (n.as_str(), p.clone())).collect();
        parts_table(out, "slope per °C", &rows);
    }
}

/// The chapter's body.
pub(super) fn uncertainty_chapter(
    out: &mut String,
    results: &Results,
    facility: Option<&FacilityPlan>,
) {
    if let Some(facility) = facility {
        facility_table(out, facility);
    }
    parts_tables(out, results);
    if results.noise_model.is_none() {
        return;
    }
    let from = results
        .noise_model
        .as_ref()
        .and_then(|n| n.get("from"))
        .and_then(serde_json::Value::as_str)
        .unwrap_or("the run's noise model");
    let _ = writeln!(
        out,
        "Each linear step's 1σ of σ and ξ comes in two kinds. **From the residuals**: the covariance of `Φ` from this run's fit residuals, taken as white, as `results.json`'s `sigma_std` gives it; where the model's error (the sensor's nonlinearity) dominates the residuals, it is systematic and the same in every run. **Statistical**: what the noise does, predicted from the step's design and the noise model of {from}, as `fluxcamp plan --predict` gives it before the campaign (`statistical` in `results.json`); repeating the run shows it. The first is larger where the model's error dominates, the second where the noise is correlated, which the residuals taken as white do not see.\n"
    );
    let _ = writeln!(
        out,
        "| Step | σ 1σ from the residuals (x y z) | σ 1σ statistical (x y z) | ξ 1σ from the residuals \\[deg\\] | ξ 1σ statistical \\[deg\\] |\n| --- | --- | --- | --- | --- |"
    );
    for r in &results.linear {
        let Some(statistical) = &r.statistical else {
            continue;
        };
        let dash = || "–".to_owned();
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} |",
            r.id,
            r.sigma_std.map_or_else(dash, |v| three(&v)),
            numbers(statistical, "sigma_std").map_or_else(dash, |v| three(&v)),
            r.misalignment_std_deg.map_or_else(dash, |v| three(&v)),
            numbers(statistical, "misalignment_std_deg").map_or_else(dash, |v| three(&v)),
        );
    }
    let _ = writeln!(out);
    if results.offset.iter().any(|r| r.statistical.is_some()) {
        let _ = writeln!(
            out,
            "The offsets' standard error from the positions' scatter, taken as white, beside their statistical 1σ (the 1/f part, each visit's turn disturbance and the drift):\n"
        );
        let _ = writeln!(
            out,
            "| Step | B_off standard error \\[enT\\] | B_off 1σ statistical \\[enT\\] |\n| --- | --- | --- |"
        );
        for r in &results.offset {
            let Some(statistical) = &r.statistical else {
                continue;
            };
            let _ = writeln!(
                out,
                "| `{}` | {} | {} |",
                r.id,
                three(&r.offset_sem_ent),
                numbers(statistical, "offset_sem_ent")
                    .map_or_else(|| "–".to_owned(), |v| three(&v)),
            );
        }
        let _ = writeln!(out);
    }
    if results.frequency.iter().any(|r| r.statistical.is_some()) {
        let _ = writeln!(
            out,
            "A frequency step's residuals give no 1σ of its own. Its segments' spread of `f_s` is measured, beside the spread its noise predicts, and the statistical 1σ of `f_s` and of the corner follow from the design, the corner's from the amplitudes it is found from.\n"
        );
        let _ = writeln!(
            out,
            "| Step | spread of the segments' f_s measured \\[Hz\\] | predicted \\[Hz\\] | f_s 1σ statistical \\[Hz\\] | f_3dB \\[Hz\\] | f_3dB 1σ statistical \\[Hz\\] |\n| --- | --- | --- | --- | --- | --- |"
        );
        for r in &results.frequency {
            let Some(statistical) = &r.statistical else {
                continue;
            };
            let of = |key| numbers(statistical, key).map_or_else(|| "–".to_owned(), |v| three(&v));
            let _ = writeln!(
                out,
                "| `{}` | {} | {} | {} | {} | {} |",
                r.id,
                r.fs_std_hz
                    .iter()
                    .map(|v| v.map_or_else(
                        || "–".to_owned(),
                        |v| crate::report::format::scientific(v, 1)
                    ))
                    .collect::<Vec<_>>()
                    .join(" "),
                of("fs_std_hz"),
                of("fs_error_std_hz"),
                r.f3db_hz
                    .iter()
                    .map(|v| v
                        .map_or_else(|| "–".to_owned(), |v| crate::report::format::fixed(v, 3)))
                    .collect::<Vec<_>>()
                    .join(" "),
                of("f3db_std_hz"),
            );
        }
        let _ = writeln!(out);
    }
}
