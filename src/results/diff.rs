//! The comparison of two runs' `results.json`: every quantity of every step both computed, its
//! change in its unit and, where both runs give a 1σ, in units of the difference's 1σ
//! (`√(σ_a² + σ_b²)`), so "within noise" has a number. Each run's 1σ is the one a second run
//! of the same campaign and facility scatters by: its statistical and reproducibility parts
//! ([`super::quantities::run_to_run_sigmas`]). The facility's systematic part is one draw for
//! every run and cancels in a change; the residual-based 1σ, the model's, does not enter.

use serde::Serialize;
use serde_json::{Value, json};

use super::instrument::{InstrumentCalibration, Polynomials};
use super::quantities::{KINDS, NOT_QUANTITIES, leaves, run_to_run_sigmas, unit};

/// One quantity of one step in both runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// `linear`, `offset`, `frequency` or `thermal`.
    pub kind: String,
    /// The step's id.
    pub step: String,
    /// The quantity: its key and, for vectors and matrices, the axis or element
    /// (`sigma.x`, `phi.y.z`, `amplitudes.3.ent.x`, `sigma.x.c1` for a coefficient).
    pub quantity: String,
    /// Its unit (`1` for a ratio; `1/°C`, `enT/°C^2` for a thermal coefficient), where the
    /// key says it.
    pub unit: Option<String>,
    /// Its value in the first run.
    pub a: f64,
    /// Its value in the second run.
    pub b: f64,
    /// `b − a`.
    pub change: f64,
    /// The 1σ of the change, where both runs give one.
    pub sigma: Option<f64>,
    /// `change / sigma`.
    pub change_sigma: Option<f64>,
}

/// The comparison of two runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Quantities compared.
    pub compared: usize,
    /// Those that differ at all.
    pub changed: usize,
    /// Those with a 1σ.
    pub with_sigma: usize,
    /// The largest `|change| / σ`.
    pub max_change_sigma: f64,
    /// Every quantity that differs, the largest in σ first, then those without a σ.
    pub changes: Vec<Change>,
    /// Steps computed only by the first run, as `kind id`.
    pub only_in_a: Vec<String>,
    /// Steps computed only by the second run.
    pub only_in_b: Vec<String>,
    /// Whether the two runs are of the same campaign file (equal sha256).
    pub same_campaign: bool,
    /// What the 1σ of a change is made of, in words.
    pub sigma_basis: String,
}

/// `erfc(x)` for `x ≥ 0` (Chebyshev fit, relative error below 1.2·10⁻⁷).
fn erfc(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.5 * x.abs());
    let poly = -x * x - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// The `z ≥ 0` at which a Gaussian's two tails hold `p`: `erfc(z/√2) = p`, by bisection.
fn two_sided_z(p: f64) -> f64 {
    let (mut low, mut high) = (0.0_f64, 40.0_f64);
    for _ in 0..200 {
        let mid = 0.5 * (low + high);
        if erfc(mid / std::f64::consts::SQRT_2) > p {
            low = mid;
        } else {
            high = mid;
        }
    }
    0.5 * (low + high)
}

/// The largest `|change| / σ` that `quantities` changes of run-to-run scatter alone exceed as
/// rarely as one change exceeds `n_sigma` (Šidák's correction for looking at many at once):
/// over a thousand quantities, chance alone gives a 3σ change most of the time, and a 4.7σ one
/// as rarely as one quantity gives 3σ.
pub fn family_threshold(n_sigma: f64, quantities: usize) -> f64 {
    if quantities <= 1 {
        return n_sigma;
    }
    let p_one = erfc(n_sigma / std::f64::consts::SQRT_2);
    let p_each = -((-p_one).ln_1p() / quantities as f64).exp_m1();
    two_sided_z(p_each)
}

/// What [`Comparison::sigma_basis`] says.
fn sigma_basis(same_campaign: bool) -> String {
    let parts = "each run's statistical and reproducibility 1σ in quadrature; the facility's \
                 systematic part is one draw for every run of a campaign and facility and \
                 cancels in a change between them";
    if same_campaign {
        parts.to_owned()
    } else {
        format!(
            "{parts}; the runs are of different campaign files: where they used different \
             facilities, their systematic parts do not cancel and the change is rated too \
             strictly"
        )
    }
}

/// Every quantity of one entry: its name, value and run-to-run 1σ.
fn quantities(entry: &Value, thermal: bool) -> Vec<(String, f64, Option<f64>)> {
    let Some(map) = entry.as_object() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (key, value) in map {
        if NOT_QUANTITIES.contains(&key.as_str()) || key.contains("_std") || key.contains("_sem") {
            continue;
        }
        // A thermal fit's polynomials have coefficients; its initial rotation does not.
        let polynomial = thermal && !key.starts_with("initial");
        let mut found = Vec::new();
        leaves(value, key, polynomial, &mut found);
        let sigma = run_to_run_sigmas(entry, key, polynomial);
        for (name, x) in found {
            let s = sigma.get(&name).copied();
            out.push((name, x, s));
        }
    }
    out
}

