//! The prediction of `plan --predict` as text: the noise model, then each step's predicted 1σ
//! in its parts and their total, and the steps that have none, with why.

use std::io::Write;

/// The 1σ under `part` of the quantities a line shows, as `σ 1.2e-6 … ξ … deg`.
fn quantities_of(part: &serde_json::Value) -> String {
    const SHOWN: &[(&str, &str, &str)] = &[
        ("sigma_std", "σ", ""),
        ("misalignment_std_deg", "ξ", " deg"),
        ("rotation_angles_std_deg", "λμν", " deg"),
        ("offset_sem_ent", "B_off", " enT"),
        ("fs_error_std_hz", "f_s", " Hz"),
        ("f3db_std_hz", "f_3dB", " Hz"),
        ("mean_sensor_temperature_std_c", "T", " °C"),
    ];
    let three = |v: &serde_json::Value| -> Option<String> {
        let items = v.as_array()?;
        let numbers: Option<Vec<String>> = items
            .iter()
            .map(|x| x.as_f64().map(|x| format!("{x:.1e}")))
            .collect();
        Some(numbers?.join(" "))
    };
    let mut shown: Vec<String> = Vec::new();
    for (key, symbol, unit) in SHOWN {
        let Some(value) = part.get(*key) else {
            continue;
        };
        if let Some(t) = three(value) {
            shown.push(format!("{symbol} {t}{unit}"));
        } else if let Some(x) = value.as_f64() {
            shown.push(format!("{symbol} {x:.1e}{unit}"));
        }
    }
    if let Some(polynomials) = part.get("coefficient_std").and_then(|c| c.as_object()) {
        for (quantity, axes) in polynomials {
            let slopes: Vec<String> = axes
                .as_array()
                .into_iter()
                .flatten()
                .map(|c| {
                    c.get(1)
                        .and_then(serde_json::Value::as_f64)
                        .map_or("–".into(), |s| format!("{s:.1e}"))
                })
                .collect();
            shown.push(format!("{quantity} slope {}", slopes.join(" ")));
        }
    }
    shown.join("  ")
}

/// A predicted step's reproducibility and systematic parts and its total, a line each.
fn write_parts(
    out: &mut dyn Write,
    step: &crate::plan::predict::StepPrediction,
) -> std::io::Result<()> {
    let parts = [
        ("reproducibility", step.parts.reproducibility.as_ref()),
        ("systematic", step.parts.systematic.as_ref()),
        ("total", step.total.as_ref()),
    ];
    if step.parts.reproducibility.is_none() && step.parts.systematic.is_none() {
        return Ok(());
    }
    for (name, part) in parts {
        if let Some(part) = part {
            let shown = quantities_of(part);
            if !shown.is_empty() {
                writeln!(out, "  {:<22}   {name:<15} {shown}", "")?;
            }
        }
    }
    Ok(())
}

