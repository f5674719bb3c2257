//! `fluxcamp apply CALIBRATION FILE --out OUT.csv`: a linear step's calibration file, or the
//! combined `calibration.toml`, applied to a measurement file; the calibrated field of every
//! sample written as CSV with its provenance.
//!
//! Exit status: 0 written, 1 the calibration cannot calibrate this file (another kind of file,
//! no offset trend), 2 a usage error, a file that cannot be read, or an output that exists.

use std::io::Write;
use std::path::PathBuf;

use crate::data::fingerprint::sha256_hex;
use crate::data::measurement::MeasurementFormat;
use crate::interpret::apply::{
    Applied, ApplyError, CalibrationFile, SamplesFormat, SamplesTarget, read_calibration,
    write_instrument, write_linear,
};

pub use crate::interpret::apply::TEMPERATURE_WARNING_C;

/// Arguments of `fluxcamp apply`.
#[derive(Debug, Clone, clap::Args)]
pub struct ApplyArgs {
    /// A linear step's calibration file (`parameters/….toml` of a run), or the run's combined
    /// instrument calibration (`calibration.toml`), evaluated at each sample's temperature.
    #[arg(value_name = "CALIBRATION")]
    pub calibration: PathBuf,
    /// The measurement file (docs/measurement-format.md); `-` for standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Where to write the calibrated samples (CSV); an existing file is not replaced; `-`
    /// for standard output.
    #[arg(long, value_name = "OUT.csv")]
    pub out: PathBuf,
    /// The sensor and range to apply, `sensor/range` (`outboard/R2`), where the calibration
    /// holds one for each.
    #[arg(long, value_name = "SENSOR/RANGE")]
    pub part: Option<String>,
    /// The output's format: CSV, or an ISTP-compliant CDF (docs/calibration-files.md); by
    /// default CDF for an `--out` ending in `.cdf`, else CSV.
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub format: Option<crate::data::measurement::MeasurementFormat>,
    /// When the measurement file started (UTC, `2014-01-10T17:37:32Z`), for a CDF's Epoch, in
    /// place of the file's `# start_utc:` metadata.
    #[arg(long, value_name = "UTC")]
    pub start: Option<String>,
    /// A CDF global attribute to set or replace, `KEY=VALUE` (`PI_name=A. Person`); repeat
    /// for more.
    #[arg(long = "attribute", value_name = "KEY=VALUE", value_parser = key_value)]
    pub attributes: Vec<(String, String)>,
}

/// `KEY=VALUE` as a pair.
fn key_value(text: &str) -> Result<(String, String), String> {
    match text.split_once('=') {
        Some((key, value)) if !key.trim().is_empty() => {
            Ok((key.trim().to_owned(), value.trim().to_owned()))
        }
        _ => Err(format!("`{text}` is not KEY=VALUE")),
    }
}

impl ApplyArgs {
    /// Where the samples go: `--out`, or standard output for `-`.
    fn target(&self) -> SamplesTarget {
        if super::common::is_standard_stream(&self.out) {
            SamplesTarget::Stdout
        } else {
            SamplesTarget::File(self.out.clone())
        }
    }

    /// The form the output is written in: `--format`, else by the extension of `--out`.
    fn samples_format(&self) -> SamplesFormat {
        let format =
            self.format
                .unwrap_or_else(|| match self.out.extension().and_then(|e| e.to_str()) {
                    Some(e) if e.eq_ignore_ascii_case("cdf") => MeasurementFormat::Cdf,
                    _ => MeasurementFormat::Csv,
                });
        match format {
            MeasurementFormat::Csv => SamplesFormat::Csv,
            MeasurementFormat::Cdf => SamplesFormat::Cdf(crate::interpret::apply::CdfOptions {
                start_utc: self.start.clone(),
                attributes: self.attributes.clone(),
                generated_utc: crate::interpret::write::generated_utc_now(),
                calibration: super::common::shown_name(&self.calibration.display().to_string()),
                input: super::common::input_name(&self.file),
            }),
        }
    }
}

/// An output path as messages name it: `-` is standard output.
fn shown_path(p: &std::path::Path) -> String {
    if super::common::is_standard_stream(p) {
        "standard output".to_owned()
    } else {
        super::common::shown_name(&p.display().to_string())
    }
}

/// The measurement file, or standard input for `-`, opened for one reading; the error is the
/// exit status (2), its message written.
fn open_measurement(
    args: &ApplyArgs,
    err: &mut dyn Write,
) -> Result<Box<dyn std::io::Read + Send>, u8> {
    if super::common::is_standard_stream(&args.file) {
        return Ok(Box::new(std::io::stdin()));
    }
    std::fs::File::open(&args.file)
        .map(|f| Box::new(f) as Box<dyn std::io::Read + Send>)
        .map_err(|e| {
            let _ = writeln!(
                err,
                "error: cannot read {}: {e}",
                super::common::input_name(&args.file)
            );
            2
        })
}

