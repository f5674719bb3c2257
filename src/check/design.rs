//! Design diagnostics: what a campaign's programs will fail to measure well, found from the
//! design alone before anyone enters the hall. These need no noise model (`plan --predict`
//! adds the ones that do): a frequency program whose frequencies alias onto 0 Hz, where no
//! sampling frequency can be fitted, or onto each other, where the samples alone cannot tell
//! the two segments apart; a linear program whose field on an axis follows the offset's trend
//! in time, so that the fit can barely tell the axis's response from the offset's drift.

use std::collections::BTreeMap;

use crate::data::twin::TwinTruth;
use crate::diagnostic::Diagnostic;
use crate::engine::limits::{FREQUENCY_SETTLE_S, SegmentLimit, segment_limit};
use crate::plan::predict::{Predicted, Prediction};
use crate::plan::{Plan, PlannedKind};
use crate::syntax::{Campaign, ProgramKind, StepKind};

/// Where the samples put a frequency `f_hz` at `rate_hz`: its alias in 0 … rate/2 \[Hz\].
fn alias_hz(f_hz: f64, rate_hz: f64) -> f64 {
    let mu = f_hz / rate_hz;
    (mu - mu.round()).abs() * rate_hz
}

/// The largest variance inflation of a coil axis's field against the offset and its trend that
/// a linear design may have before `check` warns: beyond it the 1σ of `Φ`'s column for that
/// axis is more than twice what the same levels give when they step about zero, so the same
/// result would take more than four times the facility time.
pub const MAX_FIELD_INFLATION: f64 = 4.0;

/// Checks every program a frequency step analyses, once per program, and every linear step's
/// design, once per program and trend.
pub fn check_design(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    check_excitation(c, diags);
    check_frequency_programs(c, diags);
}

