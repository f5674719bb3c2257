//! The closing chapter on the two kinds of uncertainty: for every step, the 1σ its own
//! residuals give beside the statistical 1σ the design and the noise model predict; for
//! frequency steps, which have no residual 1σ, the measured spread beside the predicted one.

use std::fmt::Write;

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

/// Whether the chapter has anything to say: the run has a noise model.
pub(super) fn has_chapter(results: &Results) -> bool {
    results.noise_model.is_some()
}

/// The chapter's body.
pub(super) fn uncertainty_chapter(out: &mut String, results: &Results) {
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
                three(&r.fs_std_hz),
                of("fs_std_hz"),
                of("fs_error_std_hz"),
                r.f3db_hz
                    .iter()
                    .map(|v| crate::report::format::fixed(*v, 3))
                    .collect::<Vec<_>>()
                    .join(" "),
                of("f3db_std_hz"),
            );
        }
        let _ = writeln!(out);
    }
}
