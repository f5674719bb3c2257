//! The comparison of a run with the values its report printed: each printed number of a step's
//! `reported` block beside the number the run reproduced, and whether they agree within what
//! the printed precision and the run's own uncertainty allow.
//!
//! The tolerance is half the printed last digit (the printed value's own rounding) plus three
//! times the reproduced value's statistical and reproducibility 1σ combined, where the run gives
//! them; never the residual-based 1σ, which the twin's correlated noise makes too small, and
//! never the facility's systematic part, which a value printed from the same facility shares.
//! A value outside its tolerance is explained where the campaign's explanation claims a bound
//! it lies within, excluded where the run's own analysis does not trust it, and unexplained
//! otherwise. Each entry says what the reproduction owes to the print ([`Provenance`]).

mod provenance;

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;

pub use provenance::{Provenance, provenance};

use super::quantities::{leaves, run_to_run_sigmas, unit};
use crate::data::twin::TwinTruth;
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
    /// The reproduced value's statistical and reproducibility 1σ combined, where the run
    /// gives them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    /// `half_last_digit + 3 sigma`.
    pub tolerance: f64,
    /// `|difference| ≤ tolerance`.
    pub within: bool,
    /// Why the campaign expects a difference, where it says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explanation: Option<String>,
    /// The largest `|difference|` the explanation claims, in the quantity's unit (a bound
    /// written as a share of the printed value, resolved).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explanation_bound: Option<f64>,
    /// Why the run itself does not trust its value (an amplitude the frequency analysis
    /// excludes), where it says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excluded: Option<String>,
    /// What the reproduction owes to the printed value.
    pub provenance: Provenance,
    /// How the comparison came out.
    pub outcome: Outcome,
}

/// How one printed value compares with its reproduction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Within its tolerance.
    Within,
    /// Outside its tolerance, inside the bound of the campaign's explanation.
    Explained,
    /// Outside its tolerance, and outside any explanation's bound: a finding.
    Unexplained,
    /// Outside its tolerance where the run's own analysis does not trust its value.
    Excluded,
    /// The run has no value for it (its step failed, or it applies no such frequency).
    NotReproduced,
}

impl Outcome {
    /// What an entry with these facts comes to.
    fn of(difference: Option<f64>, tolerance: f64, bound: Option<f64>, excluded: bool) -> Outcome {
        match difference {
            None => Outcome::NotReproduced,
            Some(d) if d.abs() <= tolerance => Outcome::Within,
            Some(_) if excluded => Outcome::Excluded,
            Some(d) if bound.is_some_and(|b| d.abs() <= b) => Outcome::Explained,
            Some(_) => Outcome::Unexplained,
        }
    }
}

impl ComparisonEntry {
    /// `|difference| / tolerance`: how far outside (> 1) or inside it is.
    pub fn deviation(&self) -> Option<f64> {
        self.difference.map(|d| d.abs() / self.tolerance)
    }

