//! A calibration applied to a measurement file: a step's file gives the calibrated field of
//! every sample as `B^c = Φ (B^r − B^or(t))`, in the nominal sensor axes of the step's
//! position; the combined instrument calibration evaluates σ, ξ and B_off at each sample's
//! sensor temperature and gives every sample its predicted 1σ.

use std::io::Read;

mod calibrated;
mod cdf;
pub use calibrated::{ApplyError, Calibrated, TEMPERATURE_WARNING_C};
pub use cdf::{CdfOptions, instrument_cdf, linear_cdf};

use nalgebra::{Matrix3, Vector3};

use crate::data::fingerprint::HashingReader;
use crate::data::measurement::{ReadOptions, read_measurement_with};
use crate::engine::Misalignment;
use crate::results::instrument::{self, InstrumentCalibration};
use crate::results::parameters::ParameterFile;
use crate::results::parameters::TestVector;
use crate::results::{LinearResult, LinearRun, OffsetTrend};

/// The form calibrated samples are written in.
#[derive(Debug, Clone)]
pub enum SamplesFormat {
    /// CSV with a `#` header of provenance.
    Csv,
    /// ISTP-compliant CDF, with what it needs beyond the calibration.
    Cdf(CdfOptions),
}

/// The samples a linear step's `calibration` calibrated, in `format`; `input` names the
/// measurement file, `calibration_sha256` fingerprints the calibration file.
pub fn linear_output(
    calibrated: &Calibrated,
    calibration: &ParameterFile<LinearResult>,
    calibration_sha256: &str,
    input: &str,
    format: &SamplesFormat,
) -> Result<Vec<u8>, String> {
    match format {
        SamplesFormat::Csv => {
            to_csv(calibrated, calibration, calibration_sha256, input).map_err(|e| e.to_string())
        }
        SamplesFormat::Cdf(options) => {
            linear_cdf(calibrated, calibration, calibration_sha256, options)
                .map_err(|e| e.to_string())
        }
    }
}

/// [`linear_output`] of the combined instrument calibration.
pub fn instrument_output(
    calibrated: &Calibrated,
    calibration: &InstrumentCalibration,
    calibration_sha256: &str,
    input: &str,
    format: &SamplesFormat,
) -> Result<Vec<u8>, String> {
    match format {
        SamplesFormat::Csv => instrument_csv(calibrated, calibration, calibration_sha256, input)
            .map_err(|e| e.to_string()),
        SamplesFormat::Cdf(options) => {
            instrument_cdf(calibrated, calibration, calibration_sha256, options)
                .map_err(|e| e.to_string())
        }
    }
}

/// The `start_utc` metadata of `measurement`.
fn start_of(measurement: &crate::data::measurement::Measurement) -> Option<String> {
    measurement
        .metadata
        .iter()
        .find(|(k, _)| k == "start_utc")
        .map(|(_, v)| v.clone())
}

/// Reads a step's linear calibration file, refusing any other format or version.
pub fn read_linear_calibration(text: &str) -> Result<ParameterFile<LinearResult>, ApplyError> {
    let value: toml::Value = toml::from_str(text)
        .map_err(|e| ApplyError::Calibration(format!("not a TOML calibration file: {e}")))?;
    match value.get("format").and_then(|f| f.as_str()) {
        Some("fluxcamp-linear/1") => {}
        Some(other) => {
            return Err(ApplyError::Calibration(format!(
                "a `{other}` file cannot calibrate samples; give a linear step's file (fluxcamp-linear/1) or a run's calibration.toml (fluxcamp-calibration/1)"
            )));
        }
        None => {
            return Err(ApplyError::Calibration(
                "no `format`: not a fluxcamp calibration file".to_owned(),
            ));
        }
    }
    toml::from_str(text)
        .map_err(|e| ApplyError::Calibration(format!("a malformed fluxcamp-linear/1 file: {e}")))
}