/// A `calibration.toml` as the results of the steps its numbers come from, so that two of them
/// compare as two runs do: each polynomial as its thermal fit's entry, ρ₀ and its angles as
/// the linear step's, the sample rate as the frequency fit's. Each coefficient's 1σ is the
/// file's, the scatter of the repeated runs about the fit (their statistical and
/// reproducibility parts), or where the fit had no scatter its total, which rates a change
/// too leniently by the facility's part.
pub fn calibration_as_results(calibration: &InstrumentCalibration) -> Value {
    let mut thermal: Vec<Value> = Vec::new();
    let mut add = |p: &Polynomials, key: &str| {
        let entry = match thermal.iter_mut().find(|e| e["id"] == p.step.as_str()) {
            Some(e) => e,
            None => {
                thermal.push(json!({ "id": p.step, "statistical": { "coefficient_std": {} } }));
                thermal.last_mut().expect("just pushed")
            }
        };
        entry[key] = json!(p.coefficients);
        entry["statistical"]["coefficient_std"][key] = json!(p.coefficient_std);
    };
    add(&calibration.sensitivity, "sigma");
    add(&calibration.misalignment_deg, "misalignment_deg");
    add(&calibration.offset_ent, "b_off_ent");
    if let Some(corner) = &calibration.corner_hz {
        add(corner, "f3db_hz");
    }
    let r = &calibration.rotation;
    let mut rotation = json!({
        "id": r.step,
        "rho": r.rho,
        "rotation_angles_deg": r.rotation_angles_deg,
        "model_error_nt": { "std": calibration.model_error_nt },
    });
    if let Some(std) = r.rotation_angles_std_deg {
        rotation["statistical"] = json!({ "rotation_angles_std_deg": std });
    }
    let mut results = json!({
        "format": "fluxcamp-results/calibration",
        "campaign": { "source_sha256": calibration.provenance.campaign_sha256 },
        "linear": [rotation],
        "thermal": thermal,
    });
    if let Some(rate) = &calibration.sample_rate {
        results["frequency"] = json!([{ "id": rate.step, "fs_mean_hz": rate.mean_hz }]);
    }
    results
}

