//! The instrument's calibration in one file, `calibration.toml`: everything ground software
//! needs to calibrate the sensor at any temperature the campaign covered, from the thermal
//! fits of one run. The sensitivity σ(T), the misalignment angles ξ(T) and the sensor offset
//! B_off(T) are polynomials in the sensor temperature, each with the covariance of its
//! coefficients and the scatter of one run about it, so that the 1σ of a calibrated sample
//! follows; the rotation ρ₀ is the initial step's; the corner f_3dB(T) and the true sample rate
//! complete it where the campaign fits them.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::parameters::{Context, FileProvenance, inputs_range};
use super::run::Results;
use super::steps::{LinearResult, Mat3};
use super::thermal::{OneSigmaFrom, ThermalResult};

/// How far beyond its fits' inputs the calibration is declared valid \[°C\]: the inputs'
/// temperatures are the means of runs whose samples scatter about them, so that a run at an
/// edge temperature would otherwise fall half outside; half a degree of a polynomial fitted over
/// tens of degrees extrapolates nothing that matters.
pub const VALIDITY_MARGIN_C: f64 = 0.5;

/// The format of the combined file; a reader refuses another.
pub const FORMAT: &str = "fluxcamp-calibration/1";

/// The model the file's numbers belong to.
pub const MODEL: &str = "B = R_nom ρ₀ ω(ξ(T)) σ(T) (B^r − B_off(T)): B^r the raw output [enT] (counts × conversion), T the sensor temperature [°C] of the sample, σ(T) the diagonal sensitivity, ω the orthogonalisation built from the angles ξ_xy, ξ_xz, ξ_yz(T) [deg] as in section 9, ρ₀ and R_nom the rotation and nominal mounting of the step ρ₀ was measured in, B_off(T) the sensor offset [enT]; polynomials Σ_k c_k T^k, coefficients ascending, one per axis (x, y, z; for ξ the pairs xy, xz, yz); matrices row-major";

/// A quantity's polynomials in the sensor temperature, one per axis, with what their
/// uncertainty needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Polynomials {
    /// The thermal fit they come from.
    pub step: String,
    /// The lowest and highest sensor temperature of the fit's inputs \[°C\].
    pub fitted_range_c: [f64; 2],
    /// Ascending coefficients per axis, `c_k` in the unit per °Cᵏ.
    #[schemars(length(equal = 3))]
    pub coefficients: Vec<Vec<f64>>,
    /// 1σ of every coefficient: from the inputs' scatter about the fit, or, where the fit has
    /// as many coefficients as inputs and no scatter is left, the total of its statistical,
    /// reproducibility and systematic parts (`coefficient_std_from`).
    #[schemars(length(equal = 3))]
    pub coefficient_std: Vec<Vec<f64>>,
    /// What `coefficient_std` is: `scatter` or `total` (files written before it was stated
    /// give the scatter).
    #[serde(default = "scatter")]
    pub coefficient_std_from: String,
    /// Covariance of each axis's coefficients, row-major, with `scatter`; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<Vec<Vec<Vec<f64>>>>,
    /// The scatter of one run's value about the polynomial, per axis: what a run at one
    /// temperature differs from the fit by, beyond the fit's own uncertainty.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual_std: Option<Vec<f64>>,
    /// Every coefficient's 1σ in its parts (docs/uncertainty.md), where the run gives them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parts: Option<CoefficientParts>,
}

/// A polynomial's coefficient 1σ in the three parts and their total, per axis and coefficient,
/// and each facility error's signed change: a mission combining this file with others needs
/// to know which part is shared (the facility's, the same in every run of the campaign).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
pub struct CoefficientParts {
    /// The noise of the runs through the fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statistical: Option<Vec<Vec<f64>>>,
    /// The runs' own departures from the polynomial.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reproducibility: Option<Vec<Vec<f64>>>,
    /// The facility's errors together.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub systematic: Option<Vec<Vec<f64>>>,
    /// The quadrature of the three.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub total: Option<Vec<Vec<f64>>>,
    /// Per facility error (`coil_constant.x`, `thermometer`, …), the signed change of every
    /// coefficient at its +1σ.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub systematic_components: BTreeMap<String, Vec<Vec<f64>>>,
}

