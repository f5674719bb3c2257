//! The predicted statistical 1σ against the twin: the observed scatter of each step's
//! parameters over eight seeds agrees with what `plan --predict` says before anything is
//! measured, for every linear, offset and frequency step of MASCOT and of TERN (each against
//! its run's own truth, which the twin's run scatter moves), and for the thermal fits with
//! their reproducibility part (the inputs' run scatter) beside the statistical one. The
//! amplitudes, the response and the corner are held over more seeds
//! ([`FREQUENCY_SEEDS`]), since the applied field's phase wander, which rules them, is one
//! for the three axes.

use fluxcamp::check::check;
use fluxcamp::data::twin::{TwinTruth, simulate, true_phi};
use fluxcamp::engine::frequency::{FrequencyAnalysis, analyse_frequency};
use fluxcamp::engine::{
    Decomposition, FrequencyStepSummary, LinearCalibration, OffsetCalibration, PolynomialFit,
    calibrate_linear, calibrate_offset, decompose, thermal_frequency, thermal_linear,
    thermal_offset,
};
use fluxcamp::interpret::simulate::setups_to_simulate;
use fluxcamp::plan::PlannedKind;
use fluxcamp::plan::predict::{Predicted, predict};
use nalgebra::Matrix3;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Seeds of the Monte Carlo: eight, as the prediction is checked with.
const SEEDS: [u64; 8] = [101, 202, 303, 404, 505, 606, 707, 808];

/// Seeds of the frequency steps: the first eight are [`SEEDS`]. The phase wander moves the
/// three axes' amplitudes and corners together, so over eight seeds a ratio pooled over the
/// axes has 7 degrees of freedom (±27 % at 1σ), not 21; over 32 it has 31 (±13 %).
const FREQUENCY_SEEDS: usize = 32;

/// The seed number `k` of the Monte Carlo: [`SEEDS`], then on in the same steps.
fn seed(k: usize) -> u64 {
    101 * (k as u64 + 1)
}

/// One quantity of one step: the predicted 1σ and the observed scatter over the seeds, per
/// axis. `None` where the twin imposes the run's printed value, so it does not scatter.
struct Compared {
    step: String,
    quantity: &'static str,
    predicted: [f64; 3],
    observed: Option<[f64; 3]>,
}

/// Every axis's value, where every axis saw the field (the twin's frequency runs do).
fn all(v: [Option<f64>; 3]) -> [f64; 3] {
    v.map(|x| x.expect("every axis sees the field"))
}

