//! The predicted statistical 1σ against the twin: the observed scatter of each linear step's
//! parameters over eight seeds agrees with what `plan --predict` says before anything is
//! measured.

use fluxcamp::check::check;
use fluxcamp::data::twin::{TwinTruth, simulate, true_phi};
use fluxcamp::engine::{calibrate_linear, decompose};
use fluxcamp::interpret::simulate::setups_to_simulate;
use fluxcamp::plan::PlannedKind;
use fluxcamp::plan::predict::{Prediction, predict};
use rayon::prelude::*;

/// Seeds of the Monte Carlo: eight, as the prediction is checked with.
const SEEDS: [u64; 8] = [101, 202, 303, 404, 505, 606, 707, 808];

/// Per linear step: its id, then per quantity (σ, ξ, rotation angles, B^or mean) the predicted
/// 1σ and the observed scatter of the fit's error over the seeds, per axis.
struct Row {
    id: String,
    predicted: [[f64; 3]; 4],
    observed: [[f64; 3]; 4],
    /// Whether the twin imposes the run's printed mean `B^or`, so that it does not scatter.
    b_or_imposed: bool,
}

const QUANTITIES: [&str; 4] = ["sigma", "misalignment_deg", "rotation_deg", "b_or_mean_ent"];

fn monte_carlo(campaign: &str, twin: &str) -> (Prediction, Vec<Row>) {
    let campaign = check(&std::fs::read(campaign).unwrap()).campaign.unwrap();
    let plan = fluxcamp::plan::lower(&campaign).unwrap();
    let truth = TwinTruth::from_toml(&std::fs::read_to_string(twin).unwrap()).unwrap();
    let prediction = predict(&plan, Some(&truth), truth.noise_model(), "twin".into());
    let setups = setups_to_simulate(&plan, &truth, false).setups;
    let rows = plan
        .steps
        .par_iter()
        .zip(&prediction.steps)
        .filter_map(|(step, predicted)| {
            let PlannedKind::Linear {
                file,
                r_nom,
                options,
                position,
                ..
            } = &step.kind
            else {
                return None;
            };
            let p = predicted.predicted.as_ref().unwrap();
            let setup = setups.iter().find(|s| &s.file == file).unwrap();
            let errors: Vec<[[f64; 3]; 4]> = SEEDS
                .iter()
                .map(|&seed| {
                    let samples = simulate(&truth, setup, seed).unwrap();
                    let fit = calibrate_linear(&samples, r_nom, options).unwrap();
                    let truth_phi = true_phi(&truth, setup, seed, Some(position)).unwrap();
                    let want = decompose(&truth_phi, r_nom).unwrap();
                    let got = &fit.decomposition;
                    let d = |a: nalgebra::Vector3<f64>, b: nalgebra::Vector3<f64>| {
                        let e = a - b;
                        [e.x, e.y, e.z]
                    };
                    [
                        d(got.sigma, want.sigma),
                        {
                            let (g, w) =
                                (got.misalignment.as_array(), want.misalignment.as_array());
                            [g[0] - w[0], g[1] - w[1], g[2] - w[2]]
                        },
                        d(got.rotation_angles_deg, want.rotation_angles_deg),
                        d(fit.b_or_mean_ent, nalgebra::Vector3::zeros()),
                    ]
                })
                .collect();
            let observed = [0, 1, 2, 3].map(|q| {
                [0, 1, 2].map(|a| {
                    let values: Vec<f64> = errors.iter().map(|e| e[q][a]).collect();
                    let n = values.len() as f64;
                    let mean = values.iter().sum::<f64>() / n;
                    (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
                })
            });
            Some(Row {
                id: step.id.clone(),
                predicted: [
                    p.sigma_std,
                    p.misalignment_std_deg,
                    p.rotation_angles_std_deg.unwrap(),
                    p.b_or_mean_std_ent,
                ],
                observed,
                b_or_imposed: truth
                    .measurement(file)
                    .is_some_and(|m| m.b_or_ent.is_some()),
            })
        })
        .collect();
    (prediction, rows)
}

/// The pooled ratio of observed to predicted 1σ of quantity `q` over the three axes: the rms
/// of the per-axis ratios, so a step's ratio rests on 21 degrees of freedom, not 7.
fn pooled(row: &Row, q: usize) -> Option<f64> {
    if q == 3 && row.b_or_imposed {
        return None;
    }
    let ratio = ((0..3)
        .map(|a| (row.observed[q][a] / row.predicted[q][a]).powi(2))
        .sum::<f64>()
        / 3.0)
        .sqrt();
    Some(ratio)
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
/// steps is tighter still. B^or is left out where the twin imposes a run's printed mean.
fn assert_scatter_as_predicted(rows: &[Row]) {
    assert!(!rows.is_empty());
    println!("step                      σ      ξ      λμν    B^or");
    for row in rows {
        let ratios: Vec<String> = (0..4)
            .map(|q| match pooled(row, q) {
                Some(r) => format!("{r:.2}"),
                None => " -  ".to_owned(),
            })
            .collect();
        println!("{:<24}  {}", row.id, ratios.join("   "));
    }
    for (q, name) in QUANTITIES.iter().enumerate() {
        let ratios: Vec<f64> = rows.iter().filter_map(|r| pooled(r, q)).collect();
        let m = median(ratios.clone());
        let (low, high) = ratios
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(l, h), r| (l.min(*r), h.max(*r)));
        println!(
            "{name}: median observed/predicted {m:.2} over {} steps, range {low:.2}–{high:.2}",
            ratios.len()
        );
        assert!((0.75..=1.33).contains(&m), "{name}: median ratio {m}");
        assert!(low >= 0.5 && high <= 2.0, "{name}: {low}–{high}");
    }
}

#[test]
fn mascot_linear_steps_scatter_as_predicted() {
    let (_, rows) = monte_carlo(
        "campaigns/mascot_2014.camp",
        "campaigns/mascot_m1_fm.twin.toml",
    );
    assert_eq!(rows.len(), 19);
    assert_scatter_as_predicted(&rows);
}

#[test]
fn tern_linear_steps_scatter_as_predicted() {
    let (_, rows) = monte_carlo("campaigns/tern_2026.camp", "campaigns/tern_fgm.twin.toml");
    assert_eq!(rows.len(), 4);
    assert_scatter_as_predicted(&rows);
}
