//! The predicted statistical 1σ against the twin: the observed scatter of each step's
//! parameters over eight seeds agrees with what `plan --predict` says before anything is
//! measured, for every linear, offset and frequency step of MASCOT and of TERN.

use fluxcamp::check::check;
use fluxcamp::data::twin::{TwinTruth, simulate, true_phi};
use fluxcamp::engine::frequency::analyse_frequency;
use fluxcamp::engine::{calibrate_linear, calibrate_offset, decompose};
use fluxcamp::interpret::simulate::setups_to_simulate;
use fluxcamp::plan::PlannedKind;
use fluxcamp::plan::predict::{Predicted, predict};
use rayon::prelude::*;

/// Seeds of the Monte Carlo: eight, as the prediction is checked with.
const SEEDS: [u64; 8] = [101, 202, 303, 404, 505, 606, 707, 808];

/// One quantity of one step: the predicted 1σ and the observed scatter over the seeds, per
/// axis. `None` where the twin imposes the run's printed value, so it does not scatter.
struct Compared {
    step: String,
    quantity: &'static str,
    predicted: [f64; 3],
    observed: Option<[f64; 3]>,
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

fn monte_carlo(campaign: &str, twin: &str) -> Vec<Compared> {
    let campaign = check(&std::fs::read(campaign).unwrap()).campaign.unwrap();
    let plan = fluxcamp::plan::lower(&campaign).unwrap();
    let truth = TwinTruth::from_toml(&std::fs::read_to_string(twin).unwrap()).unwrap();
    let prediction = predict(&plan, Some(&truth), truth.noise_model(), "twin".into());
    let setups = setups_to_simulate(&plan, &truth, false).setups;
    plan.steps
        .par_iter()
        .zip(&prediction.steps)
        .flat_map_iter(|(step, predicted)| {
            let Some(file) = step.file() else {
                return Vec::new();
            };
            let setup = setups.iter().find(|s| s.file == file).unwrap();
            let printed = truth.measurement(file);
            let runs = SEEDS
                .iter()
                .map(|&seed| (seed, simulate(&truth, setup, seed).unwrap()));
            let row = |quantity, predicted, observed| Compared {
                step: step.id.clone(),
                quantity,
                predicted,
                observed,
            };
            match (&step.kind, predicted.predicted.as_ref().unwrap()) {
                (
                    PlannedKind::Linear {
                        r_nom,
                        options,
                        position,
                        ..
                    },
                    Predicted::Linear(p),
                ) => {
                    // The fit's error against the run's own truth, which each seed deviates.
                    let errors: Vec<[[f64; 3]; 4]> = runs
                        .map(|(seed, samples)| {
                            let fit = calibrate_linear(&samples, r_nom, options).unwrap();
                            let phi = true_phi(&truth, setup, seed, Some(position)).unwrap();
                            let want = decompose(&phi, r_nom).unwrap();
                            let got = &fit.decomposition;
                            let (g, w) =
                                (got.misalignment.as_array(), want.misalignment.as_array());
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
                    vec![
                        row("σ", p.sigma_std, Some(of(0))),
                        row("ξ", p.misalignment_std_deg, Some(of(1))),
                        row("λμν", p.rotation_angles_std_deg.unwrap(), Some(of(2))),
                        row("B^or", p.b_or_mean_std_ent, (!b_or_imposed).then(|| of(3))),
                    ]
                }
                (
                    PlannedKind::Offset {
                        pairs,
                        mappings,
                        options,
                        ..
                    },
                    Predicted::Offset(p),
                ) => {
                    let fits: Vec<[[f64; 3]; 2]> = runs
                        .map(|(_, samples)| {
                            let fit = calibrate_offset(&samples, pairs, mappings, options).unwrap();
                            [v3(fit.offset_ent), v3(fit.residual_ent)]
                        })
                        .collect();
                    let imposed = printed.is_some_and(|m| m.offset_ent.is_some());
                    let of = |q: usize| scatter(&fits.iter().map(|e| e[q]).collect::<Vec<_>>());
                    vec![
                        row("B_off", p.offset_sem_ent, (!imposed).then(|| of(0))),
                        row("B_res", p.residual_std_ent, (!imposed).then(|| of(1))),
                    ]
                }
                (PlannedKind::Frequency { options, .. }, Predicted::Frequency(p)) => {
                    let fits: Vec<[[f64; 3]; 2]> = runs
                        .map(|(_, samples)| {
                            let a = analyse_frequency(&samples, options).unwrap();
                            [a.fs_hz, a.fs_std_hz]
                        })
                        .collect();
                    // The spread of the segments is itself a statistic: its rms over the seeds
                    // is what the prediction of it says.
                    let spread = [0, 1, 2].map(|a| {
                        (fits.iter().map(|f| f[1][a].powi(2)).sum::<f64>() / fits.len() as f64)
                            .sqrt()
                    });
                    vec![
                        row(
                            "f_s",
                            p.fs_error_std_hz,
                            Some(scatter(&fits.iter().map(|f| f[0]).collect::<Vec<_>>())),
                        ),
                        row("f_s spread", p.fs_std_hz, Some(spread)),
                    ]
                }
                _ => Vec::new(),
            }
        })
        .collect()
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

/// Prints the table of pooled ratios and holds each quantity's median within 0.75–1.33 and
/// every step's within 0.5–2. With 8 seeds a step's pooled ratio has 21 degrees of freedom:
/// its spread about 1 is ±15 % (1σ), so 0.5–2 is beyond 3σ either way; the median of many
/// steps is tighter still.
fn assert_scatter_as_predicted(compared: &[Compared], quantities: &[&str]) {
    for quantity in quantities {
        let rows: Vec<&Compared> = compared
            .iter()
            .filter(|c| c.quantity == *quantity)
            .collect();
        println!("{quantity}: step, observed/predicted, predicted 1σ per axis");
        for c in &rows {
            println!(
                "  {:<22} {:>5}  {:.2e} {:.2e} {:.2e}",
                c.step,
                pooled(c).map_or("-".to_owned(), |r| format!("{r:.2}")),
                c.predicted[0],
                c.predicted[1],
                c.predicted[2]
            );
        }
        let ratios: Vec<f64> = rows.iter().filter_map(|c| pooled(c)).collect();
        assert!(!ratios.is_empty(), "{quantity}: nothing compared");
        let m = median(ratios.clone());
        let (low, high) = ratios
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(l, h), r| (l.min(*r), h.max(*r)));
        println!(
            "{quantity}: median observed/predicted {m:.2} over {} steps, range {low:.2}–{high:.2}",
            ratios.len()
        );
        assert!((0.75..=1.33).contains(&m), "{quantity}: median ratio {m}");
        assert!(low >= 0.5 && high <= 2.0, "{quantity}: {low}–{high}");
    }
}

const QUANTITIES: [&str; 8] = [
    "σ",
    "ξ",
    "λμν",
    "B^or",
    "B_off",
    "B_res",
    "f_s",
    "f_s spread",
];

#[test]
fn mascot_steps_scatter_as_predicted() {
    let compared = monte_carlo(
        "campaigns/mascot_2014.camp",
        "campaigns/mascot_m1_fm.twin.toml",
    );
    assert_eq!(compared.iter().filter(|c| c.quantity == "σ").count(), 19);
    assert_scatter_as_predicted(&compared, &QUANTITIES);
}

#[test]
fn tern_steps_scatter_as_predicted() {
    let compared = monte_carlo("campaigns/tern_2026.camp", "campaigns/tern_fgm.twin.toml");
    assert_eq!(compared.iter().filter(|c| c.quantity == "σ").count(), 4);
    assert_scatter_as_predicted(&compared, &QUANTITIES);
}
