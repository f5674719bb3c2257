//! The comparison of a run with the values its report printed: each printed number of a step's
//! `reported` block beside the number the run reproduced, and whether they agree within what
//! the printed precision and the run's own uncertainty allow.
//!
//! The tolerance is half the printed last digit (the printed value's own rounding) plus three
//! times the reproduced value's 1σ, where the run gives one (`sigma_std`, `phi_std`, the angles'
//! and offsets' 1σ, a thermal fit's coefficient 1σ). A value outside its tolerance is either
//! explained by the campaign (the line's text) or reported as unexplained.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::quantities::{leaves, sigmas, unit};
use crate::plan::{PlannedKind, PlannedStep};
use crate::syntax::reported::{Printed, Reported};

/// One printed number beside its reproduction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ComparisonEntry {
    /// The step's id.
    pub step: String,
    /// The report section it reproduces.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub section: Option<String>,
    /// The quantity, named as `fluxcamp diff` names it (`sigma.x`, `phi.y.z`, `b_or_ent.x.c1`,
    /// `amplitudes.x`).
    pub quantity: String,
    /// For an amplitude, the applied frequency (Hz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_hz: Option<f64>,
    /// Its unit, where its key says it (`1` for a ratio).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// The value as the report prints it.
    pub printed_text: String,
    /// The printed value.
    pub printed: f64,
    /// What the run reproduced; absent where the run has no such value (a failed step, an
    /// amplitude at a frequency the program does not apply). No output holds a `null`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reproduced: Option<f64>,
    /// `reproduced − printed`, where reproduced.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub difference: Option<f64>,
    /// Half the printed last digit.
    pub half_last_digit: f64,
    /// The reproduced value's 1σ, where the run gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    /// `half_last_digit + 3 sigma`.
    pub tolerance: f64,
    /// `|difference| ≤ tolerance`.
    pub within: bool,
    /// Why the campaign expects a difference, where it says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explanation: Option<String>,
    /// Why the run itself does not trust its value (an amplitude the frequency analysis
    /// excludes), where it says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excluded: Option<String>,
}

impl ComparisonEntry {
    /// `|difference| / tolerance`: how far outside (> 1) or inside it is.
    pub fn deviation(&self) -> Option<f64> {
        self.difference.map(|d| d.abs() / self.tolerance)
    }

    /// Reproduced, but outside its tolerance with no explanation from the campaign or the run:
    /// a finding. (A value not reproduced at all is counted apart: its step failed.)
    pub fn unexplained(&self) -> bool {
        self.reproduced.is_some()
            && !self.within
            && self.explanation.is_none()
            && self.excluded.is_none()
    }
}

/// The key under which `results.json` lists steps of this kind.
fn results_key(kind: &PlannedKind) -> &'static str {
    match kind {
        PlannedKind::Linear { .. } => "linear",
        PlannedKind::Offset { .. } => "offset",
        PlannedKind::Frequency { .. } => "frequency",
        PlannedKind::Thermal { .. } => "thermal",
    }
}

/// Every printed value of every step beside what `results` (a run's `results.json`, as JSON)
/// reproduced, in campaign order.
pub fn compare(steps: &[PlannedStep], results: &Value) -> Vec<ComparisonEntry> {
    let mut out = Vec::new();
    for step in steps.iter().filter(|s| !s.reported.is_empty()) {
        let kind = results_key(&step.kind);
        let entry = results
            .get(kind)
            .and_then(Value::as_array)
            .and_then(|list| list.iter().find(|e| e["id"].as_str() == Some(&step.id)));
        for line in &step.reported {
            compare_line(step, kind, entry, line, &mut out);
        }
    }
    out
}

fn compare_line(
    step: &PlannedStep,
    kind: &str,
    entry: Option<&Value>,
    line: &Reported,
    out: &mut Vec<ComparisonEntry>,
) {
    let key = line.quantity.value.as_str();
    // The reproduced leaves of this quantity, named and with their 1σ.
    let mut reproduced: Vec<(String, f64, Option<f64>)> = Vec::new();
    let mut excluded: Vec<Option<String>> = Vec::new();
    let names: Vec<String>;
    if let Some(at_hz) = &line.at_hz {
        names = ["x", "y", "z"].map(|a| format!("{key}.{a}")).to_vec();
        // Matched to the run's amplitude at the frequency as printed (`79.400` to 0.0005 Hz).
        let half = 0.5 * at_hz.resolution;
        let row = entry
            .and_then(|e| e.get("amplitudes"))
            .and_then(Value::as_array)
            .and_then(|rows| {
                rows.iter().find(|r| {
                    r["freq_hz"]
                        .as_f64()
                        .is_some_and(|f| (f - at_hz.value).abs() <= half.max(1e-9))
                })
            });
        if let Some(row) = row {
            excluded = ["x", "y", "z"]
                .map(|a| row["excluded"][a].as_str().map(str::to_owned))
                .to_vec();
        }
        if let Some(ent) = row.and_then(|r| r["ent"].as_array()) {
            reproduced = names
                .iter()
                .zip(ent)
                .filter_map(|(n, v)| Some((n.clone(), v.as_f64()?, None)))
                .collect();
        }
    } else {
        let polynomial = kind == "thermal" && !key.starts_with("initial");
        let mut path = key.split('.');
        let top = path.next().unwrap_or(key);
        let mut value = entry.and_then(|e| e.get(top));
        for part in path {
            value = value.and_then(|v| v.get(part));
        }
        if let Some(value) = value {
            let mut found = Vec::new();
            leaves(value, key, polynomial, &mut found);
            let sigma = if key.contains('.') {
                None
            } else {
                entry
                    .and_then(|e| sigmas(e, key, polynomial))
                    .filter(|s| s.len() == found.len())
            };
            for (i, (name, x)) in found.into_iter().enumerate() {
                reproduced.push((name, x, sigma.as_ref().map(|s| s[i])));
            }
        }
        if reproduced.len() == line.values.len() {
            names = reproduced.iter().map(|(n, ..)| n.clone()).collect();
        } else {
            names = default_names(key, line.values.len(), polynomial);
            reproduced.clear();
        }
    }
    for (i, printed) in line.values.iter().enumerate() {
        let quantity = names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("{key}.{i}"));
        let found = reproduced.get(i);
        let half = 0.5 * printed.resolution;
        let sigma = found.and_then(|(_, _, s)| *s).filter(|s| s.is_finite());
        let tolerance = half + 3.0 * sigma.unwrap_or(0.0);
        let value = found.map(|(_, x, _)| *x);
        let difference = value.map(|x| x - printed.value);
        out.push(ComparisonEntry {
            step: step.id.clone(),
            section: step.section.clone(),
            unit: if line.at_hz.is_some() {
                Some("enT".to_owned())
            } else {
                unit(&quantity)
            },
            quantity,
            at_hz: line.at_hz.as_ref().map(|f| f.value),
            printed_text: printed_text(printed),
            printed: printed.value,
            reproduced: value,
            difference,
            half_last_digit: half,
            sigma,
            tolerance,
            within: difference.is_some_and(|d| d.abs() <= tolerance),
            explanation: line.explanation.as_ref().map(|e| e.value.clone()),
            excluded: excluded.get(i).cloned().flatten(),
        });
    }
}

