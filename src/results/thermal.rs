//! The `thermal` entries of `results.json`: a thermal fit's polynomials, their 1σ and where
//! it comes from, and the inputs it used.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::steps::{Mat3, mat3};
use crate::plan::uncertainty::Parts;

/// A `thermal` entry of `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ThermalResult {
    /// The step's name.
    pub id: String,
    /// `linear`, `offset` or `frequency`.
    pub kind: String,
    /// Ids of the steps whose results were fitted (the ones that succeeded).
    pub inputs: Vec<String>,
    /// Polynomial order.
    pub order: usize,
    /// Beyond the contract: the housekeeping channel the polynomials are in (`T_ELEC`), where
    /// not the sensor's own temperature.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_channel: Option<String>,
    /// Beyond the contract: the column of the files that holds `temperature_channel`, which
    /// `apply` reads as the temperature.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_column: Option<String>,
    /// Kind linear: `σ_i(T)`, ascending coefficients in °C.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma: Option<Vec<Vec<f64>>>,
    /// Kind linear: `ξ_xy, ξ_xz, ξ_yz (T)` \[deg\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub misalignment_deg: Option<Vec<Vec<f64>>>,
    /// Kind linear: `B^or_i(T)` \[enT\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub b_or_ent: Option<Vec<Vec<f64>>>,
    /// Kind linear: `ρ` of the first input.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_rho: Option<Mat3>,
    /// Kind linear: the first input, whose rotation is the initial one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_step: Option<String>,
    /// Kind linear: the initial rotation angles `λ, μ, ν` \[deg\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_rotation_angles_deg: Option<[f64; 3]>,
    /// Kind linear: `det ρ` of the first input.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_rho_det: Option<f64>,
    /// Kind offset: `B_off,i(T)` \[enT\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub b_off_ent: Option<Vec<Vec<f64>>>,
    /// Kind frequency: `f_3dB,i(T)` \[Hz\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f3db_hz: Option<Vec<Vec<f64>>>,
    /// Kind frequency: mean sample rate \[Hz\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_rate_mean_hz: Option<f64>,
    /// Kind frequency, beyond the contract: `f_s(T)`, the sample rate's polynomial in the
    /// sensor temperature \[Hz\], its 1σ under `coefficient_std["sample_rate_hz"]` (one row).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_rate_hz: Option<Vec<f64>>,
    /// Kind frequency: its standard deviation over the steps \[Hz\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_rate_std_hz: Option<f64>,
    /// Beyond the contract: 1σ of every coefficient, in the order of the polynomials above
    /// (empty without degrees of freedom).
    pub coefficient_std: BTreeMap<String, Vec<Vec<f64>>>,
    /// The covariance of each axis's coefficients (row-major, in the units of
    /// `coefficient_std` squared), by quantity; absent without degrees of freedom.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub coefficient_covariance: BTreeMap<String, Vec<Vec<Vec<f64>>>>,
    /// The scatter of one input's value about each axis's polynomial, by quantity: what a run
    /// at one temperature differs from the fit by; absent without degrees of freedom.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub residual_std: BTreeMap<String, Vec<f64>>,
    /// Beyond the contract: inputs left out, as `id: reason`.
    pub dropped: Vec<String>,
    /// Beyond the contract: the statistical part of the uncertainty, predicted from the design
    /// and the noise model (`noise_model`), as `plan --predict` gives it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statistical: Option<serde_json::Value>,
    /// Beyond the contract: the reproducibility and systematic parts of the uncertainty,
    /// under the names of `statistical`, with each facility error's signed change.
    #[serde(flatten)]
    pub parts: Parts,
    /// Beyond the contract: the total 1σ, the quadrature of the statistical, reproducibility
    /// and systematic parts, under the same names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub total: Option<serde_json::Value>,
}

/// Where a thermal fit's 1σ of a coefficient comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OneSigmaFrom {
    /// The inputs' scatter about the fit.
    Scatter,
    /// The total of the statistical, reproducibility and systematic parts, where the fit has
    /// no degrees of freedom left for a scatter.
    Total,
}

impl OneSigmaFrom {
    /// Its name in the files.
    pub fn name(self) -> &'static str {
        match self {
            OneSigmaFrom::Scatter => "scatter",
            OneSigmaFrom::Total => "total",
        }
    }
}

impl ThermalResult {
    /// The 1σ of every coefficient of `key`, per axis, and where it comes from: the scatter
    /// about the fit where the fit has degrees of freedom, else its total, so that an exactly
    /// determined fit still carries the uncertainty its inputs give it.
    pub fn one_sigma(&self, key: &str) -> Option<(Vec<Vec<f64>>, OneSigmaFrom)> {
        let whole = |axes: &Vec<Vec<f64>>| axes.len() == 3 && axes.iter().all(|a| !a.is_empty());
        if let Some(scatter) = self.coefficient_std.get(key).filter(|a| whole(a)) {
            return Some((scatter.clone(), OneSigmaFrom::Scatter));
        }
        let axes = self.total.as_ref()?.get("coefficient_std")?.get(key)?;
        let total: Vec<Vec<f64>> = serde_json::from_value(axes.clone()).ok()?;
        whole(&total).then_some((total, OneSigmaFrom::Total))
    }
}

fn polys(fits: &[crate::engine::thermal::PolynomialFit; 3]) -> Vec<Vec<f64>> {
    fits.iter().map(|f| f.coefficients.clone()).collect()
}