/// Linear steps whose program's field on a coil axis follows the offset's trend in time
/// ([`MAX_FIELD_INFLATION`]): the design the analysis will take, as `plan --predict` builds it,
/// whatever the noise. Only for a campaign without errors, which the plan can be made from.
fn check_excitation(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    use crate::plan::PlannedKind;
    if diags
        .iter()
        .any(|d| d.severity == crate::diagnostic::Severity::Error)
    {
        return;
    }
    let Ok(plan) = crate::plan::lower(c) else {
        return;
    };
    // (program, trend order) already judged.
    let mut seen: Vec<(String, usize)> = Vec::new();
    for planned in &plan.steps {
        let PlannedKind::Linear { files, options, .. } = &planned.kind else {
            continue;
        };
        // Each step at its mode's rate, or the instrument's.
        let Some(rate_hz) = planned.part.sample_rate_hz else {
            continue;
        };
        let Some(step) = c.steps.iter().find(|s| s.name.value == planned.id) else {
            continue;
        };
        // Every run's recording and data row.
        let runs: Option<Vec<_>> = files
            .iter()
            .map(|file| {
                Some((
                    plan.recordings
                        .recordings
                        .iter()
                        .find(|r| &r.file == file)?,
                    c.days
                        .iter()
                        .flat_map(|d| &d.rows)
                        .find(|r| &r.file.value == file)?,
                ))
            })
            .collect();
        let Some(runs) = runs else {
            continue;
        };
        let Some(&(_, row)) = runs.first() else {
            continue;
        };
        let programs: Vec<&str> = runs.iter().map(|(_, r)| r.program.value.as_str()).collect();
        let key = (programs.join(" "), options.trend_order);
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let designs: Vec<_> = runs
            .iter()
            .map(|(recording, _)| {
                crate::plan::predict::linear_design(
                    &recording.program,
                    rate_hz,
                    options.settle_s,
                    options.step_tolerance_nt,
                    recording.start_s,
                )
            })
            .collect();
        let Some(inflation) =
            crate::engine::predict::field_inflation_runs(&designs, options.trend_order)
        else {
            continue;
        };
        let weak: Vec<usize> = (0..3)
            .filter(|&a| inflation[a] > MAX_FIELD_INFLATION)
            .collect();
        if weak.is_empty() {
            continue;
        }
        let axes = ["X_c", "Y_c", "Z_c"];
        let named: Vec<&str> = weak.iter().map(|&a| axes[a]).collect();
        let mut d = Diagnostic::warning(
            "camp::design::weak_excitation",
            format!(
                "`{}`'s {} {} barely excites {} apart from the offset's trend: the fit can \
                 hardly tell the response to {} from the offset's drift",
                planned.id,
                if programs.len() == 1 { "program" } else { "programs" },
                programs.join(", "),
                match named.split_last() {
                    Some((last, [])) => last.to_string(),
                    Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
                    None => String::new(),
                },
                if weak.len() == 1 { "it" } else { "them" }
            ),
        )
        .label(
            step.name.span,
            weak.iter()
                .map(|&a| {
                    format!(
                        "{}: the 1σ of Φ's {} column is {:.1} times what the same field gives apart from the trend",
                        axes[a],
                        axes[a],
                        inflation[a].sqrt()
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
        );
        if let Some(levels) = c
            .program(&row.program.value)
            .and_then(|p| p.levels.as_ref())
        {
            d = d.label(levels.span, "the levels, in the order played");
        }
        let worst = weak.iter().map(|&a| inflation[a]).fold(0.0, f64::max);
        diags.push(d.help(format!(
            "the offset's trend is a polynomial of order {} in time, and a field that stays on \
             one side of zero through the run looks like it: reaching the same 1σ would take \
             {worst:.1} times the dwell. Apply every level with both signs (±), or a zero field \
             between the levels, so the field steps about zero; or fit a lower trend order \
             (`offset_trend order`)",
            options.trend_order
        )));
    }
}

/// Checks every program a frequency step analyses, once per program.
fn check_frequency_programs(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    let Some(instrument) = c.instrument.as_ref() else {
        return;
    };
    // Each program once for each settle and rate a step analyses it with.
    let mut seen: Vec<(&str, u64, u64)> = Vec::new();
    for step in &c.steps {
        let (StepKind::Frequency(settings), Some(file)) = (&step.kind, step.kind.file()) else {
            continue;
        };
        // The step's mode's rate, or the instrument's.
        let Some(rate) = instrument
            .rate_of(&step.part)
            .filter(|r| r.is_finite() && *r > 0.0)
        else {
            continue;
        };
        let Some(program) = c.program_of_file(&file.value) else {
            continue;
        };
        let settle_s = settings
            .settle
            .as_ref()
            .map_or(FREQUENCY_SETTLE_S, |q| q.value.value);
        let key = (
            program.name.value.as_str(),
            settle_s.to_bits(),
            rate.to_bits(),
        );
        if program.kind.value != ProgramKind::Frequency || seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let Some(dwell) = program.dwell.as_ref() else {
            continue;
        };
        let used_s = dwell.value.value - settle_s;
        if used_s <= 0.0 {
            continue;
        }
        let samples = (used_s * rate + 1e-9).floor() as usize;
        let limits: Vec<Option<SegmentLimit>> = program
            .frequencies
            .iter()
            .map(|f| segment_limit(f.value.value, rate, samples))
            .collect();
        // With no usable frequency at all, `camp::frequency::no_usable_segment` says so.
        if limits.iter().all(Option::is_some) {
            continue;
        }
        let near_zero: Vec<usize> = limits
            .iter()
            .enumerate()
            .filter(|(_, l)| matches!(l, Some(SegmentLimit::NearMultipleOfRate { .. })))
            .map(|(i, _)| i)
            .collect();
        if !near_zero.is_empty() {
            let mut d = Diagnostic::note(
                "camp::design::alias_to_zero",
                format!(
                    "{} of {}'s frequencies alias to within a few cycles of 0 Hz at {rate} Hz: \
                     the analysis cannot fit the sampling frequency to them",
                    near_zero.len(),
                    program.name.value
                ),
            );
            for &i in &near_zero {
                let f = &program.frequencies[i];
                let alias = alias_hz(f.value.value, rate);
                d = d.label(
                    f.span,
                    format!(
                        "{} Hz aliases to {alias:.3} Hz: {:.2} cycles in {used_s} s",
                        f.value.value,
                        alias * used_s
                    ),
                );
            }
            diags.push(d.label(file.span, "analysed here").help(format!(
                "their amplitudes are still measured, and excluded from f_s and the corner; a \
                 frequency gives f_s once its alias makes {} cycles in a segment, {:.3} Hz from \
                 any multiple of {rate} Hz",
                crate::engine::limits::MIN_CYCLES,
                crate::engine::limits::MIN_CYCLES / used_s
            )));
        }
        // Usable frequencies whose alias lies within one cycle per segment of a lower one's.
        let usable: Vec<usize> = (0..limits.len()).filter(|i| limits[*i].is_none()).collect();
        let value = |i: usize| program.frequencies[i].value.value;
        let shared: Vec<(usize, usize)> = usable
            .iter()
            .filter_map(|&i| {
                usable
                    .iter()
                    .filter(|&&j| {
                        value(j) < value(i)
                            && (alias_hz(value(i), rate) - alias_hz(value(j), rate)).abs()
                                < 1.0 / used_s
                    })
                    .min_by(|a, b| value(**a).total_cmp(&value(**b)))
                    .map(|&j| (i, j))
            })
            .collect();
        if !shared.is_empty() {
            let mut d = Diagnostic::note(
                "camp::design::aliases_coincide",
                format!(
                    "{} of {}'s frequencies alias onto a lower one at {rate} Hz: their samples \
                     alone cannot tell those segments apart",
                    shared.len(),
                    program.name.value
                ),
            );
            for &(i, j) in &shared {
                d = d.label(
                    program.frequencies[i].span,
                    format!(
                        "shows as {:.3} Hz, as {} Hz does",
                        alias_hz(value(i), rate),
                        value(j)
                    ),
                );
            }
            diags.push(d.label(file.span, "analysed here").help(
                "the analysis takes each segment's frequency from the program, so the amplitude \
                 table is right as long as the facility played the frequencies in the order \
                 written; a frequency moved by more than one cycle per segment from the other's \
                 alias could be told apart by its samples too",
            ));
        }
    }
}

/// The design diagnostics only a prediction can give, on the steps of `campaign` that earn
/// them: a thermal fit whose predicted slope 1σ exceeds the slope the twin's truth has (its
/// inputs' temperatures lie too close together to find it), and an offset step whose visits
/// lie so far apart that the drift's part of `B_off`'s 1σ exceeds the noise's; less those the
/// allow directives of the campaign's `text` allow, with a note for such an allow that allows
/// nothing.
pub fn prediction_diagnostics(
    text: &str,
    campaign: &crate::syntax::Campaign,
    plan: &Plan,
    prediction: &Prediction,
    truth: Option<&TwinTruth>,
) -> Vec<crate::diagnostic::Diagnostic> {
    use crate::diagnostic::Diagnostic;
    let mut out = Vec::new();
    let axes = ["x", "y", "z"];
    for (planned, predicted) in plan.steps.iter().zip(&prediction.steps) {
        let Some(step) = campaign.steps.iter().find(|s| s.name.value == planned.id) else {
            continue;
        };
        match (&planned.kind, &predicted.predicted) {
            (PlannedKind::Thermal { .. }, Some(Predicted::Thermal(p))) => {
                let Some(truth) = truth else { continue };
                let expected: [(&str, &str, [f64; 3]); 2] = [
                    (
                        "sigma",
                        "σ",
                        [0, 1, 2].map(|a| truth.sensor.sigma[a].get(1).copied().unwrap_or(0.0)),
                    ),
                    (
                        "misalignment_deg",
                        "ξ",
                        [0, 1, 2].map(|a| {
                            truth.sensor.misalignment_deg[a]
                                .get(1)
                                .copied()
                                .unwrap_or(0.0)
                        }),
                    ),
                ];
                // The slope's 1σ with every part: the statistical, each run's own departure
                // (reproducibility) and the facility's.
                let all = predicted
                    .total
                    .as_ref()
                    .and_then(|t| t.get("coefficient_std"))
                    .and_then(|c| {
                        serde_json::from_value::<BTreeMap<String, Vec<Vec<f64>>>>(c.clone()).ok()
                    })
                    .unwrap_or_else(|| p.coefficient_std.clone());
                let with_run_scatter = predicted.parts.reproducibility.is_some();
                for (key, symbol, slope) in expected {
                    let Some(std) = all.get(key) else {
                        continue;
                    };
                    let weak: Vec<String> = (0..3)
                        .filter(|&a| std[a].get(1).is_some_and(|s| *s > slope[a].abs()))
                        .map(|a| {
                            format!(
                                "{}_{}: predicted 1σ {:.1e} per °C against a slope of {:.1e}",
                                symbol, axes[a], std[a][1], slope[a]
                            )
                        })
                        .collect();
                    if weak.is_empty() {
                        continue;
                    }
                    let (low, high) = p
                        .temperatures_c
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), t| {
                            (l.min(*t), h.max(*t))
                        });
                    out.push(
                        Diagnostic::warning(
                            "camp::design::weak_thermal_fit",
                            format!(
                                "`{}` cannot tell {symbol}'s temperature coefficient from zero: its inputs lie between {low:.1} and {high:.1} °C",
                                planned.id
                            ),
                        )
                        .label(step.name.span, weak.join("; "))
                        .help(format!(
                            "the slope's 1σ falls as 1/√n with more inputs and as 1/spread with temperatures further apart ({} inputs over {:.1} °C now){}",
                            p.temperatures_c.len(),
                            high - low,
                            if with_run_scatter {
                                "; each run's own departure from the polynomial (the noise model's run scatter) is part of every input's 1σ, and no longer dwell reduces it"
                            } else {
                                ""
                            }
                        )),
                    );
                }
            }
            (PlannedKind::Offset { .. }, Some(Predicted::Offset(p))) => {
                let drift: Vec<(usize, f64, f64)> = (0..3)
                    .filter_map(|a| {
                        let drift_var =
                            p.offset_drift
                                .covariance(&p.offset_drift, a, &prediction.noise.drift);
                        let noise = (p.offset_sem_ent[a].powi(2) - drift_var).max(0.0).sqrt();
                        let drift = drift_var.max(0.0).sqrt();
                        (drift > noise).then_some((a, drift, noise))
                    })
                    .collect();
                if drift.is_empty() {
                    continue;
                }
                let what: Vec<String> = drift
                    .iter()
                    .map(|(a, d, n)| {
                        format!(
                            "B_off {}: drift {d:.2e} enT against noise {n:.2e} enT",
                            axes[*a]
                        )
                    })
                    .collect();
                let span = step.kind.file().map_or(step.name.span, |f| f.span);
                out.push(
                    Diagnostic::warning(
                        "camp::design::offset_drift",
                        format!(
                            "`{}`'s positions lie so far apart in time that the coil's drift moves its offsets more than the noise does",
                            planned.id
                        ),
                    )
                    .label(span, what.join("; "))
                    .help("a pair's offset takes the drift between its two visits: visit the pair symmetrically in time (1, 2, 2, 1), which cancels a drift linear over the visits, or closer together"),
                );
            }
            _ => {}
        }
    }
    // The campaign's allow directives (in `text`) hold for these as for check's own.
    super::allow::apply_to_prediction(text, campaign, &mut out);
    out
}
