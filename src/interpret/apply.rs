//! A step's calibration file applied to a measurement file: the calibrated field of every
//! sample, `B^c = Φ (B^r − B^or(t))`, in the nominal sensor axes of the step's position.

use std::path::Path;

use crate::data::measurement::{ReadOptions, read_measurement_with};
use crate::report::calibration::ParameterFile;
use crate::report::results::LinearResult;

/// The calibrated samples of one file.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibrated {
    /// `t` \[s\], as in the file.
    pub t_s: Vec<f64>,
    /// `B^c` \[nT\] per sample.
    pub field_nt: Vec<[f64; 3]>,
    /// `R_nom B^FLD` \[nT\] per sample: the applied field in the same axes, where the file
    /// records it (a ground measurement), for comparison.
    pub applied_nt: Vec<[f64; 3]>,
    /// The mean sensor temperature of the file \[°C\].
    pub mean_sensor_temperature_c: f64,
}

/// Why a calibration could not be applied.
#[derive(Debug, thiserror::Error)]
pub enum ApplyError {
    /// The calibration file is not one `apply` knows.
    #[error("{0}")]
    Calibration(String),
    /// The measurement file cannot be read.
    #[error(transparent)]
    Read(#[from] crate::data::measurement::ReadError),
    /// The file cannot be opened.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

/// Reads a step's linear calibration file, refusing any other format or version.
pub fn read_linear_calibration(text: &str) -> Result<ParameterFile<LinearResult>, ApplyError> {
    let value: toml::Value = toml::from_str(text)
        .map_err(|e| ApplyError::Calibration(format!("not a TOML calibration file: {e}")))?;
    match value.get("format").and_then(|f| f.as_str()) {
        Some("fluxcamp-linear/1") => {}
        Some(other) => {
            return Err(ApplyError::Calibration(format!(
                "a `{other}` file cannot calibrate samples; give a linear step's file (fluxcamp-linear/1)"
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

/// `calibration` applied to every sample of the measurement file at `path` (read as counts ×
/// the calibration's conversion).
pub fn apply_linear(
    calibration: &ParameterFile<LinearResult>,
    path: &Path,
) -> Result<Calibrated, ApplyError> {
    let parameters = &calibration.parameters;
    let trend = parameters.b_or_trend.as_ref().ok_or_else(|| {
        ApplyError::Calibration(
            "the file holds no offset trend B^or(t) (written before fluxcamp recorded it); run the campaign again".to_owned(),
        )
    })?;
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|source| ApplyError::Io {
        path: name.clone(),
        source,
    })?;
    let options = ReadOptions {
        declared_positions: None,
        conversion_nt_per_count: calibration.provenance.conversion_nt_per_count,
    };
    let measurement = read_measurement_with(std::io::BufReader::new(file), &name, &options)?;
    let samples = &measurement.samples;
    let phi = nalgebra::Matrix3::from_fn(|r, c| parameters.phi[r][c]);
    let r_nom = nalgebra::Matrix3::from_fn(|r, c| parameters.r_nom[r][c]);
    let mut out = Calibrated {
        t_s: samples.t_s.clone(),
        field_nt: Vec::with_capacity(samples.len()),
        applied_nt: Vec::with_capacity(samples.len()),
        mean_sensor_temperature_c: samples.t_sensor_c.iter().sum::<f64>()
            / samples.len().max(1) as f64,
    };
    for i in 0..samples.len() {
        let b_or = nalgebra::Vector3::from(trend.at(samples.t_s[i]));
        let b = phi * (samples.raw_ent[i] - b_or);
        out.field_nt.push([b.x, b.y, b.z]);
        let applied = r_nom * samples.field_nt[i];
        out.applied_nt.push([applied.x, applied.y, applied.z]);
    }
    Ok(out)
}

/// The calibrated samples as CSV: a header of `#` lines that says what the numbers are and
/// where they came from, then `t,b_x,b_y,b_z`.
pub fn to_csv(
    calibrated: &Calibrated,
    calibration: &ParameterFile<LinearResult>,
    calibration_sha256: &str,
    input: &str,
    input_sha256: &str,
) -> Result<Vec<u8>, csv::Error> {
    let p = &calibration.provenance;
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