/// Compares the results of run `a` with those of run `b`.
pub fn compare(a: &Value, b: &Value) -> Comparison {
    let same_campaign = a["campaign"]["source_sha256"] == b["campaign"]["source_sha256"];
    let mut changes = Vec::new();
    let (mut compared, mut only_in_a, mut only_in_b) = (0, Vec::new(), Vec::new());
    let entries = |r: &Value, kind: &str| -> Vec<Value> {
        r.get(kind)
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default()
    };
    for kind in KINDS {
        let (left, right) = (entries(a, kind), entries(b, kind));
        let id = |e: &Value| e["id"].as_str().unwrap_or_default().to_owned();
        for l in &left {
            let Some(r) = right.iter().find(|r| id(r) == id(l)) else {
                only_in_a.push(format!("{kind} {}", id(l)));
                continue;
            };
            let thermal = kind == "thermal";
            let theirs = quantities(r, thermal);
            for (name, x, sx) in quantities(l, thermal) {
                let Some((_, y, sy)) = theirs.iter().find(|(n, ..)| *n == name) else {
                    continue;
                };
                compared += 1;
                if x.to_bits() == y.to_bits() {
                    continue;
                }
                let sigma = match (sx, sy) {
                    (Some(p), Some(q)) if (p * p + q * q) > 0.0 => Some((p * p + q * q).sqrt()),
                    _ => None,
                };
                let change = y - x;
                changes.push(Change {
                    kind: kind.to_owned(),
                    step: id(l),
                    unit: unit(&name),
                    quantity: name,
                    a: x,
                    b: *y,
                    change,
                    sigma,
                    change_sigma: sigma.map(|s| change / s),
                });
            }
        }
        for r in &right {
            if !left.iter().any(|l| id(l) == id(r)) {
                only_in_b.push(format!("{kind} {}", id(r)));
            }
        }
    }
    changes.sort_by(|p, q| {
        let size = |c: &Change| c.change_sigma.map_or(-1.0, f64::abs);
        size(q).total_cmp(&size(p))
    });
    Comparison {
        compared,
        changed: changes.len(),
        with_sigma: changes.iter().filter(|c| c.sigma.is_some()).count(),
        max_change_sigma: changes
            .iter()
            .filter_map(|c| c.change_sigma.map(f64::abs))
            .fold(0.0, f64::max),
        changes,
        only_in_a,
        only_in_b,
        same_campaign,
        sigma_basis: sigma_basis(same_campaign),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// A run whose σ's run-to-run 1σ is 0.001 (statistical 0.0006 and reproducibility 0.0008
    /// in quadrature), ξ's the statistical [0.01, 0.02, 0.03]; the residual-based 1σ at the top
    /// of the entry, which a change between runs does not take, is far off both.
    fn run(sigma_x: f64, extra: bool) -> Value {
        let mut linear = vec![json!({
            "id": "a", "file": "f", "position": 1, "samples_used": 10,
            "sigma": [sigma_x, 1.0, 1.0], "sigma_std": [1.0, 1.0, 1.0],
            "misalignment_deg": { "xy": 90.0, "xz": 90.1, "yz": 89.9 },
            "misalignment_std_deg": [1.0, 1.0, 1.0],
            "b_or_mean_nt": [1.0, 2.0, 3.0],
            "statistical": {
                "sigma_std": [0.0006, 0.0006, 0.0006],
                "misalignment_std_deg": [0.01, 0.02, 0.03],
            },
            "reproducibility": { "sigma_std": [0.0008, 0.0008, 0.0008] },
            "systematic": { "sigma_std": [5.0, 5.0, 5.0] },
        })];
        if extra {
            linear.push(json!({ "id": "b", "sigma": [1.0, 1.0, 1.0] }));
        }
        json!({
            "campaign": { "source_sha256": "0" },
            "linear": linear,
            "thermal": [{ "id": "t", "sigma": [[1.0, 1e-5], [1.0, 2e-5], [1.0, 3e-5]],
                          "coefficient_std": { "sigma": [[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]] },
                          "statistical": { "coefficient_std":
                              { "sigma": [[1e-4, 1e-6], [1e-4, 1e-6], [1e-4, 1e-6]] } } }],
        })
    }

    #[test]
    fn the_threshold_over_many_quantities_is_as_rare_as_one_over_one() {
        // One quantity: the threshold itself. A thousand: P(max |z| > z) = P(|z₁| > 3).
        assert!((family_threshold(3.0, 1) - 3.0).abs() < 1e-12);
        let z = family_threshold(3.0, 1000);
        let p_one = erfc(3.0 / std::f64::consts::SQRT_2);
        assert!((p_one - 2.699_796e-3).abs() < 1e-8, "{p_one}");
        let p_max = 1.0 - (1.0 - erfc(z / std::f64::consts::SQRT_2)).powi(1000);
        assert!((p_max - p_one).abs() < 1e-7, "{z}: {p_max}");
        assert!((4.6..4.8).contains(&z), "{z}");
    }

    #[test]
    fn a_run_compared_with_itself_has_no_change() {
        let c = compare(&run(0.998, false), &run(0.998, false));
        assert_eq!((c.changed, c.max_change_sigma), (0, 0.0));
        assert_eq!(c.compared, 3 + 3 + 3 + 6);
        assert!(c.same_campaign);
    }

    #[test]
    fn a_change_is_given_in_its_unit_and_in_sigma_of_the_difference() {
        let mut b = run(0.998, true);
        b["thermal"][0]["sigma"][1][1] = json!(2e-5 + 2.0 * 2f64.sqrt() * 1e-6);
        let c = compare(&run(0.997, false), &b);
        assert_eq!(c.only_in_b, ["linear b"]);
        assert_eq!(c.changed, 2);
        let find = |q: &str| c.changes.iter().find(|x| x.quantity == q).expect("changed");
        // The largest in σ comes first.
        assert_eq!(c.changes[0].quantity, "sigma.y.c1");
        let sigma_x = find("sigma.x");
        assert_eq!(sigma_x.quantity, "sigma.x");
        assert_eq!(sigma_x.unit.as_deref(), Some("1"));
        assert!((sigma_x.change - 0.001).abs() < 1e-12);
        assert!((sigma_x.change_sigma.expect("a 1σ") - 0.001 / (2f64.sqrt() * 0.001)).abs() < 1e-9);
        let coefficient = find("sigma.y.c1");
        assert_eq!(coefficient.quantity, "sigma.y.c1");
        assert_eq!(coefficient.unit.as_deref(), Some("1/°C"));
        assert!((coefficient.change_sigma.expect("a 1σ") - 2.0).abs() < 1e-6);
        assert!((c.max_change_sigma - 2.0).abs() < 1e-6);
    }

    #[test]
    fn misalignment_angles_pair_with_their_1sigma_in_order() {
        let mut b = run(0.998, false);
        b["linear"][0]["misalignment_deg"]["yz"] = json!(89.96);
        let c = compare(&run(0.998, false), &b);
        assert_eq!(c.changes[0].quantity, "misalignment_deg.yz");
        assert_eq!(c.changes[0].unit.as_deref(), Some("deg"));
        let expected = 0.06 / (2f64.sqrt() * 0.03);
        assert!((c.changes[0].change_sigma.expect("a 1σ") - expected).abs() < 1e-6);
    }
}