/// The measurement file read from `input` (named `name` in messages) as counts ×
/// `conversion_nt_per_count`, with the sha256 of its bytes, read once.
fn read_samples(
    input: impl Read,
    name: &str,
    conversion_nt_per_count: f64,
    part: Option<&crate::results::PartResult>,
) -> Result<(crate::data::measurement::Measurement, String), ApplyError> {
    // One sensor of several is read from its own columns, at its own conversion.
    let options = ReadOptions {
        declared_positions: None,
        conversion_nt_per_count: conversions(part, conversion_nt_per_count),
        sensor_columns: part.and_then(|p| p.columns.as_ref()),
    };
    let mut hashing = HashingReader::new(input);
    let measurement = read_measurement_with(std::io::BufReader::new(&mut hashing), name, &options)?;
    let sha256 = hashing.finish().map_err(|source| ApplyError::Io {
        path: name.to_owned(),
        source,
    })?;
    Ok((measurement, sha256))
}

/// `calibration` applied to every sample of the measurement file read from `input` (named
/// `name` in messages; read as counts × the calibration's conversion).
pub fn apply_linear(
    calibration: &ParameterFile<LinearResult>,
    input: impl Read,
    name: &str,
) -> Result<Calibrated, ApplyError> {
    let parameters = &calibration.parameters;
    let trend = match parameters.runs.as_slice() {
        [] => parameters.b_or_trend.as_ref().ok_or_else(|| {
            ApplyError::Calibration(
                "the file holds no offset trend B^or(t) (written before fluxcamp recorded it); run the campaign again".to_owned(),
            )
        })?,
        runs => &run_of(runs, name)?.b_or_trend,
    };
    let (measurement, input_sha256) = read_samples(
        input,
        name,
        calibration.provenance.conversion_nt_per_count,
        calibration.part.as_ref(),
    )?;
    let samples = &measurement.samples;
    let phi = nalgebra::Matrix3::from_fn(|r, c| parameters.phi[r][c]);
    let r_nom = nalgebra::Matrix3::from_fn(|r, c| parameters.r_nom[r][c]);
    let mut out = Calibrated {
        t_s: samples.t_s.clone(),
        field_nt: Vec::with_capacity(samples.len()),
        applied_nt: Vec::with_capacity(samples.len()),
        mean_sensor_temperature_c: samples.t_sensor_c.iter().sum::<f64>()
            / samples.len().max(1) as f64,
        sensor_temperature_c: samples.t_sensor_c.clone(),
        field_std_nt: None,
        field_std_facility_nt: None,
        outside_validity: 0,
        input_sha256,
        start_utc: start_of(&measurement),
    };
    for i in 0..samples.len() {
        let b = linear_field(&phi, trend, samples.t_s[i], &samples.raw_ent[i]);
        out.field_nt.push([b.x, b.y, b.z]);
        let applied = r_nom * samples.field_nt[i];
        out.applied_nt.push([applied.x, applied.y, applied.z]);
    }
    Ok(out)
}

/// A linear step's model at one sample: `B^c = Φ (B^r − B^or(t))` \[nT\], `raw_ent` \[enT\].
fn linear_field(
    phi: &Matrix3<f64>,
    trend: &OffsetTrend,
    t_s: f64,
    raw_ent: &Vector3<f64>,
) -> Vector3<f64> {
    let b_or = Vector3::from(trend.at(t_s));
    phi * (raw_ent - b_or)
}

/// The conversion of each raw axis, nT per count, a file's samples are read with: its part's
/// own, or the campaign's.
fn conversions(part: Option<&crate::results::PartResult>, campaign_nt_per_count: f64) -> [f64; 3] {
    part.and_then(|p| p.conversion_nt_per_count)
        .unwrap_or([campaign_nt_per_count; 3])
}

/// Raw samples of a test vector, in counts: along each axis and along all three, at the scale
/// `scale_ent` (in enT), in counts of `conversion`.
fn test_raw(scale_ent: f64, conversion: [f64; 3]) -> Vec<[f64; 3]> {
    let s = scale_ent;
    [
        [0.0, 0.0, 0.0],
        [s, 0.0, 0.0],
        [0.0, -s, 0.0],
        [0.0, 0.0, s],
        [0.37 * s, -0.61 * s, 0.83 * s],
    ]
    .into_iter()
    .map(|v| [0, 1, 2].map(|a| v[a] / conversion[a]))
    .collect()
}