/// The names a quantity's values would have when the run has no (or another number of)
/// values for it: axis by axis, element by element.
fn default_names(key: &str, count: usize, polynomial: bool) -> Vec<String> {
    const AXES: [&str; 3] = ["x", "y", "z"];
    match count {
        1 => vec![key.to_owned()],
        3 => AXES.iter().map(|a| format!("{key}.{a}")).collect(),
        9 => AXES
            .iter()
            .flat_map(|r| AXES.iter().map(move |c| format!("{key}.{r}.{c}")))
            .collect(),
        n if polynomial && n % 3 == 0 => AXES
            .iter()
            .flat_map(|a| (0..n / 3).map(move |k| format!("{key}.{a}.c{k}")))
            .collect(),
        n => (0..n).map(|i| format!("{key}.{i}")).collect(),
    }
}

/// A printed value written again in its printed precision: `+89°41′1″` for an angle given so,
/// `0.020` for a number printed with three decimals, `-1.78666e-5` for a small coefficient.
pub fn printed_text(p: &Printed) -> String {
    if !p.text.is_empty() {
        return p.text.clone();
    }
    if p.dms {
        let total_s =
            (p.value.abs() * 3600.0 / (p.resolution * 3600.0)).round() * p.resolution * 3600.0;
        let decimals = decimals_of(p.resolution * 3600.0);
        let degrees = (total_s / 3600.0).floor();
        let minutes = ((total_s - degrees * 3600.0) / 60.0).floor();
        let seconds = total_s - degrees * 3600.0 - minutes * 60.0;
        let sign = if p.value < 0.0 { '-' } else { '+' };
        return format!("{sign}{degrees}°{minutes}′{seconds:.decimals$}″");
    }
    let magnitude = p.value.abs();
    if magnitude != 0.0 && !(1e-3..1e6).contains(&magnitude) {
        let digits = (magnitude.log10().floor() - p.resolution.log10())
            .round()
            .max(0.0) as usize;
        return format!("{:.digits$e}", p.value);
    }
    format!("{:.*}", decimals_of(p.resolution), p.value)
}

/// Decimals that show one unit of `resolution` (`0.001` → 3, `1` → 0).
fn decimals_of(resolution: f64) -> usize {
    (-resolution.log10()).round().max(0.0) as usize
}

/// How a comparison came out: the counts a report and a summary quote.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Tally {
    /// Printed values compared.
    pub compared: usize,
    /// Within their tolerance.
    pub within: usize,
    /// Outside it, with the campaign's explanation or the run's reason for excluding it.
    pub explained: usize,
    /// Outside it with no explanation.
    pub unexplained: usize,
    /// Printed values the run has no value for (a failed step), in none of the counts above.
    pub not_reproduced: usize,
}

/// The counts of a comparison (or of part of one).
pub fn tally<'a>(entries: impl IntoIterator<Item = &'a ComparisonEntry>) -> Tally {
    let mut t = Tally::default();
    for e in entries {
        t.compared += 1;
        if e.reproduced.is_none() {
            t.not_reproduced += 1;
        } else if e.within {
            t.within += 1;
        } else if e.unexplained() {
            t.unexplained += 1;
        } else {
            t.explained += 1;
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax::span::Span;

    fn printed(value: f64, resolution: f64, dms: bool) -> Printed {
        Printed {
            value,
            resolution,
            dms,
            span: Span::new(0, 0),
            text: String::new(),
        }
    }

    #[test]
    fn printed_values_are_written_in_their_precision() {
        let arcsec = 1.0 / 3600.0;
        assert_eq!(
            printed_text(&printed(89.0 + 41.0 / 60.0 + 1.0 / 3600.0, arcsec, true)),
            "+89°41′1″"
        );
        assert_eq!(
            printed_text(&printed(-(33.0 / 60.0 + 16.0 / 3600.0), arcsec, true)),
            "-0°33′16″"
        );
        assert_eq!(printed_text(&printed(0.02, 0.001, false)), "0.020");
        assert_eq!(
            printed_text(&printed(-1.78666e-5, 1e-10, false)),
            "-1.78666e-5"
        );
        assert_eq!(printed_text(&printed(10.0, 1e-4, false)), "10.0000");
    }
}