impl CoefficientParts {
    /// The parts of `key`'s coefficients in the thermal fit `fit`, or `None` where it has none.
    fn of(fit: &ThermalResult, key: &str) -> Option<CoefficientParts> {
        let read = |part: Option<&serde_json::Value>| -> Option<Vec<Vec<f64>>> {
            serde_json::from_value(part?.get("coefficient_std")?.get(key)?.clone()).ok()
        };
        let parts = CoefficientParts {
            statistical: read(fit.statistical.as_ref()),
            reproducibility: read(fit.parts.reproducibility.as_ref()),
            systematic: read(fit.parts.systematic.as_ref()),
            total: read(fit.total.as_ref()),
            systematic_components: components_of(&fit.parts.systematic_components, key),
        };
        (parts != CoefficientParts::default()).then_some(parts)
    }
}

/// Each facility error's signed change of the quantity `key`, from a result's components, for
/// the errors that change it.
fn components_of<T: serde::de::DeserializeOwned>(
    components: &BTreeMap<String, serde_json::Value>,
    key: &str,
) -> BTreeMap<String, T> {
    components
        .iter()
        .filter_map(|(name, change)| {
            Some((
                name.clone(),
                serde_json::from_value(change.get(key)?.clone()).ok()?,
            ))
        })
        .collect()
}

fn scatter() -> String {
    OneSigmaFrom::Scatter.name().to_owned()
}

/// The rotation of the sensor, as the initial step of the thermal fit measured it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Rotation {
    /// The step.
    pub step: String,
    /// Its mounting position.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<serde_json::Value>,
    /// The position's nominal rotation.
    pub r_nom: Mat3,
    /// ρ₀.
    pub rho: Mat3,
    /// λ, μ, ν \[deg\].
    pub rotation_angles_deg: [f64; 3],
    /// 1σ of the angles \[deg\], where the step gives them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_angles_std_deg: Option<[f64; 3]>,
    /// Per facility error (`alignment.x`, `coil_constant.y`, …), the signed change of every
    /// element of ρ₀ at its +1σ: the same draw as the polynomials' components of that name,
    /// so `apply` moves them together.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub systematic_components: BTreeMap<String, Mat3>,
}

/// The instrument's true sample rate over the campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SampleRate {
    /// The frequency fit it comes from.
    pub step: String,
    /// Mean over the inputs \[Hz\].
    pub mean_hz: f64,
    /// Spread over the inputs \[Hz\].
    pub std_hz: f64,
    /// `f_s(T)`: coefficients of the sample rate's polynomial in the sensor temperature,
    /// constant term first \[Hz, Hz/°C, …\]; where the clock's drift with temperature matters
    /// (time tags over a wide range of temperatures), this rather than the mean.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coefficients_hz: Vec<f64>,
    /// 1σ of each coefficient, where the fit has degrees of freedom.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coefficient_std_hz: Vec<f64>,
}

/// The instrument's timing delay: how far each axis' output lags the field it measures, from
/// the phase of the frequency steps a thermal fit is over, so that ground software can put
/// each sample at the time its field was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TimingDelay {
    /// The frequency steps it comes from.
    pub steps: Vec<String>,
    /// Per axis \[s\]: the inverse-variance mean over the steps; `null` for an axis none gives.
    pub delay_s: [Option<f64>; 3],
    /// Its 1σ \[s\], statistical, widened by the scatter between the steps where that is
    /// larger.
    pub delay_std_s: [Option<f64>; 3],
}

/// The temperatures the calibration holds at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TemperatureValidity {
    /// Where σ, ξ and B_off were all fitted \[°C\]: the overlap of their fits' ranges, widened by
    /// [`VALIDITY_MARGIN_C`].
    pub sensor_temperature_range_c: [f64; 2],
    /// The channel the temperatures were read from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_channel: Option<String>,
    /// The housekeeping channel the polynomials are in (the electronics'), where not the
    /// sensor's temperature: the range is of it, and `apply` reads its column
    /// (`part.columns.temperature`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub housekeeping_channel: Option<String>,
    /// What the range means.
    pub note: String,
}