/// The known answers of a linear step's file: five raw samples at the start, the centre and
/// the end of its fitted span, and the field the file's model gives each, as `apply` computes
/// it (the first run's trend, for a calibration over several runs).
pub fn linear_test_vectors(file: &ParameterFile<LinearResult>) -> Vec<TestVector> {
    let parameters = &file.parameters;
    let Some(trend) = parameters.b_or_trend.as_ref() else {
        return Vec::new();
    };
    let phi = Matrix3::from_fn(|r, c| parameters.phi[r][c]);
    let conversion = conversions(file.part.as_ref(), file.provenance.conversion_nt_per_count);
    let scale_ent = TEST_FIELD_NT;
    let times = [-1.0, 0.0, 1.0].map(|tau| trend.time_centre_s + tau * trend.time_half_span_s);
    test_raw(scale_ent, conversion)
        .into_iter()
        .zip(times.into_iter().cycle())
        .map(|(raw, t_s)| {
            let raw_ent = Vector3::from_fn(|a, _| raw[a] * conversion[a]);
            let b = linear_field(&phi, trend, t_s, &raw_ent);
            TestVector {
                t_s: Some(t_s),
                temperature_c: None,
                raw,
                b_nt: [b.x, b.y, b.z],
            }
        })
        .collect()
}

/// The field of a test vector's raw samples \[enT\]: a field of the kind a calibration
/// measures, large enough that every term of the model shows in the answer.
const TEST_FIELD_NT: f64 = 10_000.0;

/// The known answers of a combined calibration: five raw samples at the low end, the middle
/// and the high end of its temperature validity, and the field its model gives each, as
/// `apply` computes it.
pub fn instrument_test_vectors(
    calibration: &InstrumentCalibration,
) -> Result<Vec<TestVector>, ApplyError> {
    let [lo, hi] = calibration.validity.sensor_temperature_range_c;
    let conversion = conversions(
        calibration.part.as_ref(),
        calibration.provenance.conversion_nt_per_count,
    );
    let mounting = crate::results::matrix3(&calibration.rotation.r_nom)
        * crate::results::matrix3(&calibration.rotation.rho);
    let temperatures = [lo, 0.5 * (lo + hi), hi];
    test_raw(TEST_FIELD_NT, conversion)
        .into_iter()
        .zip(temperatures.into_iter().cycle())
        .map(|(raw, t_c)| {
            let raw_ent = Vector3::from_fn(|a, _| raw[a] * conversion[a]);
            let b = instrument_field(calibration, &mounting, t_c, [[0.0; 3]; 3], &raw_ent)?;
            Ok(TestVector {
                t_s: None,
                temperature_c: Some(t_c),
                raw,
                b_nt: [b.x, b.y, b.z],
            })
        })
        .collect()
}

/// The combined calibration's model at one sample of sensor temperature `t_c`:
/// `B = mounting ω(ξ(T)) σ(T) (B^r − B_off(T))` \[nT\], `raw_ent` \[enT\], each of σ, ξ and
/// B_off moved by its row of `change` (for the 1σ of the result; zeros for the value).
fn instrument_field(
    calibration: &InstrumentCalibration,
    mounting: &Matrix3<f64>,
    t_c: f64,
    change: [[f64; 3]; 3],
    raw_ent: &Vector3<f64>,
) -> Result<Vector3<f64>, ApplyError> {
    let [dsigma, dxi, doff] = change;
    let (sigma, xi, offset) = (
        &calibration.sensitivity,
        &calibration.misalignment_deg,
        &calibration.offset_ent,
    );
    let s = Vector3::from_fn(|a, _| sigma.value(a, t_c) + dsigma[a]);
    let m = Misalignment {
        xy_deg: xi.value(0, t_c) + dxi[0],
        xz_deg: xi.value(1, t_c) + dxi[1],
        yz_deg: xi.value(2, t_c) + dxi[2],
    };
    let b_off = Vector3::from_fn(|a, _| offset.value(a, t_c) + doff[a]);
    let omega = m.omega().map_err(|e| {
        ApplyError::Calibration(format!(
            "the angles at {t_c:.1} °C give no orthogonalisation: {e}"
        ))
    })?;
    Ok(mounting * omega * Matrix3::from_diagonal(&s) * (raw_ent - b_off))
}

