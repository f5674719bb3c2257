//! The vocabulary of `results.json`: which keys are quantities, their units, their numeric
//! leaves by name (`sigma.x`, `phi.y.z`, `b_or_ent.x.c1`) and the 1σ each entry gives them.
//! The calibration files, the comparison with the printed report and `diff` all name a
//! quantity this way.

use serde_json::Value;
use std::collections::BTreeMap;

/// The kinds of step, as `results.json` lists them.
pub const KINDS: [&str; 4] = ["linear", "offset", "frequency", "thermal"];

/// Keys that name, count or configure rather than measure, and the uncertainties themselves.
pub const NOT_QUANTITIES: &[&str] = &[
    "id",
    "file",
    "kind",
    "position",
    "r_nom",
    "offset_trend_order",
    "field_duration_s",
    "field_dwell_s",
    "samples_used",
    "blocks_used",
    "order",
    "inputs",
    "dropped",
    "initial_step",
    "corner_method",
    "nominal_rate_hz",
    "pairs",
    "positions",
    "coefficient_std",
    "coefficient_covariance",
    "excluded",
    "freq_hz",
    "statistical",
    "reproducibility",
    "systematic",
    "systematic_components",
    "total",
];

/// A numeric leaf: its name below the key and its value.
pub fn leaves(value: &Value, name: &str, thermal: bool, out: &mut Vec<(String, f64)>) {
    const AXES: [&str; 3] = ["x", "y", "z"];
    match value {
        Value::Number(n) => {
            if let Some(x) = n.as_f64() {
                out.push((name.to_owned(), x));
            }
        }
        Value::Array(items) => {
            let innermost = items.iter().all(Value::is_number);
            for (i, item) in items.iter().enumerate() {
                let label = if thermal && innermost {
                    format!("c{i}")
                } else if items.len() == 3 {
                    AXES[i].to_owned()
                } else {
                    i.to_string()
                };
                leaves(item, &format!("{name}.{label}"), thermal, out);
            }
        }
        Value::Object(map) => {
            for (key, item) in map {
                if !NOT_QUANTITIES.contains(&key.as_str()) {
                    leaves(item, &format!("{name}.{key}"), thermal, out);
                }
            }
        }
        _ => {}
    }
}

/// The 1σ with which a second run of the same campaign and facility would give each leaf of
/// `key` in `entry` (by leaf name, `sigma.x`, `amplitudes.3.ent.z`, `sigma.x.c1`): the
/// statistical and the reproducibility parts in quadrature. The facility's systematic part is
/// the same draw in both runs and does not enter a change between them; the residual-based 1σ
/// at the top of an entry is the model's, not the run-to-run one, and does not either. Empty
/// where the entry has neither part (a run without a noise model).
pub fn run_to_run_sigmas(entry: &Value, key: &str, polynomial: bool) -> BTreeMap<String, f64> {
    let mut variance: BTreeMap<String, f64> = BTreeMap::new();
    for part in ["statistical", "reproducibility"] {
        let Some(part) = entry.get(part) else {
            continue;
        };
        let found = if polynomial {
            part.get("coefficient_std").and_then(|c| c.get(key))
        } else if key == "amplitudes" {
            part.get("amplitudes_std")
        } else {
            part.get(crate::plan::uncertainty::std_key(key))
        };
        let Some(found) = found else { continue };
        let mut out = Vec::new();
        leaves(found, key, polynomial, &mut out);
        for (name, s) in out {
            // A step's angles are an object (`xy`, `xz`, `yz`), their 1σ a list in that order.
            let name = match (polynomial, key, name.rsplit_once('.')) {
                (false, "misalignment_deg", Some((head, axis))) => {
                    let pair = match axis {
                        "x" => "xy",
                        "y" => "xz",
                        _ => "yz",
                    };
                    format!("{head}.{pair}")
                }
                _ => name,
            };
            *variance.entry(name).or_default() += s * s;
        }
    }
    variance.into_iter().map(|(k, v)| (k, v.sqrt())).collect()
}

/// The unit of a quantity named `key.…`; a thermal coefficient `….c<k>` is per °C to the `k`.
pub fn unit(quantity: &str) -> Option<String> {
    let key = quantity.split('.').next().unwrap_or(quantity);
    let base = unit_of(key)?;
    let power = quantity
        .rsplit('.')
        .next()
        .and_then(|last| last.strip_prefix('c'))
        .and_then(|k| k.parse::<u32>().ok());
    Some(per_degree(base, power.unwrap_or(0) as usize))
}

/// The unit of a polynomial's coefficient `c_k` in the temperature: `unit` per °C^k
/// (`enT`, `enT/°C`, `enT/°C^2`).
pub fn per_degree(unit: &str, k: usize) -> String {
    match k {
        0 => unit.to_owned(),
        1 => format!("{unit}/°C"),
        k => format!("{unit}/°C^{k}"),
    }
}

/// The unit of a parameter, from its key (`_nt`, `_ent`, `_deg`, `_c`, `_hz`, `_s`) or its
/// name (`phi`, `sigma`, … are ratios of enT to nT).
pub fn unit_of(key: &str) -> Option<&'static str> {
    let suffixes = [
        ("_std_deg", "deg"),
        ("_deg", "deg"),
        ("_std_ent", "enT"),
        ("_sem_ent", "enT"),
        ("_ent", "enT"),
        ("_nt", "nT"),
        ("_std_hz", "Hz"),
        ("_hz", "Hz"),
        ("_c", "°C"),
        ("_s", "s"),
    ];
    if let Some((_, unit)) = suffixes.iter().find(|(s, _)| key.ends_with(s)) {
        return Some(unit);
    }
    match key {
        "phi" | "phi_std" | "phi_reduced" | "sigma" | "sigma_std" | "omega" | "rho" | "r_nom"
        | "mounting_rotation" | "initial_rho" => Some("1"),
        _ => None,
    }
}

/// Every key of `value` (subtables as `table.key`) with a unit, and that unit.
pub fn units(value: &Value) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    if let Value::Object(map) = value {
        for (key, v) in map {
            if let Some(unit) = unit_of(key) {
                out.insert(key.clone(), unit.to_owned());
            } else if let Value::Object(inner) = v {
                for k in inner.keys() {
                    if let Some(unit) = unit_of(k) {
                        out.insert(format!("{key}.{k}"), unit.to_owned());
                    }
                }
            }
        }
    }
    out
}