fn poly_std(fits: &[crate::engine::thermal::PolynomialFit; 3]) -> Vec<Vec<f64>> {
    fits.iter()
        .map(|f| f.coefficient_std.clone().unwrap_or_default())
        .collect()
}

/// The covariance of each axis's coefficients, row-major, where every axis has one.
fn poly_covariance(
    fits: &[crate::engine::thermal::PolynomialFit; 3],
) -> Option<Vec<Vec<Vec<f64>>>> {
    fits.iter()
        .map(|f| {
            let c = f.covariance.as_ref()?;
            Some(
                (0..c.nrows())
                    .map(|r| (0..c.ncols()).map(|k| c[(r, k)]).collect())
                    .collect(),
            )
        })
        .collect()
}

/// The scatter of one input about each axis's polynomial, where every axis has one.
fn poly_residual_std(fits: &[crate::engine::thermal::PolynomialFit; 3]) -> Option<Vec<f64>> {
    fits.iter().map(|f| f.residual_std).collect()
}

impl ThermalResult {
    /// Records the covariance and residual scatter of `key`'s fits, where they exist.
    fn uncertainties(&mut self, key: &str, fits: &[crate::engine::thermal::PolynomialFit; 3]) {
        if let Some(c) = poly_covariance(fits) {
            self.coefficient_covariance.insert(key.to_owned(), c);
        }
        if let Some(s) = poly_residual_std(fits) {
            self.residual_std.insert(key.to_owned(), s);
        }
    }

    fn base(id: &str, kind: &str, inputs: Vec<String>, order: usize) -> Self {
        ThermalResult {
            id: id.to_string(),
            kind: kind.to_string(),
            inputs,
            order,
            temperature_channel: None,
            temperature_column: None,
            sigma: None,
            misalignment_deg: None,
            b_or_ent: None,
            initial_rho: None,
            initial_step: None,
            initial_rotation_angles_deg: None,
            initial_rho_det: None,
            b_off_ent: None,
            f3db_hz: None,
            sample_rate_mean_hz: None,
            sample_rate_hz: None,
            sample_rate_std_hz: None,
            coefficient_std: BTreeMap::new(),
            coefficient_covariance: BTreeMap::new(),
            residual_std: BTreeMap::new(),
            dropped: Vec::new(),
            statistical: None,
            parts: Parts::default(),
            total: None,
        }
    }

    /// The entry of a thermal calibration of the linear axes.
    pub fn linear(id: &str, fit: &crate::engine::thermal::ThermalLinear) -> Self {
        let mut r = Self::base(
            id,
            "linear",
            fit.steps.iter().map(|s| s.id.clone()).collect(),
            fit.order,
        );
        r.sigma = Some(polys(&fit.sigma));
        r.misalignment_deg = Some(polys(&fit.misalignment_deg));
        r.b_or_ent = Some(polys(&fit.b_or_ent));
        r.initial_rho = Some(mat3(&fit.initial_rho));
        r.initial_step = Some(fit.initial_step.clone());
        r.initial_rotation_angles_deg = Some(fit.initial_rotation_angles_deg.into());
        r.initial_rho_det = Some(fit.initial_rho_det);
        r.coefficient_std
            .insert("sigma".into(), poly_std(&fit.sigma));
        r.uncertainties("sigma", &fit.sigma);
        r.coefficient_std
            .insert("misalignment_deg".into(), poly_std(&fit.misalignment_deg));
        r.uncertainties("misalignment_deg", &fit.misalignment_deg);
        r.coefficient_std
            .insert("b_or_ent".into(), poly_std(&fit.b_or_ent));
        r.uncertainties("b_or_ent", &fit.b_or_ent);
        r.dropped = fit
            .dropped
            .iter()
            .map(|d| format!("{}: {}", d.id, d.reason))
            .collect();
        r
    }

    /// The entry of a thermal calibration of the offsets.
    pub fn offset(id: &str, fit: &crate::engine::thermal::ThermalOffset) -> Self {
        let mut r = Self::base(
            id,
            "offset",
            fit.steps.iter().map(|s| s.id.clone()).collect(),
            fit.order,
        );
        r.b_off_ent = Some(polys(&fit.offset_ent));
        r.coefficient_std
            .insert("b_off_ent".into(), poly_std(&fit.offset_ent));
        r.uncertainties("b_off_ent", &fit.offset_ent);
        r.dropped = fit
            .dropped
            .iter()
            .map(|d| format!("{}: {}", d.id, d.reason))
            .collect();
        r
    }

    /// The entry of a thermal calibration of the corner frequencies.
    pub fn frequency(id: &str, fit: &crate::engine::thermal::ThermalFrequency) -> Self {
        let mut r = Self::base(
            id,
            "frequency",
            fit.steps.iter().map(|s| s.id.clone()).collect(),
            fit.order,
        );
        r.f3db_hz = Some(polys(&fit.f3db_hz));
        r.sample_rate_mean_hz = Some(fit.sample_rate_mean_hz);
        r.sample_rate_hz = Some(fit.sample_rate_hz.coefficients.clone());
        if let Some(std) = &fit.sample_rate_hz.coefficient_std {
            r.coefficient_std
                .insert("sample_rate_hz".into(), vec![std.clone()]);
        }
        r.sample_rate_std_hz = fit.sample_rate_std_hz;
        r.coefficient_std
            .insert("f3db_hz".into(), poly_std(&fit.f3db_hz));
        r.uncertainties("f3db_hz", &fit.f3db_hz);
        r.dropped = fit
            .dropped
            .iter()
            .map(|d| format!("{}: {}", d.id, d.reason))
            .collect();
        r
    }
}