/// The sample standard deviation over the seeds of each axis of `values`.
fn scatter(values: &[[f64; 3]]) -> [f64; 3] {
    [0, 1, 2].map(|a| {
        let n = values.len() as f64;
        let mean = values.iter().map(|v| v[a]).sum::<f64>() / n;
        (values.iter().map(|v| (v[a] - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    })
}

fn v3(v: nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// One step's fits over the seeds.
enum Fits {
    Linear(Vec<(LinearCalibration, Decomposition)>),
    Offset(Vec<OffsetCalibration>),
    Frequency(Vec<FrequencyAnalysis>),
}

/// Every measurement step of `plan` simulated on `truth` over `seeds(kind)` seeds and fitted,
/// each linear fit with its run's own true `Φ` decomposed beside it.
fn fits_over_seeds(
    plan: &fluxcamp::plan::Plan,
    truth: &TwinTruth,
    seeds: impl Fn(&PlannedKind) -> usize + Sync,
) -> BTreeMap<String, Fits> {
    let setups = setups_to_simulate(plan, truth, false).setups;
    plan.steps
        .par_iter()
        .filter_map(|step| {
            let setup = setups
                .iter()
                .find(|s| Some(s.file.as_str()) == step.file())?;
            let seeds = seeds(&step.kind);
            assert!((0..SEEDS.len()).all(|k| seed(k) == SEEDS[k]));
            let runs = (0..seeds)
                .map(seed)
                .map(|seed| (seed, simulate(truth, setup, seed).unwrap()));
            let fits = match &step.kind {
                PlannedKind::Linear {
                    r_nom,
                    options,
                    position,
                    ..
                } => Fits::Linear(
                    runs.map(|(seed, samples)| {
                        let phi = true_phi(truth, setup, seed, Some(position)).unwrap();
                        (
                            calibrate_linear(&samples, r_nom, options).unwrap(),
                            decompose(&phi, r_nom).unwrap(),
                        )
                    })
                    .collect(),
                ),
                PlannedKind::Offset {
                    pairs,
                    rotations,
                    options,
                    ..
                } => Fits::Offset(
                    runs.map(|(_, samples)| {
                        calibrate_offset(&samples, pairs, rotations, options).unwrap()
                    })
                    .collect(),
                ),
                PlannedKind::Frequency { options, .. } => Fits::Frequency(
                    runs.map(|(_, samples)| analyse_frequency(&samples, options).unwrap())
                        .collect(),
                ),
                PlannedKind::Thermal { .. } => return None,
            };
            Some((step.id.clone(), fits))
        })
        .collect()
}

fn monte_carlo(campaign: &str, twin: &str) -> Vec<Compared> {
    let campaign = check(&std::fs::read(campaign).unwrap()).campaign.unwrap();
    let plan = fluxcamp::plan::lower(&campaign).unwrap();
    let truth = TwinTruth::from_toml(&std::fs::read_to_string(twin).unwrap()).unwrap();
    let prediction = predict(&plan, Some(&truth), truth.noise_model(), "twin".into());
    // Every measurement step's fits, seed by seed (with each linear run's own true Φ).
    let fits = fits_over_seeds(&plan, &truth, |kind| match kind {
        PlannedKind::Frequency { .. } => FREQUENCY_SEEDS,
        _ => SEEDS.len(),
    });

    let mut compared = Vec::new();
    for (step, predicted) in plan.steps.iter().zip(&prediction.steps) {
        let printed = step.file().and_then(|f| truth.measurement(f));
        let mut row = |quantity, predicted, observed| {
            compared.push(Compared {
                step: step.id.clone(),
                quantity,
                predicted,
                observed,
            })
        };
        match (fits.get(&step.id), predicted.predicted.as_ref()) {
            (Some(Fits::Linear(runs)), Some(Predicted::Linear(p))) => {
                // The fit's error against the run's own truth, which each seed deviates.
                let errors: Vec<[[f64; 3]; 4]> = runs
                    .iter()
                    .map(|(fit, want)| {
                        let got = &fit.decomposition;
                        let (g, w) = (got.misalignment.as_array(), want.misalignment.as_array());
                        [
                            v3(got.sigma - want.sigma),
                            [g[0] - w[0], g[1] - w[1], g[2] - w[2]],
                            v3(got.rotation_angles_deg - want.rotation_angles_deg),
                            v3(fit.b_or_mean_ent),
                        ]
                    })
                    .collect();
                let of = |q: usize| scatter(&errors.iter().map(|e| e[q]).collect::<Vec<_>>());
                let b_or_imposed = printed.is_some_and(|m| m.b_or_ent.is_some());
                row("σ", p.sigma_std, Some(of(0)));
                row("ξ", p.misalignment_std_deg, Some(of(1)));
                row("λμν", p.rotation_angles_std_deg.unwrap(), Some(of(2)));
                row("B^or", p.b_or_mean_std_ent, (!b_or_imposed).then(|| of(3)));
            }
            (Some(Fits::Offset(runs)), Some(Predicted::Offset(p))) => {
                let imposed = printed.is_some_and(|m| m.offset_ent.is_some());
                let of = |f: fn(&OffsetCalibration) -> [f64; 3]| {
                    scatter(&runs.iter().map(f).collect::<Vec<_>>())
                };
                row(
                    "B_off",
                    p.offset_sem_ent,
                    (!imposed).then(|| of(|c| v3(c.offset_ent))),
                );
                row(
                    "B_res",
                    p.residual_std_ent,
                    (!imposed).then(|| of(|c| v3(c.residual_ent))),
                );
            }
            (Some(Fits::Frequency(all_runs)), Some(Predicted::Frequency(p))) => {
                let runs = &all_runs[..SEEDS.len()];
                // The spread of the segments is itself a statistic: its rms over the seeds is
                // what the prediction of it says.
                let spread = [0, 1, 2].map(|a| {
                    (runs
                        .iter()
                        .map(|f| all(f.fs_std_hz)[a].powi(2))
                        .sum::<f64>()
                        / runs.len() as f64)
                        .sqrt()
                });
                row(
                    "f_s",
                    all(p.fs_error_std_hz),
                    Some(scatter(
                        &runs.iter().map(|f| all(f.fs_hz)).collect::<Vec<_>>(),
                    )),
                );
                row("f_s spread", all(p.fs_std_hz), Some(spread));
                // Each segment's amplitude and response over all the seeds, pooled over the
                // segments the prediction gives (the others follow the rate the rest give).
                let mut amplitude = Pool::default();
                let mut response = Pool::default();
                for (k, predicted) in p.amplitudes_std.iter().enumerate() {
                    let of = |f: &dyn Fn(&FrequencyAnalysis, usize) -> f64| {
                        scatter(
                            &all_runs
                                .iter()
                                .map(|run| [0, 1, 2].map(|a| f(run, a)))
                                .collect::<Vec<_>>(),
                        )
                    };
                    let observed_amplitude = of(&|run, a| run.segments[k].axes[a].amplitude_ent);
                    let observed_response =
                        of(&|run, a| run.segments[k].axes[a].amplitude_ent / run.plateau_ent[a]);
                    if let (Some(noise), Some(with_run), Some(r)) =
                        (predicted.noise_ent, predicted.ent, predicted.response)
                    {
                        // Where the twin imposes the run's measured response, its amplitudes
                        // do not take the run's σ.
                        let imposed = printed.is_some_and(|m| m.response.is_some());
                        amplitude.add(if imposed { noise } else { with_run }, observed_amplitude);
                        response.add(r, observed_response);
                    }
                }
                row(
                    "amplitude",
                    amplitude.predicted(),
                    Some(amplitude.observed()),
                );
                row("response", response.predicted(), Some(response.observed()));
                row(
                    "f3dB",
                    all(p.f3db_std_hz.expect("the design's response crosses −3 dB")),
                    Some(scatter(
                        &all_runs.iter().map(|f| all(f.f3db_hz)).collect::<Vec<_>>(),
                    )),
                );
            }
            (None, Some(Predicted::Thermal(p))) => {
                let PlannedKind::Thermal { inputs, order, .. } = &step.kind else {
                    continue;
                };
                // The thermal fit of each seed's inputs.
                let seeds = match fits.get(&inputs[0]) {
                    Some(Fits::Frequency(runs)) => runs.len(),
                    _ => SEEDS.len(),
                };
                let per_seed: Vec<BTreeMap<&'static str, Vec<[f64; 3]>>> = (0..seeds)
                    .map(|seed| thermal_coefficients(inputs, *order, &fits, seed))
                    .collect();
                for (quantity, axes) in &p.coefficient_std {
                    let name: &'static str = match quantity.as_str() {
                        "sigma" => "σ(T)",
                        "misalignment_deg" => "ξ(T)",
                        "b_or_ent" => "B^or(T)",
                        "b_off_ent" => "B_off(T)",
                        "f3db_hz" => "f3dB(T)",
                        _ => continue,
                    };
                    // Each seed's inputs depart from the polynomials by their own run scatter
                    // too: the statistical and the reproducibility part together.
                    let reproducibility = |a: usize, k: usize| {
                        predicted
                            .parts
                            .reproducibility
                            .as_ref()
                            .and_then(|r| r["coefficient_std"][quantity.as_str()][a][k].as_f64())
                            .unwrap_or(0.0)
                    };
                    for k in 0..=*order {
                        let values: Vec<[f64; 3]> = per_seed.iter().map(|c| c[name][k]).collect();
                        let predicted = [0, 1, 2].map(|a| axes[a][k].hypot(reproducibility(a, k)));
                        let observed = scatter(&values);
                        compared.push(Compared {
                            step: format!("{} T^{k}", step.id),
                            quantity: name,
                            predicted,
                            observed: Some(observed),
                        });
                    }
                }
            }
            _ => {}
        }
    }
    compared
}

/// The coefficients (per power of `T`, per axis) of the thermal fit over `inputs` of seed
/// number `seed`, by quantity.
fn thermal_coefficients(
    inputs: &[String],
    order: usize,
    fits: &BTreeMap<String, Fits>,
    seed: usize,
) -> BTreeMap<&'static str, Vec<[f64; 3]>> {
    let coefficients = |polys: &[PolynomialFit; 3]| -> Vec<[f64; 3]> {
        (0..=order)
            .map(|k| [0, 1, 2].map(|a| polys[a].coefficients[k]))
            .collect()
    };
    let mut out = BTreeMap::new();
    match fits.get(&inputs[0]) {
        Some(Fits::Linear(_)) => {
            let runs: Vec<(String, Result<&LinearCalibration, String>)> = inputs
                .iter()
                .map(|id| match &fits[id] {
                    Fits::Linear(r) => (id.clone(), Ok(&r[seed].0)),
                    _ => unreachable!("a thermal linear fit takes linear steps"),
                })
                .collect();
            let fit = thermal_linear(&runs, order).unwrap();
            out.insert("σ(T)", coefficients(&fit.sigma));
            out.insert("ξ(T)", coefficients(&fit.misalignment_deg));
            out.insert("B^or(T)", coefficients(&fit.b_or_ent));
        }
        Some(Fits::Offset(_)) => {
            let runs: Vec<(String, Result<&OffsetCalibration, String>)> = inputs
                .iter()
                .map(|id| match &fits[id] {
                    Fits::Offset(r) => (id.clone(), Ok(&r[seed])),
                    _ => unreachable!("a thermal offset fit takes offset steps"),
                })
                .collect();
            let fit = thermal_offset(&runs, order).unwrap();
            out.insert("B_off(T)", coefficients(&fit.offset_ent));
        }
        Some(Fits::Frequency(_)) => {
            let runs: Vec<(String, Result<FrequencyStepSummary, String>)> = inputs
                .iter()
                .map(|id| match &fits[id] {
                    Fits::Frequency(r) => (id.clone(), FrequencyStepSummary::of(&r[seed])),
                    _ => unreachable!("a thermal frequency fit takes frequency steps"),
                })
                .collect();
            let fit = thermal_frequency(&runs, order).unwrap();
            out.insert("f3dB(T)", coefficients(&fit.f3db_hz));
        }
        _ => {}
    }
    out
}

/// Per axis, predicted 1σ and observed scatter pooled over many entries (the segments of a
/// run): the rms of each, weighted so that the ratio of the two is the rms of the entries'
/// ratios.
#[derive(Default)]
struct Pool {
    ratios_squared: [f64; 3],
    predicted_squared: [f64; 3],
    entries: usize,
}

impl Pool {
    fn add(&mut self, predicted: [f64; 3], observed: [f64; 3]) {
        for a in 0..3 {
            self.ratios_squared[a] += (observed[a] / predicted[a]).powi(2);
            self.predicted_squared[a] += predicted[a].powi(2);
        }
        self.entries += 1;
    }

    /// The rms of the predicted 1σ per axis.
    fn predicted(&self) -> [f64; 3] {
        self.predicted_squared
            .map(|v| (v / self.entries as f64).sqrt())
    }

    /// What, beside [`Pool::predicted`], gives the rms of the entries' ratios per axis.
    fn observed(&self) -> [f64; 3] {
        let predicted = self.predicted();
        [0, 1, 2].map(|a| (self.ratios_squared[a] / self.entries as f64).sqrt() * predicted[a])
    }
}

/// The pooled ratio of observed to predicted over the three axes: the rms of the per-axis
/// ratios, so that a step's ratio rests on 21 degrees of freedom, not 7.
fn pooled(c: &Compared) -> Option<f64> {
    let observed = c.observed?;
    Some(
        ((0..3)
            .map(|a| (observed[a] / c.predicted[a]).powi(2))
            .sum::<f64>()
            / 3.0)
            .sqrt(),
    )
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Prints the table of pooled ratios of each group of quantities and holds its median within
/// 0.75–1.33 and every entry within 0.5–2. With 8 seeds an entry's pooled ratio has 21 degrees
/// of freedom (fewer where the axes share a cause, as f_s's phase wander): its spread about 1
/// is ±15 % (1σ), so 0.5–2 is beyond 3σ either way, and the median of many entries is tighter.
/// The thermal coefficients form one group: each fit gives only a few, and the eight seeds'
/// run deviations of TERN's four runs happen to give an intercept of σ(T) 0.55 times its
/// expected scatter on their own (399 seeds give 1.01).
fn assert_scatter_as_predicted(compared: &[Compared], groups: &[(&str, &[&str])]) {
    for (group, quantities) in groups {
        let rows: Vec<&Compared> = compared
            .iter()
            .filter(|c| quantities.contains(&c.quantity))
            .collect();
        println!("{group}: step, observed/predicted, predicted 1σ per axis");
        for c in &rows {
            println!(
                "  {:<10} {:<22} {:>5}  {:.2e} {:.2e} {:.2e}",
                c.quantity,
                c.step,
                pooled(c).map_or("-".to_owned(), |r| format!("{r:.2}")),
                c.predicted[0],
                c.predicted[1],
                c.predicted[2]
            );
        }
        let ratios: Vec<f64> = rows.iter().filter_map(|c| pooled(c)).collect();
        assert!(!ratios.is_empty(), "{group}: nothing compared");
        let m = median(ratios.clone());
        let (low, high) = ratios
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(l, h), r| (l.min(*r), h.max(*r)));
        println!(
            "{group}: median observed/predicted {m:.2} over {} entries, range {low:.2}–{high:.2}",
            ratios.len()
        );
        assert!((0.75..=1.33).contains(&m), "{group}: median ratio {m}");
        assert!(low >= 0.5 && high <= 2.0, "{group}: {low}–{high}");
    }
}

const GROUPS: [(&str, &[&str]); 12] = [
    ("σ", &["σ"]),
    ("ξ", &["ξ"]),
    ("λμν", &["λμν"]),
    ("B^or", &["B^or"]),
    ("B_off", &["B_off"]),
    ("B_res", &["B_res"]),
    ("f_s", &["f_s"]),
    ("f_s spread", &["f_s spread"]),
    ("amplitude", &["amplitude"]),
    ("response", &["response"]),
    ("f3dB", &["f3dB"]),
    (
        "thermal coefficients",
        &["σ(T)", "ξ(T)", "B^or(T)", "B_off(T)", "f3dB(T)"],
    ),
];

#[test]
fn mascot_steps_scatter_as_predicted() {
    let compared = monte_carlo(
        "campaigns/mascot_2014.camp",
        "campaigns/mascot_m1_fm.twin.toml",
    );
    assert_eq!(compared.iter().filter(|c| c.quantity == "σ").count(), 19);
    assert_scatter_as_predicted(&compared, &GROUPS);
}

#[test]
fn tern_steps_scatter_as_predicted() {
    let compared = monte_carlo("campaigns/tern_2026.camp", "campaigns/tern_fgm.twin.toml");
    assert_eq!(compared.iter().filter(|c| c.quantity == "σ").count(), 4);
    assert_scatter_as_predicted(&compared, &GROUPS);
}

/// Campaigns of the Monte Carlo of the total: each seed its own facility draw.
const TOTAL_SEEDS: usize = 16;

/// The 1σ under `total[key]` of a step's prediction, per axis.
fn total_of(step: &fluxcamp::plan::predict::StepPrediction, key: &str) -> Option<[f64; 3]> {
    let v = step.total.as_ref()?.get(key)?.as_array()?;
    let v: Vec<f64> = v.iter().filter_map(serde_json::Value::as_f64).collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

/// The 1σ under `total[key]` of a step's prediction, per element of a matrix.
fn total_matrix(
    step: &fluxcamp::plan::predict::StepPrediction,
    key: &str,
) -> Option<[[f64; 3]; 3]> {
    serde_json::from_value(step.total.as_ref()?.get(key)?.clone()).ok()
}

/// A total 1σ without the part `leak` that every seed shares.
fn less_leak(total: f64, leak: f64) -> f64 {
    (total * total - leak * leak).max(0.0).sqrt()
}

/// Every step over [`TOTAL_SEEDS`] seeds with the twin drawing the facility's errors: the
/// scatter of the results themselves (each seed is a campaign of its own: its facility draw,
/// its runs' departures, its noise) against the predicted total.
fn monte_carlo_total(campaign: &str, twin: &str) -> Vec<Compared> {
    let campaign = check(&std::fs::read(campaign).unwrap()).campaign.unwrap();
    let plan = fluxcamp::plan::lower(&campaign).unwrap();
    let mut truth = TwinTruth::from_toml(&std::fs::read_to_string(twin).unwrap()).unwrap();
    truth.effects.facility_errors = true;
    let prediction = predict(&plan, Some(&truth), truth.noise_model(), "twin".into());
    let fits = fits_over_seeds(&plan, &truth, |_| TOTAL_SEEDS);
    let mut compared = Vec::new();
    for (step, predicted_step) in plan.steps.iter().zip(&prediction.steps) {
        let predicted = predicted_step;
        // The residual field an offset keeps is the same in every seed (the twin draws
        // neither its axes nor its residual field): the seeds scatter by the total without it.
        let leak = |path: &[&str], a: usize| -> f64 {
            let mut v = predicted_step
                .parts
                .systematic_components
                .get(fluxcamp::plan::uncertainty::RESIDUAL_FIELD_LEAK);
            for key in path {
                v = v.and_then(|v| v.get(*key));
            }
            v.and_then(|v| v.get(a))
                .and_then(|v| v.as_f64())
                .unwrap_or(0.0)
        };
        // A run whose printed Φ or offsets the twin imposes does not depart as others do.
        if step
            .file()
            .and_then(|f| truth.measurement(f))
            .is_some_and(|m| m.phi.is_some() || m.offset_ent.is_some())
        {
            continue;
        }
        let mut row = |quantity, key: &str, observed: [f64; 3]| {
            let mut predicted = total_of(predicted_step, key).expect("a total");
            if key == "offset_sem_ent" {
                predicted = [0, 1, 2].map(|a| less_leak(predicted[a], leak(&["offset_ent"], a)));
            }
            compared.push(Compared {
                step: step.id.clone(),
                quantity,
                predicted,
                observed: Some(observed),
            });
        };
        match fits.get(&step.id) {
            Some(Fits::Linear(runs)) => {
                let of = |f: &dyn Fn(&Decomposition) -> [f64; 3]| {
                    scatter(
                        &runs
                            .iter()
                            .map(|(fit, _)| f(&fit.decomposition))
                            .collect::<Vec<_>>(),
                    )
                };
                row("σ", "sigma_std", of(&|d| v3(d.sigma)));
                row(
                    "ξ",
                    "misalignment_std_deg",
                    of(&|d| d.misalignment.as_array()),
                );
                row(
                    "λμν",
                    "rotation_angles_std_deg",
                    of(&|d| v3(d.rotation_angles_deg)),
                );
                // The derived matrices element by element, three elements an entry; an
                // element whose predicted 1σ is under 1 % of its matrix's largest (a zero of
                // ω, a diagonal element of ρ near ±1, first-order flat) is left out.
                for (name, key, pick) in [
                    (
                        "ρ",
                        "rho_std",
                        (|d| d.rho) as fn(&Decomposition) -> Matrix3<f64>,
                    ),
                    ("ω", "omega_std", |d| d.omega),
                    ("Φ̃", "phi_reduced_std", |d| d.phi_reduced),
                ] {
                    let predicted = total_matrix(predicted, key).expect("a total");
                    let largest = predicted.iter().flatten().fold(0.0_f64, |m, v| m.max(*v));
                    let mut pairs = Vec::new();
                    for (r, row) in predicted.iter().enumerate() {
                        for (c, std) in row.iter().enumerate() {
                            if *std < 0.01 * largest {
                                continue;
                            }
                            let values: Vec<[f64; 3]> = runs
                                .iter()
                                .map(|(fit, _)| [pick(&fit.decomposition)[(r, c)]; 3])
                                .collect();
                            pairs.push((*std, scatter(&values)[0]));
                        }
                    }
                    for chunk in pairs.chunks_exact(3) {
                        compared.push(Compared {
                            step: step.id.clone(),
                            quantity: name,
                            predicted: [chunk[0].0, chunk[1].0, chunk[2].0],
                            observed: Some([chunk[0].1, chunk[1].1, chunk[2].1]),
                        });
                    }
                }
            }
            Some(Fits::Offset(runs)) => {
                let values: Vec<[f64; 3]> = runs.iter().map(|c| v3(c.offset_ent)).collect();
                row("B_off", "offset_sem_ent", scatter(&values));
            }
            Some(Fits::Frequency(runs)) => {
                let values: Vec<[f64; 3]> = runs.iter().map(|f| all(f.fs_hz)).collect();
                row("f_s", "fs_error_std_hz", scatter(&values));
            }
            _ => {}
        }
        if let PlannedKind::Thermal { inputs, order, .. } = &step.kind {
            let Some(total) = predicted.total.as_ref() else {
                continue;
            };
            let per_seed: Vec<BTreeMap<&'static str, Vec<[f64; 3]>>> = (0..TOTAL_SEEDS)
                .map(|seed| thermal_coefficients(inputs, *order, &fits, seed))
                .collect();
            for (quantity, name) in [
                ("sigma", "σ(T)"),
                ("misalignment_deg", "ξ(T)"),
                ("b_or_ent", "B^or(T)"),
                ("b_off_ent", "B_off(T)"),
                ("f3db_hz", "f3dB(T)"),
            ] {
                let Some(axes) = total["coefficient_std"].get(quantity) else {
                    continue;
                };
                for k in 0..=*order {
                    let values: Vec<[f64; 3]> = per_seed.iter().map(|c| c[name][k]).collect();
                    let predicted = [0, 1, 2].map(|a| {
                        let leak = predicted_step
                            .parts
                            .systematic_components
                            .get(fluxcamp::plan::uncertainty::RESIDUAL_FIELD_LEAK)
                            .and_then(|c| c[quantity][a][k].as_f64())
                            .unwrap_or(0.0);
                        less_leak(axes[a][k].as_f64().unwrap_or(f64::NAN), leak)
                    });
                    compared.push(Compared {
                        step: format!("{} T^{k}", step.id),
                        quantity: name,
                        predicted,
                        observed: Some(scatter(&values)),
                    });
                }
            }
        }
    }
    compared
}

const TOTAL_GROUPS: [(&str, &[&str]); 9] = [
    ("σ", &["σ"]),
    ("ξ", &["ξ"]),
    ("λμν", &["λμν"]),
    ("ρ", &["ρ"]),
    ("ω", &["ω"]),
    ("Φ̃", &["Φ̃"]),
    ("B_off", &["B_off"]),
    ("f_s", &["f_s"]),
    (
        "thermal coefficients",
        &["σ(T)", "ξ(T)", "B^or(T)", "B_off(T)", "f3dB(T)"],
    ),
];

/// With the twin drawing the facility's errors, the results of 16 campaigns scatter as the
/// predicted total (statistical, reproducibility and systematic): MASCOT's runs whose printed
/// values the twin imposes are left out.
#[test]
fn mascot_results_scatter_as_their_total_with_the_facility_drawn() {
    let compared = monte_carlo_total(
        "campaigns/mascot_2014.camp",
        "campaigns/mascot_m1_fm.twin.toml",
    );
    assert!(compared.iter().filter(|c| c.quantity == "σ").count() >= 10);
    assert_scatter_as_predicted(&compared, &TOTAL_GROUPS);
}

/// The same for TERN, every run of which departs as the twin draws it.
#[test]
fn tern_results_scatter_as_their_total_with_the_facility_drawn() {
    let compared = monte_carlo_total("campaigns/tern_2026.camp", "campaigns/tern_fgm.twin.toml");
    assert_eq!(compared.iter().filter(|c| c.quantity == "σ").count(), 4);
    assert_scatter_as_predicted(&compared, &TOTAL_GROUPS);
}