/// Whether the file named `name` (a path as given, with `/` or `\\`) is the run recorded as
/// `run`: its path ends with the run's, perhaps with an extension added (`09-10-00.CCR.csv`).
fn is_run(name: &str, run: &str) -> bool {
    let (name, run) = (name.replace('\\', "/"), run.replace('\\', "/"));
    name.match_indices(run.as_str()).any(|(at, _)| {
        let rest = &name[at + run.len()..];
        (at == 0 || name[..at].ends_with('/'))
            && (rest.is_empty() || (rest.starts_with('.') && !rest.contains('/')))
    })
}

/// The run of a calibration over several files that the file `name` is: each run has its
/// own offset trend, and another run's would shift every sample by the difference.
fn run_of<'a>(runs: &'a [LinearRun], name: &str) -> Result<&'a LinearRun, ApplyError> {
    let matching: Vec<&LinearRun> = runs.iter().filter(|r| is_run(name, &r.file)).collect();
    match matching.as_slice() {
        [one] => Ok(one),
        _ => Err(ApplyError::Calibration(format!(
            "the calibration was fitted to {} runs, each with an offset trend B^or(t) of its own, and '{name}' is {} of them ({}): give the file under its run's name",
            runs.len(),
            if matching.is_empty() {
                "none"
            } else {
                "more than one"
            },
            runs.iter()
                .map(|r| format!("'{}'", r.file))
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

/// What a file is, from its `format`: a step's linear file or the combined calibration.
pub enum CalibrationFile {
    /// `fluxcamp-linear/1`.
    Linear(Box<ParameterFile<LinearResult>>),
    /// `fluxcamp-calibration/1`.
    Instrument(Box<InstrumentCalibration>),
    /// `fluxcamp-calibration-set/1`: one per sensor and range.
    Set(Box<instrument::CalibrationSet>),
}

/// Reads a calibration file of either kind `apply` can use, refusing others.
pub fn read_calibration(text: &str) -> Result<CalibrationFile, ApplyError> {
    let value: toml::Value = toml::from_str(text)
        .map_err(|e| ApplyError::Calibration(format!("not a TOML calibration file: {e}")))?;
    if value.get("format").and_then(|f| f.as_str()) == Some(instrument::FORMAT) {
        return instrument::from_toml(text)
            .map(|c| CalibrationFile::Instrument(Box::new(c)))
            .map_err(ApplyError::Calibration);
    }
    if value.get("format").and_then(|f| f.as_str()) == Some(instrument::SET_FORMAT) {
        return instrument::set_from_toml(text)
            .map(|c| CalibrationFile::Set(Box::new(c)))
            .map_err(ApplyError::Calibration);
    }
    read_linear_calibration(text).map(|c| CalibrationFile::Linear(Box::new(c)))
}

/// The calibration of `part` (`outboard/R2`) in `set`, or of its only member where `part` is
/// not given; otherwise what to choose from.
pub fn choose_part<'a>(
    set: &'a instrument::CalibrationSet,
    part: Option<&str>,
) -> Result<&'a InstrumentCalibration, String> {
    let names = || set.parts.keys().cloned().collect::<Vec<_>>().join(", ");
    match part {
        Some(p) => set
            .parts
            .get(p)
            .ok_or_else(|| format!("it holds no calibration of `{p}`; it holds {}", names())),
        None if set.parts.len() == 1 => Ok(set.parts.values().next().expect("one member")),
        None => Err(format!(
            "it holds one calibration for each sensor and range ({}): choose one with --part",
            names()
        )),
    }
}

/// The combined calibration applied to every sample of the measurement file read from
/// `input` (named `name` in messages):
/// `B = R_nom ρ₀ ω(ξ(T)) σ(T) (B^r − B_off(T))` at each sample's sensor temperature `T`, with
/// its predicted 1σ from the uncertainty of σ, ξ, B_off (the fits' and one run's scatter
/// about them), of ρ₀'s angles, the linear model's error, and the facility's errors: each
/// moves σ, ξ, B_off and ρ₀ together by the file's signed components, so its part of the
/// field is taken as one change, not as four independent ones.
pub fn apply_instrument(
    calibration: &InstrumentCalibration,
    input: impl Read,
    name: &str,
) -> Result<Calibrated, ApplyError> {
    let (measurement, input_sha256) = read_samples(
        input,
        name,
        calibration.provenance.conversion_nt_per_count,
        calibration.part.as_ref(),
    )?;
    let samples = &measurement.samples;
    let matrix = crate::results::matrix3;
    let mounting = matrix(&calibration.rotation.r_nom) * matrix(&calibration.rotation.rho);
    let [lo, hi] = calibration.validity.sensor_temperature_range_c;
    // The rotation's 1σ as a small turn about each axis (the angles λ, μ, ν are those between
    // each coil axis and its sensor axis).
    let rotation_std_rad = calibration
        .rotation
        .rotation_angles_std_deg
        .map_or([0.0; 3], |s| s.map(f64::to_radians));
    let (sigma, xi, offset) = (
        &calibration.sensitivity,
        &calibration.misalignment_deg,
        &calibration.offset_ent,
    );
    let rho = matrix(&calibration.rotation.rho);
    let r_nom = matrix(&calibration.rotation.r_nom);
    let facility_errors: std::collections::BTreeSet<&String> = sigma
        .systematic_names()
        .chain(xi.systematic_names())
        .chain(offset.systematic_names())
        .chain(calibration.rotation.systematic_components.keys())
        .collect();
    let rotation_change = |name: &str| {
        calibration
            .rotation
            .systematic_components
            .get(name)
            .map_or(Matrix3::zeros(), matrix)
    };
    let field_with = |mounting: &Matrix3<f64>,
                      t_c: f64,
                      dsigma: [f64; 3],
                      dxi: [f64; 3],
                      doff: [f64; 3],
                      raw: &Vector3<f64>| {
        instrument_field(calibration, mounting, t_c, [dsigma, dxi, doff], raw)
    };
    let field_at =
        |t_c: f64, dsigma: [f64; 3], dxi: [f64; 3], doff: [f64; 3], raw: &Vector3<f64>| {
            field_with(&mounting, t_c, dsigma, dxi, doff, raw)
        };
    let mut out = Calibrated {
        t_s: samples.t_s.clone(),
        field_nt: Vec::with_capacity(samples.len()),
        applied_nt: Vec::with_capacity(samples.len()),
        mean_sensor_temperature_c: samples.t_sensor_c.iter().sum::<f64>()
            / samples.len().max(1) as f64,
        sensor_temperature_c: samples.t_sensor_c.clone(),
        field_std_nt: Some(Vec::with_capacity(samples.len())),
        field_std_facility_nt: Some(Vec::with_capacity(samples.len())),
        outside_validity: 0,
        input_sha256,
        start_utc: start_of(&measurement),
    };
    for i in 0..samples.len() {
        let t_c = samples.t_sensor_c[i];
        if !(lo..=hi).contains(&t_c) {
            out.outside_validity += 1;
        }
        let raw = samples.raw_ent[i];
        let b = field_at(t_c, [0.0; 3], [0.0; 3], [0.0; 3], &raw)?;
        // The field moves linearly with each parameter over its 1σ: one step of 1σ each.
        let mut variance = Vector3::zeros();
        for a in 0..3 {
            let mut d = [0.0; 3];
            d[a] = sigma.std_without_systematic(a, t_c);
            variance += (field_at(t_c, d, [0.0; 3], [0.0; 3], &raw)? - b).map(|x| x * x);
            d[a] = xi.std_without_systematic(a, t_c);
            variance += (field_at(t_c, [0.0; 3], d, [0.0; 3], &raw)? - b).map(|x| x * x);
            d[a] = offset.std_without_systematic(a, t_c);
            variance += (field_at(t_c, [0.0; 3], [0.0; 3], d, &raw)? - b).map(|x| x * x);
            // A turn by δ about axis a moves the other two components by δ times the field.
            let turn = Vector3::from_fn(|k, _| if k == a { rotation_std_rad[a] } else { 0.0 });
            variance += turn.cross(&b).map(|x| x * x);
        }
        let mut facility = Vector3::zeros();
        for name in &facility_errors {
            let change = |p: &crate::results::instrument::Polynomials| {
                [0, 1, 2].map(|a| p.systematic_change(name, a, t_c))
            };
            let moved = r_nom * (rho + rotation_change(name));
            let shifted = field_with(&moved, t_c, change(sigma), change(xi), change(offset), &raw)?;
            facility += (shifted - b).map(|x| x * x);
        }
        variance += facility;
        variance += Vector3::from(calibration.model_error_nt).map(|x| x * x);
        if let Some(std) = out.field_std_facility_nt.as_mut() {
            std.push([facility.x.sqrt(), facility.y.sqrt(), facility.z.sqrt()]);
        }
        out.field_nt.push([b.x, b.y, b.z]);
        if let Some(std) = out.field_std_nt.as_mut() {
            std.push([variance.x.sqrt(), variance.y.sqrt(), variance.z.sqrt()]);
        }
        let applied = r_nom * samples.field_nt[i];
        out.applied_nt.push([applied.x, applied.y, applied.z]);
    }
    Ok(out)
}

/// The samples the combined calibration calibrated, as CSV: a header of `#` lines that says
/// what the numbers are and where they came from, then `t,b_x,b_y,b_z` and, beside them, the
/// sample's sensor temperature, the predicted 1σ of each component and whether the temperature
/// lies outside the calibration's validity.
pub fn instrument_csv(
    calibrated: &Calibrated,
    calibration: &InstrumentCalibration,
    calibration_sha256: &str,
    input: &str,
) -> Result<Vec<u8>, csv::Error> {
    let p = &calibration.provenance;
    let input_sha256 = &calibrated.input_sha256;
    let [lo, hi] = calibration.validity.sensor_temperature_range_c;
    let mut header = format!(
        "# fluxcamp apply {version}: calibrated field B = R_nom ρ₀ ω(ξ(T)) σ(T) (B^r − B_off(T)) [nT] at each sample's {words} T\n\
         # frame: {frame}\n\
         # calibration: {format}, sha256 {calibration_sha256}\n\
         # campaign: {campaign}, sha256 {campaign_sha256}\n\
         # input: {input}, sha256 {input_sha256}; raw counts × {conversion} nT/count\n\
         # valid for {words}s {lo:.1} … {hi:.1} °C; {outside} of {n} samples lie outside (flag outside_validity = 1)\n",
        version = env!("CARGO_PKG_VERSION"),
        words = calibration.temperature_words(),
        frame = calibration.frame,
        format = calibration.format,
        campaign = p.campaign,
        campaign_sha256 = p.campaign_sha256,
        conversion = p.conversion_nt_per_count,
        outside = calibrated.outside_validity,
        n = calibrated.t_s.len(),
    );
    if p.simulated {
        header.push_str("# SIMULATED: the calibration was computed from the digital twin\n");
    }
    let mut bytes = header.into_bytes();
    {
        let mut writer = csv::Writer::from_writer(&mut bytes);
        writer.write_record([
            "t",
            "b_x",
            "b_y",
            "b_z",
            &calibration.temperature_csv_column(),
            "b_x_std",
            "b_y_std",
            "b_z_std",
            "b_x_std_facility",
            "b_y_std_facility",
            "b_z_std_facility",
            "outside_validity",
        ])?;
        let stds = calibrated.field_std_nt.as_deref().unwrap_or_default();
        let facility = calibrated
            .field_std_facility_nt
            .as_deref()
            .unwrap_or_default();
        for (i, (t, b)) in calibrated.t_s.iter().zip(&calibrated.field_nt).enumerate() {
            let temperature = calibrated.sensor_temperature_c[i];
            let std = stds.get(i).copied().unwrap_or([f64::NAN; 3]);
            let shared = facility.get(i).copied().unwrap_or([f64::NAN; 3]);
            writer.write_record([
                t.to_string(),
                b[0].to_string(),
                b[1].to_string(),
                b[2].to_string(),
                temperature.to_string(),
                std[0].to_string(),
                std[1].to_string(),
                std[2].to_string(),
                shared[0].to_string(),
                shared[1].to_string(),
                shared[2].to_string(),
                u8::from(!(lo..=hi).contains(&temperature)).to_string(),
            ])?;
        }
        writer.flush()?;
    }
    Ok(bytes)
}

/// The calibrated samples as CSV: a header of `#` lines that says what the numbers are and
/// where they came from, then `t,b_x,b_y,b_z`.
pub fn to_csv(
    calibrated: &Calibrated,
    calibration: &ParameterFile<LinearResult>,
    calibration_sha256: &str,
    input: &str,
) -> Result<Vec<u8>, csv::Error> {
    let p = &calibration.provenance;
    let input_sha256 = &calibrated.input_sha256;
    let mut header = format!(
        "# fluxcamp apply {version}: calibrated field B^c = Φ (B^r − B^or(t)) [nT]\n\
         # frame: the nominal sensor axes of position {position} (B^c = R_nom B^FLD), as step `{step}` fitted it\n\
         # calibration: {format} of step `{step}`, sha256 {calibration_sha256}\n\
         # campaign: {campaign}, sha256 {campaign_sha256}\n\
         # input: {input}, sha256 {input_sha256}; raw counts × {conversion} nT/count\n",
        version = env!("CARGO_PKG_VERSION"),
        position = calibration
            .parameters
            .position
            .as_ref()
            .map_or_else(|| "(unknown)".to_owned(), |p| p.to_string()),
        step = calibration.step,
        format = calibration.format,
        campaign = p.campaign,
        campaign_sha256 = p.campaign_sha256,
        conversion = p.conversion_nt_per_count,
    );
    if p.simulated {
        header.push_str("# SIMULATED: the calibration was computed from the digital twin\n");
    }
    if let Some(t) = calibration.validity.sensor_temperature_c {
        header.push_str(&format!(
            "# valid at a sensor temperature of {t:.1} °C; this file's mean is {:.1} °C\n",
            calibrated.mean_sensor_temperature_c
        ));
    }
    let mut bytes = header.into_bytes();
    {
        let mut writer = csv::Writer::from_writer(&mut bytes);
        writer.write_record(["t", "b_x", "b_y", "b_z"])?;
        for (t, b) in calibrated.t_s.iter().zip(&calibrated.field_nt) {
            writer.write_record([
                t.to_string(),
                b[0].to_string(),
                b[1].to_string(),
                b[2].to_string(),
            ])?;
        }
        writer.flush()?;
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::OffsetTrend;

    fn run(file: &str, b0: f64) -> LinearRun {
        LinearRun {
            file: file.to_owned(),
            b_or_mean_nt: [b0; 3],
            b_or_trend: OffsetTrend {
                time_centre_s: 0.0,
                time_half_span_s: 1.0,
                coefficients_ent: vec![[b0; 3]],
            },
            mean_sensor_temperature_c: 20.0,
            file_sha256: None,
        }
    }

    /// A file is its run by the run's path, under any folder, with `/` or `\`, with an
    /// extension added; another day's file of the same time is another run.
    #[test]
    fn a_file_is_the_run_its_path_ends_with() {
        let run = "26-03-02\\09-14-00.CCR";
        for name in [
            "26-03-02\\09-14-00.CCR",
            "data/26-03-02/09-14-00.CCR.csv",
            "/abs/data/26-03-02/09-14-00.CCR",
        ] {
            assert!(is_run(name, run), "{name}");
        }
        for name in [
            "26-03-03/09-14-00.CCR.csv",
            "x26-03-02/09-14-00.CCR",
            "26-03-02/09-14-00.CCR/inner.csv",
            "<stdin>",
        ] {
            assert!(!is_run(name, run), "{name}");
        }
    }

    /// The trend of the run the file is; a file that is no run, or more than one, is refused
    /// with every run named, since another run's trend would shift every sample.
    #[test]
    fn each_run_applies_its_own_trend() {
        let runs = [
            run("26-03-02\\09-10-00.CCR", 1.0),
            run("26-03-02\\09-14-00.CCR", 2.0),
        ];
        let picked = run_of(&runs, "data/26-03-02/09-14-00.CCR.csv").unwrap();
        assert_eq!(picked.b_or_trend.at(0.0), [2.0; 3]);
        let refused = run_of(&runs, "data/26-03-02/12-10-00.CCR.csv")
            .unwrap_err()
            .to_string();
        assert!(refused.contains("is none of them"), "{refused}");
        assert!(
            refused.contains("'26-03-02\\09-10-00.CCR', '26-03-02\\09-14-00.CCR'"),
            "{refused}"
        );
        let twice = [run("a.CCR", 1.0), run("a.CCR", 2.0)];
        assert!(run_of(&twice, "a.CCR").is_err());
    }
}
