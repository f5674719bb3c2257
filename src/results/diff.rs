//! The comparison of two runs' `results.json`: every quantity of every step both computed, its
//! change in its unit and, where both runs give a 1σ, in units of the difference's 1σ
//! (`√(σ_a² + σ_b²)`), so "within noise" has a number.

use serde::Serialize;
use serde_json::Value;

use super::quantities::{KINDS, NOT_QUANTITIES, leaves, sigmas, unit};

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
}

/// Every quantity of one entry: its name, value and 1σ.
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
        let sigma = sigmas(entry, key, polynomial).filter(|s| s.len() == found.len());
        for (i, (name, x)) in found.into_iter().enumerate() {
            out.push((name, x, sigma.as_ref().map(|s| s[i])));
        }
    }
    out
}

/// Compares the results of run `a` with those of run `b`.
pub fn compare(a: &Value, b: &Value) -> Comparison {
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
        same_campaign: a["campaign"]["source_sha256"] == b["campaign"]["source_sha256"],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn run(sigma_x: f64, extra: bool) -> Value {
        let mut linear = vec![json!({
            "id": "a", "file": "f", "position": 1, "samples_used": 10,
            "sigma": [sigma_x, 1.0, 1.0], "sigma_std": [0.001, 0.001, 0.001],
            "misalignment_deg": { "xy": 90.0, "xz": 90.1, "yz": 89.9 },
            "misalignment_std_deg": [0.01, 0.02, 0.03],
            "b_or_mean_nt": [1.0, 2.0, 3.0],
        })];
        if extra {
            linear.push(json!({ "id": "b", "sigma": [1.0, 1.0, 1.0] }));
        }
        json!({
            "campaign": { "source_sha256": "0" },
            "linear": linear,
            "thermal": [{ "id": "t", "sigma": [[1.0, 1e-5], [1.0, 2e-5], [1.0, 3e-5]],
                          "coefficient_std": { "sigma": [[1e-4, 1e-6], [1e-4, 1e-6], [1e-4, 1e-6]] } }],
        })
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