    /// Reproduced, but outside its tolerance and outside what the campaign's explanation
    /// claims, and not excluded by the run: a finding. (A value not reproduced at all is
    /// counted apart: its step failed.)
    pub fn unexplained(&self) -> bool {
        self.outcome == Outcome::Unexplained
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
/// reproduced, in campaign order; `twin` is the truth the run simulated, if it did, which
/// decides each entry's provenance.
pub fn compare(
    steps: &[PlannedStep],
    results: &Value,
    twin: Option<&TwinTruth>,
) -> Vec<ComparisonEntry> {
    let mut out = Vec::new();
    for step in steps.iter().filter(|s| !s.reported.is_empty()) {
        let kind = results_key(&step.kind);
        let entry = results
            .get(kind)
            .and_then(Value::as_array)
            .and_then(|list| list.iter().find(|e| e["id"].as_str() == Some(&step.id)));
        for line in &step.reported {
            let provenance = provenance(step, &line.quantity.value, twin);
            compare_line(step, kind, entry, line, provenance, &mut out);
        }
    }
    out
}

/// The statistical and reproducibility 1σ of the amplitudes at `freq_hz`, axis by axis.
fn amplitude_sigmas(entry: Option<&Value>, freq_hz: f64) -> [Option<f64>; 3] {
    let mut variance = [None::<f64>; 3];
    for part in ["statistical", "reproducibility"] {
        let row = entry
            .and_then(|e| e.get(part))
            .and_then(|p| p.get("amplitudes_std"))
            .and_then(Value::as_array)
            .and_then(|rows| rows.iter().find(|r| r["freq_hz"].as_f64() == Some(freq_hz)));
        let Some(ent) = row.and_then(|r| r["ent"].as_array()) else {
            continue;
        };
        for (v, s) in variance.iter_mut().zip(ent) {
            if let Some(s) = s.as_f64() {
                *v = Some(v.unwrap_or(0.0) + s * s);
            }
        }
    }
    variance.map(|v| v.map(f64::sqrt))
}

fn compare_line(
    step: &PlannedStep,
    kind: &str,
    entry: Option<&Value>,
    line: &Reported,
    provenance: Provenance,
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
            let sigma = row
                .and_then(|r| r["freq_hz"].as_f64())
                .map_or([None; 3], |f| amplitude_sigmas(entry, f));
            reproduced = names
                .iter()
                .zip(ent)
                .zip(sigma)
                .filter_map(|((n, v), s)| Some((n.clone(), v.as_f64()?, s)))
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
            // A key below a quantity (`raw_std_ent.min`) takes its leaves' 1σ from the
            // quantity's (`raw_std_ent_std.min.x`), by the same leaf names.
            let sigma: BTreeMap<String, f64> = match entry {
                Some(e) => run_to_run_sigmas(e, top, polynomial),
                None => BTreeMap::new(),
            };
            for (name, x) in found {
                let s = sigma.get(&name).copied();
                reproduced.push((name, x, s));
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
        let bound = line
            .explanation
            .as_ref()
            .map(|e| e.bound.value.limit(printed.value));
        let excluded = excluded.get(i).cloned().flatten();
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
            explanation: line.explanation.as_ref().map(|e| e.text.value.clone()),
            explanation_bound: bound,
            outcome: Outcome::of(difference, tolerance, bound, excluded.is_some()),
            excluded,
            provenance,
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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct Tally {
    /// Printed values compared.
    pub compared: usize,
    /// Within their tolerance.
    pub within: usize,
    /// Outside it, within the bound of the campaign's explanation.
    pub explained: usize,
    /// Outside it and outside any explanation's bound.
    pub unexplained: usize,
    /// Outside it where the run's own analysis does not trust its value.
    pub excluded: usize,
    /// Printed values the run has no value for (a failed step), in none of the counts above.
    pub not_reproduced: usize,
}

/// The counts of a comparison (or of part of one).
pub fn tally<'a>(entries: impl IntoIterator<Item = &'a ComparisonEntry>) -> Tally {
    let mut t = Tally::default();
    for e in entries {
        t.compared += 1;
        match e.outcome {
            Outcome::Within => t.within += 1,
            Outcome::Explained => t.explained += 1,
            Outcome::Unexplained => t.unexplained += 1,
            Outcome::Excluded => t.excluded += 1,
            Outcome::NotReproduced => t.not_reproduced += 1,
        }
    }
    t
}

/// The counts of a comparison, in all and for each provenance apart: a reader weighs a value
/// the twin was given differently from one it reproduced freely.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ComparisonCounts {
    /// Every entry.
    pub all: Tally,
    /// The entries of each provenance that has any, by its name.
    pub by_provenance: BTreeMap<Provenance, Tally>,
}

/// The counts of `entries`, in all and by provenance.
pub fn counts(entries: &[ComparisonEntry]) -> ComparisonCounts {
    let mut by_provenance = BTreeMap::new();
    for p in Provenance::ALL {
        let of: Vec<&ComparisonEntry> = entries.iter().filter(|e| e.provenance == p).collect();
        if !of.is_empty() {
            by_provenance.insert(p, tally(of));
        }
    }
    ComparisonCounts {
        all: tally(entries),
        by_provenance,
    }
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