/// `calibration.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct InstrumentCalibration {
    /// [`FORMAT`].
    pub format: String,
    /// [`MODEL`].
    pub model: String,
    /// The axes the calibrated field is given in.
    pub frame: String,
    /// Where it came from.
    /// The frames its model maps between, as identifiers (`S2:raw` → `S2:nominal`).
    pub frames: crate::results::parameters::Frames,
    /// When it was written, and the calibration and version it issues.
    #[serde(
        default,
        skip_serializing_if = "crate::results::parameters::Release::is_empty"
    )]
    pub release: crate::results::parameters::Release,
    pub provenance: FileProvenance,
    /// Where it holds.
    pub validity: TemperatureValidity,
    /// The unit of every quantity.
    pub units: BTreeMap<String, String>,
    /// σ(T).
    pub sensitivity: Polynomials,
    /// ξ_xy, ξ_xz, ξ_yz (T) \[deg\].
    pub misalignment_deg: Polynomials,
    /// B_off(T) \[enT\].
    pub offset_ent: Polynomials,
    /// ρ₀.
    pub rotation: Rotation,
    /// The rms over the linear fit's inputs of their model error's standard deviation \[nT\]:
    /// what the linear model leaves (nonlinearity and noise), per axis.
    pub model_error_nt: [f64; 3],
    /// f_3dB(T) \[Hz\], where the campaign fits it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corner_hz: Option<Polynomials>,
    /// The true sample rate, where the campaign measures it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_rate: Option<SampleRate>,
    /// The timing delay per axis, where the campaign's frequency steps give one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing_delay: Option<TimingDelay>,
    /// The sensor and range it calibrates, and how their samples are read (columns,
    /// conversion per axis), for an instrument that declares several.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<crate::results::PartResult>,
    /// Known answers of the model: raw samples at sensor temperatures across the validity and
    /// the field the model gives them, for a loader to prove itself with.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub test_vectors: Vec<crate::results::parameters::TestVector>,
}

fn polynomials(
    results: &Results,
    fit: &ThermalResult,
    key: &str,
    coefficients: Option<&Vec<Vec<f64>>>,
) -> Result<Polynomials, String> {
    let inputs: Vec<&str> = fit.inputs.iter().map(String::as_str).collect();
    let coefficients = coefficients
        .ok_or_else(|| format!("the thermal fit `{}` has no `{key}`", fit.id))?
        .clone();
    let (coefficient_std, from) = fit
        .one_sigma(key)
        .ok_or_else(|| format!("the thermal fit `{}` gives `{key}` no 1σ", fit.id))?;
    Ok(Polynomials {
        step: fit.id.clone(),
        fitted_range_c: inputs_range(results, &inputs, fit.temperature_channel.as_deref())
            .ok_or_else(|| format!("the inputs of `{}` have no temperatures", fit.id))?,
        coefficients,
        coefficient_std,
        coefficient_std_from: from.name().to_owned(),
        covariance: if from == OneSigmaFrom::Scatter {
            fit.coefficient_covariance.get(key).cloned()
        } else {
            None
        },
        residual_std: fit.residual_std.get(key).cloned(),
        parts: CoefficientParts::of(fit, key),
    })
}

