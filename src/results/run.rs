//! The whole `results.json` of a run: the campaign it computed, each kind of step's results,
//! the failures and the comparison with the printed report.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::comparison::{ComparisonCounts, ComparisonEntry};
use super::steps::{FrequencyResult, LinearResult, OffsetResult};
use super::thermal::ThermalResult;
use crate::data::source::Provenance;

/// The format of `results.json` this fluxcamp writes.
pub const RESULTS_FORMAT: &str = "fluxcamp-results/1";

/// A step that could not be computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Failure {
    /// The step.
    pub step: String,
    /// The file it reads, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Why it failed.
    pub error: String,
}

/// The campaign a run computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CampaignInfo {
    /// The campaign's title.
    pub name: String,
    /// The report it reproduces.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub document: Option<String>,
    /// sha256 of the campaign file.
    #[schemars(pattern(r"^[0-9a-f]{64}$"))]
    pub source_sha256: String,
    /// Beyond the contract: where the data came from.
    pub data_source: String,
    /// Beyond the contract: sha256 of every data file read, by file name.
    pub data_sha256: BTreeMap<String, String>,
    /// Beyond the contract: where the data came from, for machines (`kind` twin with its
    /// seed, or recorded with the data root).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data: Option<Provenance>,
    /// Beyond the contract: the fluxcamp that computed the results.
    #[serde(default)]
    pub fluxcamp_version: String,
}

/// The whole `results.json` of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Results {
    /// `fluxcamp-results/1`.
    pub format: String,
    /// The campaign.
    pub campaign: CampaignInfo,
    /// Linear calibrations.
    pub linear: Vec<LinearResult>,
    /// Offset calculations.
    pub offset: Vec<OffsetResult>,
    /// Frequency analyses.
    pub frequency: Vec<FrequencyResult>,
    /// Thermal fits.
    pub thermal: Vec<ThermalResult>,
    /// Steps that could not be computed.
    pub failures: Vec<Failure>,
    /// The values the report printed beside those the run reproduced, for steps that carry
    /// a `reported` block, in campaign order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub comparison: Vec<ComparisonEntry>,
    /// How the comparison came out, in all and for each provenance apart, where there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comparison_counts: Option<ComparisonCounts>,
    /// Beyond the contract: the noise model the steps' `statistical` parts are predicted
    /// from (`from`, `model`), where the run has one (a twin, or the instrument block's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_model: Option<serde_json::Value>,
    /// Beyond the contract: the sensor, field range and mode each step calibrated, by step,
    /// for an instrument that declares them (every sensor and range has its own parameters).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parts: BTreeMap<String, PartResult>,
}

/// The part of the instrument one step calibrated.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PartResult {
    /// The sensor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<String>,
    /// The field range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<String>,
    /// The recording mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<String>,
    /// The sensor's columns in the files, where they are not the format's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<crate::data::SensorColumns>,
    /// Engineering nT per count of each raw axis, where the sensor or range declares its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conversion_nt_per_count: Option<[f64; 3]>,
}

impl PartResult {
    /// `outboard/R2`: the sensor and range, the group a calibration belongs to.
    pub fn label(&self) -> Option<String> {
        crate::plan::part::part_label(self.sensor.as_deref(), self.range.as_deref())
    }
}

impl Results {
    /// The sensor and range `step` calibrated, as [`PartResult::label`] writes them.
    pub fn part_of(&self, step: &str) -> Option<String> {
        self.parts.get(step).and_then(PartResult::label)
    }
}