/// Runs `fluxcamp apply`, with messages to `err`; returns the exit status.
pub fn run_to(args: &ApplyArgs, err: &mut dyn Write) -> u8 {
    let shown = shown_path;
    if !super::common::is_standard_stream(&args.out) && args.out.exists() {
        let _ = writeln!(
            err,
            "error: {} exists; apply never replaces an output, so give a new name",
            shown(&args.out)
        );
        return 2;
    }
    if super::common::is_standard_stream(&args.calibration) {
        let _ = writeln!(
            err,
            "error: the calibration cannot be standard input; give its file (standard input can carry the measurement file, `-` as FILE)"
        );
        return 2;
    }
    let text = match std::fs::read(&args.calibration) {
        Ok(bytes) => bytes,
        Err(e) => {
            let _ = writeln!(err, "error: cannot read {}: {e}", shown(&args.calibration));
            return 2;
        }
    };
    let calibration = match std::str::from_utf8(&text)
        .map_err(|e| e.to_string())
        .and_then(|t| read_calibration(t).map_err(|e| e.to_string()))
    {
        Ok(CalibrationFile::Linear(c)) => c,
        Ok(CalibrationFile::Instrument(c)) => return apply_combined(args, &c, &text, err),
        Ok(CalibrationFile::Set(set)) => {
            return match crate::interpret::apply::choose_part(&set, args.part.as_deref()) {
                Ok(c) => apply_combined(args, c, &text, err),
                Err(e) => {
                    let _ = writeln!(err, "error: {}: {e}", shown(&args.calibration));
                    2
                }
            };
        }
        Err(e) => {
            let _ = writeln!(err, "error: {}: {e}", shown(&args.calibration));
            return 1;
        }
    };
    let input = match open_measurement(args, err) {
        Ok(input) => input,
        Err(status) => return status,
    };
    let name = super::common::input_name(&args.file);
    let calibration_sha256 = sha256_hex(&text);
    let written = write_linear(
        &calibration,
        &calibration_sha256,
        input,
        &name,
        &args.samples_format(),
        &args.target(),
    );
    let applied = match outcome(written, args, err) {
        Ok(applied) => applied,
        Err(status) => return status,
    };
    if let Some(t) = calibration.validity.sensor_temperature_c {
        let here = applied.mean_sensor_temperature_c;
        if (here - t).abs() > TEMPERATURE_WARNING_C {
            let _ = writeln!(
                err,
                "warning: the calibration holds at a sensor temperature of {t:.1} °C, this file's mean is {here:.1} °C; a thermal calibration covers the difference"
            );
        }
    }
    warn_simulated(calibration.provenance.simulated, err);
    let _ = writeln!(
        err,
        "calibrated {} samples of {} with step `{}`; wrote {}",
        applied.samples,
        name,
        calibration.step,
        shown(&args.out)
    );
    0
}

/// `apply` with the combined calibration: every sample at its own sensor temperature, with a
/// warning for samples outside the temperatures the calibration was fitted over.
fn apply_combined(
    args: &ApplyArgs,
    calibration: &crate::results::instrument::InstrumentCalibration,
    text: &[u8],
    err: &mut dyn Write,
) -> u8 {
    let shown = shown_path;
    let input = match open_measurement(args, err) {
        Ok(input) => input,
        Err(status) => return status,
    };
    let name = super::common::input_name(&args.file);
    let calibration_sha256 = sha256_hex(text);
    let written = write_instrument(
        calibration,
        &calibration_sha256,
        input,
        &name,
        &args.samples_format(),
        &args.target(),
    );
    let applied = match outcome(written, args, err) {
        Ok(applied) => applied,
        Err(status) => return status,
    };
    if applied.outside_validity > 0 {
        let [lo, hi] = calibration.validity.sensor_temperature_range_c;
        let [min, max] = applied.sensor_temperature_range_c;
        let _ = writeln!(
            err,
            "warning: {} of {} samples have {}s outside {lo:.1} … {hi:.1} °C, where the calibration was fitted ({min:.1} … {max:.1} °C here); their polynomials extrapolate, and the output flags them (outside_validity = 1)",
            applied.outside_validity,
            applied.samples,
            calibration.temperature_words()
        );
    }
    warn_simulated(calibration.provenance.simulated, err);
    let _ = writeln!(
        err,
        "calibrated {} samples of {} with the instrument calibration at their {}s; wrote {}",
        applied.samples,
        name,
        calibration.temperature_words(),
        shown(&args.out)
    );
    0
}

/// Warns that a calibration computed from the twin calibrates no instrument.
fn warn_simulated(simulated: bool, err: &mut dyn Write) {
    if simulated {
        let _ = writeln!(
            err,
            "warning: the calibration was computed from the digital twin; it calibrates no instrument"
        );
    }
}

/// What was written, or the exit status with its message written: 1 when the calibration
/// cannot calibrate the file, 2 when the file cannot be read or the output written.
fn outcome(
    result: Result<Applied, ApplyError>,
    args: &ApplyArgs,
    err: &mut dyn Write,
) -> Result<Applied, u8> {
    result.map_err(|e| match e {
        ApplyError::Calibration(e) => {
            let shown = super::common::shown_name(&args.calibration.display().to_string());
            let _ = writeln!(err, "error: {shown}: {e}");
            1
        }
        e => {
            let _ = writeln!(err, "error: {e}");
            2
        }
    })
}
