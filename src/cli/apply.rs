//! `fluxcamp apply CALIBRATION FILE --out OUT.csv`: a step's calibration file applied to a
//! measurement file, the calibrated field of every sample written as CSV with its provenance.
//!
//! Exit status: 0 written, 1 the calibration cannot calibrate this file (another kind of file,
//! no offset trend), 2 a usage error, a file that cannot be read, or an output that exists.

use std::io::Write;
use std::path::PathBuf;

use crate::interpret::apply::{apply_linear, read_linear_calibration, to_csv};
use crate::interpret::write::{sha256_hex, write_atomically};

/// A file's sensor temperature further than this from the calibration's is warned of \[°C\].
pub const TEMPERATURE_WARNING_C: f64 = 2.0;

/// Arguments of `fluxcamp apply`.
#[derive(Debug, Clone, clap::Args)]
pub struct ApplyArgs {
    /// A linear step's calibration file (`parameters/….toml` of a run).
    #[arg(value_name = "CALIBRATION")]
    pub calibration: PathBuf,
    /// The measurement file (docs/measurement-format.md).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Where to write the calibrated samples (CSV); an existing file is not replaced.
    #[arg(long, value_name = "OUT.csv")]
    pub out: PathBuf,
}

/// Runs `fluxcamp apply`, with messages to `err`; returns the exit status.
pub fn run_to(args: &ApplyArgs, err: &mut dyn Write) -> u8 {
    let shown = |p: &std::path::Path| super::shown_name(&p.display().to_string());
    if args.out.exists() {
        let _ = writeln!(
            err,
            "error: {} exists; apply never replaces an output, so give a new name",
            shown(&args.out)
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
        .and_then(|t| read_linear_calibration(t).map_err(|e| e.to_string()))
    {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(err, "error: {}: {e}", shown(&args.calibration));
            return 1;
        }
    };
    let calibrated = match apply_linear(&calibration, &args.file) {
        Ok(c) => c,
        Err(crate::interpret::apply::ApplyError::Calibration(e)) => {
            let _ = writeln!(err, "error: {}: {e}", shown(&args.calibration));
            return 1;
        }
        Err(e) => {
            let _ = writeln!(err, "error: {e}");
            return 2;
        }
    };
    if let Some(t) = calibration.validity.sensor_temperature_c {
        let here = calibrated.mean_sensor_temperature_c;
        if (here - t).abs() > TEMPERATURE_WARNING_C {
            let _ = writeln!(
                err,
                "warning: the calibration holds at a sensor temperature of {t:.1} °C, this file's mean is {here:.1} °C; a thermal calibration covers the difference"
            );
        }
    }
    if calibration.provenance.simulated {
        let _ = writeln!(
            err,
            "warning: the calibration was computed from the digital twin; it calibrates no instrument"
        );
    }
    let input_sha256 = match std::fs::read(&args.file) {
        Ok(bytes) => sha256_hex(&bytes),
        Err(e) => {
            let _ = writeln!(err, "error: cannot read {}: {e}", shown(&args.file));
            return 2;
        }
    };
    let csv = match to_csv(
        &calibrated,
        &calibration,
        &sha256_hex(&text),
        &args.file.display().to_string(),
        &input_sha256,
    ) {
        Ok(c) => c,
        Err(e) => {
            let _ = writeln!(err, "error: cannot write the samples: {e}");
            return 2;
        }
    };
    if let Err(e) = write_atomically(&args.out, &csv) {
        let _ = writeln!(err, "error: cannot write {}: {e}", shown(&args.out));
        return 2;
    }
    let _ = writeln!(
        err,
        "calibrated {} samples of {} with step `{}`; wrote {}",
        calibrated.t_s.len(),
        shown(&args.file),
        calibration.step,
        shown(&args.out)
    );
    0
}