/// The prediction as text: the noise model, then one line per step with its predicted
/// statistical 1σ, its reproducibility and systematic parts and the total beneath, and the
/// steps that have none, with why.
pub fn write_prediction(
    out: &mut dyn Write,
    prediction: &crate::plan::predict::Prediction,
) -> std::io::Result<()> {
    use crate::plan::predict::Predicted;
    let noise = &prediction.noise;
    writeln!(
        out,
        "predicted statistical 1σ (noise model from {}):",
        prediction.noise_source
    )?;
    writeln!(
        out,
        "  white {} enT, 1/f corner {} Hz, field-dependent [{}] enT at {} nT (∝ |B|^{}, over {} s), drift {}",
        noise.white_ent,
        noise.pink_corner_hz,
        noise.field_ent.map(|v| v.to_string()).join(", "),
        noise.field_reference_nt,
        noise.field_exponent,
        noise.field_correlation_s,
        if noise.drift.is_empty() {
            "none".to_owned()
        } else {
            noise
                .drift
                .iter()
                .map(|d| format!("{:.3} nT over {:.0} min", d.amplitude_nt, d.period_s / 60.0))
                .collect::<Vec<_>>()
                .join(" + ")
        }
    )?;
    let e = |v: &[f64; 3]| v.map(|x| format!("{x:.1e}")).join(" ");
    // An axis that will not see the field has no value: "–".
    let seen = |v: &[Option<f64>; 3]| {
        v.map(|x| x.map_or_else(|| "–".to_owned(), |x| format!("{x:.1e}")))
            .join(" ")
    };
    let mut skipped: Vec<(&str, &str)> = Vec::new();
    for step in &prediction.steps {
        match (&step.predicted, &step.not_predicted) {
            (Some(Predicted::Linear(p)), _) => {
                writeln!(
                    out,
                    "  {:<22} σ {}  ξ {} deg{}  B^or {} enT  ({} samples{})",
                    step.id,
                    e(&p.sigma_std),
                    e(&p.misalignment_std_deg),
                    p.rotation_angles_std_deg
                        .map(|r| format!("  λμν {} deg", e(&r)))
                        .unwrap_or_default(),
                    e(&p.b_or_mean_std_ent),
                    p.samples_used,
                    p.sensor_temperature_c
                        .map(|t| format!(
                            ", Φ of the twin at {:.1} °C",
                            (t * 10.0).round() / 10.0 + 0.0
                        ))
                        .unwrap_or_default()
                )?;
            }
            (Some(Predicted::Offset(p)), _) => {
                writeln!(
                    out,
                    "  {:<22} B_off {} enT  B_res {} enT  ({} samples per pair)",
                    step.id,
                    e(&p.offset_sem_ent),
                    e(&p.residual_std_ent),
                    p.samples_used.map(|n| n.to_string()).join("/")
                )?;
            }
            (Some(Predicted::Frequency(p)), _) => {
                // The amplitudes' largest 1σ per axis, over the segments predicted.
                let predicted: Vec<[f64; 3]> =
                    p.amplitudes_std.iter().filter_map(|a| a.ent).collect();
                let largest = [0, 1, 2].map(|a| predicted.iter().map(|v| v[a]).fold(0.0, f64::max));
                writeln!(
                    out,
                    "  {:<22} f_s {} Hz, segments spread by {} Hz{}  amplitudes to {} enT  ({} segments, {} of {} amplitudes, at {:.6} Hz)",
                    step.id,
                    seen(&p.fs_error_std_hz),
                    seen(&p.fs_std_hz),
                    p.f3db_std_hz
                        .map(|f| format!("  f_3dB {} Hz", seen(&f)))
                        .unwrap_or_default(),
                    e(&largest),
                    p.segments_used.map(|n| n.to_string()).join("/"),
                    predicted.len(),
                    p.amplitudes_std.len(),
                    p.rate_hz
                )?;
            }
            (Some(Predicted::Thermal(p)), _) => {
                let parts: Vec<String> = p
                    .coefficient_std
                    .iter()
                    .map(|(quantity, axes)| {
                        let slopes: Vec<String> = axes
                            .iter()
                            .map(|c| format!("{:.1e}", c.get(1).copied().unwrap_or(f64::NAN)))
                            .collect();
                        format!("{quantity} {}", slopes.join(" "))
                    })
                    .collect();
                writeln!(
                    out,
                    "  {:<22} slope per °C: {}  ({} inputs, {:.1} to {:.1} °C{})",
                    step.id,
                    parts.join("  "),
                    p.temperatures_c.len(),
                    p.temperatures_c
                        .iter()
                        .copied()
                        .fold(f64::INFINITY, f64::min),
                    p.temperatures_c
                        .iter()
                        .copied()
                        .fold(f64::NEG_INFINITY, f64::max),
                    if step.parts.reproducibility.is_some() {
                        ", the run scatter apart"
                    } else {
                        ""
                    }
                )?;
            }
            (None, Some(why)) => skipped.push((&step.id, why)),
            (None, None) => {}
        }
        write_parts(out, step)?;
    }
    let mut reasons: Vec<&str> = Vec::new();
    for (_, why) in &skipped {
        if !reasons.contains(why) {
            reasons.push(why);
        }
    }
    for reason in reasons {
        let ids: Vec<&str> = skipped
            .iter()
            .filter(|(_, why)| *why == reason)
            .map(|(id, _)| *id)
            .collect();
        writeln!(out, "  {} ({}): {reason}", ids.len(), ids.join(", "))?;
    }
    Ok(())
}