/// The one thermal fit of `kind` of the sensor and range `part` (`None` for an instrument that
/// declares none), or why there is none to use.
fn the_fit<'a>(
    results: &'a Results,
    kind: &str,
    part: Option<&str>,
) -> Result<&'a ThermalResult, String> {
    let fits: Vec<&ThermalResult> = results
        .thermal
        .iter()
        .filter(|t| t.kind == kind && results.part_of(&t.id).as_deref() == part)
        .collect();
    let kind = match part {
        Some(part) => format!("{kind} ({part})"),
        None => kind.to_owned(),
    };
    match fits.as_slice() {
        [one] => Ok(one),
        [] => Err(format!("the run has no thermal {kind} fit")),
        _ => Err(format!(
            "the run has {} thermal {kind} fits ({}); which one calibrates the instrument is not stated",
            fits.len(),
            fits.iter()
                .map(|f| f.id.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// The combined calibration of a run, or why the run cannot give one (no thermal linear or
/// offset fit, or two of a kind): the sensitivity, angles and offset are all needed to
/// calibrate a sample.
pub fn instrument_calibration(
    context: &Context<'_>,
    sensor_channel: Option<&str>,
) -> Result<InstrumentCalibration, String> {
    instrument_calibration_of(context, sensor_channel, None)
}

/// The combined calibration of one sensor and range of an instrument with several (`part`,
/// `outboard/R2`), from the thermal fits of that part alone.
pub fn instrument_calibration_of(
    context: &Context<'_>,
    sensor_channel: Option<&str>,
    part: Option<&str>,
) -> Result<InstrumentCalibration, String> {
    let results = context.results;
    let linear = the_fit(results, "linear", part)?;
    let offset = the_fit(results, "offset", part)?;
    // Every polynomial is evaluated at one temperature per sample: all in one channel.
    if linear.temperature_channel != offset.temperature_channel {
        let say = |c: &Option<String>| c.clone().unwrap_or_else(|| "the sensor temperature".into());
        return Err(format!(
            "the linear fit `{}` is against {} and the offset fit `{}` against {}: a calibration holds in one temperature",
            linear.id,
            say(&linear.temperature_channel),
            offset.id,
            say(&offset.temperature_channel)
        ));
    }
    let sensitivity = polynomials(results, linear, "sigma", linear.sigma.as_ref())?;
    let misalignment_deg = polynomials(
        results,
        linear,
        "misalignment_deg",
        linear.misalignment_deg.as_ref(),
    )?;
    let offset_ent = polynomials(results, offset, "b_off_ent", offset.b_off_ent.as_ref())?;
    let initial = linear
        .initial_step
        .as_deref()
        .ok_or_else(|| format!("the thermal fit `{}` names no initial step", linear.id))?;
    let step = results
        .linear
        .iter()
        .find(|l| l.id == initial)
        .ok_or_else(|| format!("the initial step `{initial}` has no result"))?;
    let inputs: Vec<&LinearResult> = results
        .linear
        .iter()
        .filter(|l| linear.inputs.contains(&l.id))
        .collect();
    let model_error_nt = [0, 1, 2].map(|a| {
        let n = inputs.len().max(1) as f64;
        (inputs
            .iter()
            .map(|l| l.model_error_nt.std[a].powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
    });
    let frequency_fit = the_fit(results, "frequency", part);
    let (corner_hz, sample_rate) = match frequency_fit {
        Ok(f) if f.temperature_channel != linear.temperature_channel => {
            return Err(format!(
                "the frequency fit `{}` is in another temperature than the linear fit `{}`: a calibration holds in one",
                f.id, linear.id
            ));
        }
        Ok(f) => (
            Some(polynomials(results, f, "f3db_hz", f.f3db_hz.as_ref())?),
            match (f.sample_rate_mean_hz, f.sample_rate_std_hz) {
                (Some(mean_hz), Some(std_hz)) => Some(SampleRate {
                    step: f.id.clone(),
                    mean_hz,
                    std_hz,
                    coefficients_hz: f.sample_rate_hz.clone().unwrap_or_default(),
                    coefficient_std_hz: f
                        .coefficient_std
                        .get("sample_rate_hz")
                        .and_then(|rows| rows.first().cloned())
                        .unwrap_or_default(),
                }),
                _ => None,
            },
        ),
        Err(_) => (None, None),
    };
    let timing_delay = frequency_fit
        .ok()
        .and_then(|f| timing_delay(results, &f.inputs));
    let overlap = [&sensitivity, &misalignment_deg, &offset_ent]
        .iter()
        .fold([f64::NEG_INFINITY, f64::INFINITY], |[lo, hi], p| {
            [lo.max(p.fitted_range_c[0]), hi.min(p.fitted_range_c[1])]
        });
    if overlap[0] > overlap[1] {
        return Err(format!(
            "the linear fit covers {:.1} … {:.1} °C and the offset fit {:.1} … {:.1} °C: no temperature has both",
            sensitivity.fitted_range_c[0],
            sensitivity.fitted_range_c[1],
            offset_ent.fitted_range_c[0],
            offset_ent.fitted_range_c[1]
        ));
    }
    let data = results
        .campaign
        .data
        .clone()
        .ok_or("the run does not say where its data came from")?;
    let position = step
        .position
        .as_ref()
        .map_or_else(|| "(unknown)".to_owned(), |p| p.to_string());
    // Every unit a symbol of one vocabulary (`1`, `nT`, `enT`, `deg`, `Hz`, `°C`, each
    // coefficient `c_k` of a polynomial in its quantity's unit per °C^k), as the step files give
    // theirs, so a loader reads them without parsing words.
    let mut units: BTreeMap<String, String> = [
        ("sample_rate.mean_hz", "Hz"),
        ("sample_rate.std_hz", "Hz"),
        ("timing_delay.delay_s", "s"),
        ("timing_delay.delay_std_s", "s"),
        ("rotation.r_nom", "1"),
        ("rotation.rho", "1"),
        ("rotation.rotation_angles_deg", "deg"),
        ("rotation.rotation_angles_std_deg", "deg"),
        ("model_error_nt", "nT"),
        ("validity.sensor_temperature_range_c", "°C"),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v.to_owned()))
    .collect();
    let polynomial_units = [
        ("sensitivity", Some(&sensitivity), "1"),
        ("misalignment_deg", Some(&misalignment_deg), "deg"),
        ("offset_ent", Some(&offset_ent), "enT"),
        ("corner_hz", corner_hz.as_ref(), "Hz"),
    ];
    for (table, polynomials, unit) in polynomial_units {
        let Some(p) = polynomials else { continue };
        units.extend(polynomial_unit_entries(table, p, unit));
    }
    for k in 0..sample_rate.as_ref().map_or(0, |r| r.coefficients_hz.len()) {
        units.insert(
            format!("sample_rate.coefficients_hz[{k}]"),
            crate::results::quantities::per_degree("Hz", k),
        );
    }
    Ok(InstrumentCalibration {
        format: FORMAT.to_owned(),
        model: MODEL.to_owned(),
        frame: format!(
            "the nominal sensor axes of position {position}, where step `{initial}` measured ρ₀ (B = R_nom B^FLD for a sensor mounted so)"
        ),
        release: context.release.clone(),
        frames: crate::results::parameters::Frames::of(
            part.and(results.parts.get(initial))
                .and_then(|p| p.sensor.as_deref())
                .or(context.parts.map(|p| p.0)),
        ),
        provenance: FileProvenance::of_run(context, data, None),
        validity: TemperatureValidity {
            sensor_temperature_range_c: [
                overlap[0] - VALIDITY_MARGIN_C,
                overlap[1] + VALIDITY_MARGIN_C,
            ],
            sensor_channel: sensor_channel.map(str::to_owned),
            housekeeping_channel: linear.temperature_channel.clone(),
            note: format!(
                "σ, ξ and B_off were all fitted over the inputs' mean {} in this range, widened by {VALIDITY_MARGIN_C} °C on either side; outside it the polynomials extrapolate and `apply` warns",
                match &linear.temperature_channel {
                    Some(c) => format!(
                        "{c} temperatures (a housekeeping channel: `apply` reads it as the temperature)"
                    ),
                    None => "sensor temperatures".to_owned(),
                }
            ),
        },
        units,
        sensitivity,
        misalignment_deg,
        offset_ent,
        rotation: Rotation {
            step: initial.to_owned(),
            position: step.position.clone(),
            r_nom: step.r_nom,
            rho: step.rho,
            rotation_angles_deg: step.rotation_angles_deg,
            rotation_angles_std_deg: step.rotation_angles_std_deg,
            systematic_components: components_of(&step.parts.systematic_components, "rho"),
        },
        model_error_nt,
        corner_hz,
        sample_rate,
        timing_delay,
        part: housekeeping_part(
            part.and(results.parts.get(initial).cloned()),
            linear.temperature_column.as_deref(),
        ),
        test_vectors: Vec::new(),
    })
}

/// The timing delay of the frequency steps `inputs`, combined per axis; `None` where no step
/// gives one on any axis.
fn timing_delay(results: &Results, inputs: &[String]) -> Option<TimingDelay> {
    let steps: Vec<&crate::results::FrequencyResult> = results
        .frequency
        .iter()
        .filter(|f| inputs.contains(&f.id))
        .collect();
    let per_axis = [0, 1, 2].map(|a| {
        let delays: Vec<(f64, f64)> = steps
            .iter()
            .filter_map(|f| Some((f.delay_s[a]?, f.delay_std_s[a]?)))
            .collect();
        crate::engine::frequency::combined_delay(&delays)
    });
    per_axis.iter().any(Option::is_some).then(|| TimingDelay {
        steps: steps.iter().map(|f| f.id.clone()).collect(),
        delay_s: per_axis.map(|d| d.map(|(v, _)| v)),
        delay_std_s: per_axis.map(|d| d.map(|(_, s)| s)),
    })
}

/// The units of a polynomial table's numbers, by key: each coefficient `c_k` in `unit` per
/// °C^k (`coefficients[1]` = `enT/°C`), the residual scatter and the fitted range.
fn polynomial_unit_entries(table: &str, p: &Polynomials, unit: &str) -> Vec<(String, String)> {
    let terms = p.coefficients.iter().map(Vec::len).max().unwrap_or(0);
    let mut out: Vec<(String, String)> = (0..terms)
        .map(|k| {
            (
                format!("{table}.coefficients[{k}]"),
                crate::results::quantities::per_degree(unit, k),
            )
        })
        .collect();
    out.push((format!("{table}.residual_std"), unit.to_owned()));
    out.push((format!("{table}.fitted_range_c"), "°C".to_owned()));
    out
}

/// `part`, with its temperature read from housekeeping `column` where the fits are against
/// one: `apply` then reads that column as every sample's temperature.
fn housekeeping_part(
    part: Option<crate::results::PartResult>,
    column: Option<&str>,
) -> Option<crate::results::PartResult> {
    let Some(column) = column else {
        return part;
    };
    let mut part = part.unwrap_or_default();
    part.columns
        .get_or_insert_with(crate::data::SensorColumns::default)
        .temperature = column.to_owned();
    Some(part)
}

impl InstrumentCalibration {
    /// What its polynomials are in: "sensor temperature", or "T_ELEC temperature" for a
    /// housekeeping channel.
    pub fn temperature_words(&self) -> String {
        match &self.validity.housekeeping_channel {
            Some(channel) => format!("{channel} temperature"),
            None => "sensor temperature".to_owned(),
        }
    }

    /// The name of the temperature column `apply` writes: `sensor_temperature_c`, or the
    /// housekeeping column's with `_c` (`t_elec_c`), so it says what it holds.
    pub fn temperature_csv_column(&self) -> String {
        match (
            &self.validity.housekeeping_channel,
            self.part.as_ref().and_then(|p| p.columns.as_ref()),
        ) {
            (Some(_), Some(columns)) => format!("{}_c", columns.temperature),
            _ => "sensor_temperature_c".to_owned(),
        }
    }
}

/// The file as TOML, under a comment that says what it is.
pub fn to_toml(calibration: &InstrumentCalibration) -> Result<String, String> {
    let body = toml::to_string(calibration).map_err(|e| e.to_string())?;
    let simulated = if calibration.provenance.simulated {
        "\n# SIMULATED: computed from the digital twin, not from measurements; it calibrates no instrument."
    } else {
        ""
    };
    let [lo, hi] = calibration.validity.sensor_temperature_range_c;
    let temperatures = format!("{}s", calibration.temperature_words());
    Ok(format!(
        "# fluxcamp instrument calibration of {}, valid for {temperatures} {lo:.1} … {hi:.1} °C.{simulated}\n{body}",
        calibration.provenance.campaign
    ))
}

/// The format of a `calibration.toml` that holds one calibration per sensor and range.
pub const SET_FORMAT: &str = "fluxcamp-calibration-set/1";

/// `calibration.toml` of an instrument with several sensors or ranges: one calibration each,
/// by `sensor/range`, since every one of them has its own parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CalibrationSet {
    /// [`SET_FORMAT`].
    pub format: String,
    /// Each sensor and range's calibration, by `sensor/range` (`outboard/R2`).
    pub parts: BTreeMap<String, InstrumentCalibration>,
}

/// The sensors and ranges the run's thermal fits calibrate, in order; empty for an instrument
/// that declares none.
pub fn calibrated_parts(results: &Results) -> Vec<String> {
    let parts: std::collections::BTreeSet<String> = results
        .thermal
        .iter()
        .filter_map(|t| results.part_of(&t.id))
        .collect();
    parts.into_iter().collect()
}

/// The set of calibrations of every sensor and range the run calibrates, with why any part
/// has none (a part without its fits does not keep the others from being written);
/// `sensor_channel` names each part's temperature channel.
pub fn calibration_set(
    context: &Context<'_>,
    sensor_channel: &dyn Fn(&str) -> Option<String>,
) -> (CalibrationSet, Vec<(String, String)>) {
    let mut set = CalibrationSet {
        format: SET_FORMAT.to_owned(),
        parts: BTreeMap::new(),
    };
    let mut missing = Vec::new();
    for part in calibrated_parts(context.results) {
        let channel = sensor_channel(&part);
        match instrument_calibration_of(context, channel.as_deref(), Some(&part)) {
            Ok(c) => {
                set.parts.insert(part, c);
            }
            Err(why) => missing.push((part, why)),
        }
    }
    (set, missing)
}

/// The set as TOML, under a comment that says what it is.
pub fn set_to_toml(set: &CalibrationSet) -> Result<String, String> {
    let body = toml::to_string(set).map_err(|e| e.to_string())?;
    let names: Vec<&str> = set.parts.keys().map(String::as_str).collect();
    let campaign = set
        .parts
        .values()
        .next()
        .map_or("", |c| c.provenance.campaign.as_str());
    let simulated = if set.parts.values().any(|c| c.provenance.simulated) {
        "\n# SIMULATED: computed from the digital twin, not from measurements; it calibrates no instrument."
    } else {
        ""
    };
    Ok(format!(
        "# fluxcamp instrument calibration of {campaign}: one for each sensor and range ({}); `apply --part` chooses one.{simulated}\n{body}",
        names.join(", ")
    ))
}

/// Reads a set of calibrations, refusing any other format or a malformed member.
pub fn set_from_toml(text: &str) -> Result<CalibrationSet, String> {
    let set: CalibrationSet =
        toml::from_str(text).map_err(|e| format!("a malformed {SET_FORMAT} file: {e}"))?;
    for calibration in set.parts.values() {
        validate(calibration)?;
    }
    Ok(set)
}

/// Reads a combined calibration, refusing any other format or version.
pub fn from_toml(text: &str) -> Result<InstrumentCalibration, String> {
    let file: InstrumentCalibration =
        toml::from_str(text).map_err(|e| format!("a malformed {FORMAT} file: {e}"))?;
    validate(&file)?;
    Ok(file)
}

/// Refuses a calibration whose polynomials are not one per axis or not finite.
fn validate(file: &InstrumentCalibration) -> Result<(), String> {
    for p in [&file.sensitivity, &file.misalignment_deg, &file.offset_ent] {
        if p.coefficients.len() != 3 || p.coefficient_std.len() != 3 {
            return Err(format!(
                "a malformed {FORMAT} file: `{}` needs one polynomial per axis",
                p.step
            ));
        }
        if p.coefficients.iter().flatten().any(|c| !c.is_finite()) {
            return Err(format!(
                "a malformed {FORMAT} file: a coefficient of `{}` is not finite",
                p.step
            ));
        }
    }
    Ok(())
}
