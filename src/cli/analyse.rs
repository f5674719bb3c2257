//! `fluxcamp analyse linear|offset FILE`: numbers from one measurement file without writing a
//! campaign.
//!
//! Exit status: 0 with a result, 1 when the data give no result (the engine says why), 2 on a
//! usage error or a file that cannot be read or breaks the measurement-file format.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use crate::engine::frequency::{CornerMethod, FrequencyOptions, Normalisation, RateMean};
use crate::engine::{AxisMapping, LinearOptions, OffsetOptions, OffsetPair, SensorAxis};
use crate::interpret::analyse::{self, AnalyseError};
use crate::report::text::{frequency_block, linear_block, offset_block};
use crate::results::{FrequencyResult, LinearResult, OffsetResult};

/// Output format of `fluxcamp analyse`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputFormat {
    /// The block the report prints, for people.
    Text,
    /// One object shaped like an entry of the results schema, for programs.
    Json,
}

/// The words of the text block: plain, or the Magnetsrode reports' (as a campaign's
/// `wording`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WordingArg {
    /// Sensor coordinates B_m and enT.
    Plain,
    /// The Magnetsrode reports': B_DUT, eng nT, DUT coordinates.
    Magnetsrode,
}

impl WordingArg {
    fn words(self) -> crate::plan::document::Words {
        match self {
            WordingArg::Plain => crate::syntax::Wording::Plain,
            WordingArg::Magnetsrode => crate::syntax::Wording::Magnetsrode,
        }
        .words()
    }
}

/// Which analysis to run on one file.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum AnalyseCommand {
    /// Calibration on 3 linear axes: Φ, its decomposition and the offset trend (report 2.2.1).
    Linear(LinearArgs),
    /// Sensor offsets and coil residual field from normal/turned positions (report 2.2.2).
    Offset(OffsetArgs),
    /// Sampling frequency, amplitude response and corner frequency (report 6.4.1).
    Frequency(FrequencyArgs),
}

/// How `fluxcamp analyse frequency` finds the corner frequency.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CornerArg {
    /// The −3 dB crossing of the normalised amplitude (PCHIP in log frequency).
    Crossing,
    /// The corner of the boxcar response fitted by least squares.
    Fit,
}

/// How `fluxcamp analyse frequency` combines the axes' sampling frequencies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RateMeanArg {
    /// Inverse-variance weighted by each axis's scatter.
    Weighted,
    /// The plain mean of the axes (the Magnetsrode report's rule).
    Unweighted,
}

/// `lowest:3` or `at:1`: what the response is normalised to.
fn parse_normalise(text: &str) -> Result<Normalisation, String> {
    let bad = || format!("`{text}` is not `lowest:N` (the N lowest frequencies) or `at:F` (F Hz)");
    match text.split_once(':') {
        Some(("lowest", n)) => match n.trim().parse::<usize>() {
            Ok(n) if n >= 1 => Ok(Normalisation::Lowest(n)),
            _ => Err(bad()),
        },
        Some(("at", f)) => match f.trim().trim_end_matches("Hz").trim().parse::<f64>() {
            Ok(f) if f.is_finite() && f > 0.0 => Ok(Normalisation::At(f)),
            _ => Err(bad()),
        },
        _ => Err(bad()),
    }
}

/// Arguments of `fluxcamp analyse frequency`.
#[derive(Debug, Clone, clap::Args)]
pub struct FrequencyArgs {
    /// Measurement file with a `freq_hz` column; `-` for standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// The recorder's nominal sample rate in Hz; default 1 / median Δt.
    #[arg(long, value_parser = parse_positive_hz)]
    pub nominal_rate: Option<f64>,
    /// How the corner frequency is found.
    #[arg(long, value_enum, default_value_t = CornerArg::Crossing)]
    pub method: CornerArg,
    /// How the axes' sampling frequencies combine into one.
    #[arg(long, value_enum, default_value_t = RateMeanArg::Weighted)]
    pub rate_mean: RateMeanArg,
    /// What the response is normalised to: `lowest:N` or `at:F` (Hz).
    #[arg(long, value_name = "lowest:N|at:F", default_value = "lowest:3", value_parser = parse_normalise)]
    pub normalise: Normalisation,
    /// Engineering nT per ADC count of the raw columns (the campaign's `conversion`).
    #[arg(long, value_name = "NT_PER_COUNT", default_value_t = 1.0, value_parser = parse_conversion)]
    pub conversion: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = OutputFormat::Text)]
    pub format: OutputFormat,
}

fn parse_conversion(text: &str) -> Result<f64, String> {
    let number = text.trim().trim_end_matches("nT/count").trim();
    match number.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!(
            "`{text}` is not a positive conversion in nT per count, like 0.25"
        )),
    }
}

fn parse_positive_hz(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{text}` is not a positive frequency in Hz")),
    }
}

/// Arguments of `fluxcamp analyse linear`.
#[derive(Debug, Clone, clap::Args)]
pub struct LinearArgs {
    /// Measurement file (CSV, docs/measurement-format.md); `-` for standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Axis mapping of the mounting position, as the report writes it.
    #[arg(long, default_value = "X_m=X_c,Y_m=Y_c,Z_m=Z_c", value_parser = parse_mapping)]
    pub mapping: AxisMapping,
    /// Order of the polynomial offset trend, 0 to 3.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(0..=3))]
    pub trend: u8,
    /// Seconds dropped at the start of every field step.
    #[arg(long, default_value_t = 2.0, value_parser = parse_seconds)]
    pub settle: f64,
    /// Engineering nT per ADC count of the raw columns (the campaign's `conversion`).
    #[arg(long, value_name = "NT_PER_COUNT", default_value_t = 1.0, value_parser = parse_conversion)]
    pub conversion: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = OutputFormat::Text)]
    pub format: OutputFormat,
    /// The words of the text output.
    #[arg(long, value_enum, default_value_t = WordingArg::Plain)]
    pub wording: WordingArg,
}

/// Arguments of `fluxcamp analyse offset`.
#[derive(Debug, Clone, clap::Args)]
pub struct OffsetArgs {
    /// Measurement file with a `position` column; `-` for standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Normal/turned positions of one sensor axis, e.g. `x=1/2`; one for each of x, y, z.
    #[arg(long = "pair", value_name = "AXIS=NORMAL/TURNED", required = true, value_parser = parse_pair)]
    pub pairs: Vec<(SensorAxis, OffsetPair)>,
    /// Axis mapping of a position, e.g. `4=X_m=-Z_c,Y_m=Y_c,Z_m=X_c`; where both positions of
    /// a pair are given, the axis must flip between them.
    #[arg(long = "position", value_name = "ID=MAPPING", value_parser = parse_position)]
    pub positions: Vec<(i64, AxisMapping)>,
    /// Seconds dropped after every change of position.
    #[arg(long, default_value_t = OffsetOptions::default().settle_s, value_parser = parse_seconds)]
    pub settle: f64,
    /// Engineering nT per ADC count of the raw columns (the campaign's `conversion`).
    #[arg(long, value_name = "NT_PER_COUNT", default_value_t = 1.0, value_parser = parse_conversion)]
    pub conversion: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = OutputFormat::Text)]
    pub format: OutputFormat,
    /// The words of the text output.
    #[arg(long, value_enum, default_value_t = WordingArg::Plain)]
    pub wording: WordingArg,
}

fn parse_mapping(text: &str) -> Result<AxisMapping, String> {
    let mapping: AxisMapping = text.parse().map_err(|e| format!("{e}"))?;
    mapping.r_nom().map_err(|e| e.to_string())?;
    Ok(mapping)
}

fn parse_seconds(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("`{text}` is not a non-negative number of seconds")),
    }
}

fn parse_pair(text: &str) -> Result<(SensorAxis, OffsetPair), String> {
    let usage = || format!("`{text}` is not a pair; write AXIS=NORMAL/TURNED, e.g. x=1/2");
    let (axis, positions) = text.split_once('=').ok_or_else(usage)?;
    let axis = match axis.trim() {
        "x" | "X" | "X_m" => SensorAxis::X,
        "y" | "Y" | "Y_m" => SensorAxis::Y,
        "z" | "Z" | "Z_m" => SensorAxis::Z,
        _ => return Err(usage()),
    };
    let (normal, turned) = positions.split_once('/').ok_or_else(usage)?;
    let normal = normal.trim().parse().map_err(|_| usage())?;
    let turned = turned.trim().parse().map_err(|_| usage())?;
    Ok((axis, OffsetPair { normal, turned }))
}

fn parse_position(text: &str) -> Result<(i64, AxisMapping), String> {
    let (id, mapping) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` is not ID=MAPPING, e.g. 2=X_m=-X_c,Y_m=-Y_c,Z_m=Z_c"))?;
    let id = id
        .trim()
        .parse()
        .map_err(|_| format!("`{id}` is not a position number"))?;
    Ok((id, parse_mapping(mapping)?))
}

/// Runs one `fluxcamp analyse` command, writing its result to `out` and problems to `err`;
/// returns the exit status.
pub fn run_to(command: &AnalyseCommand, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
    match command {
        AnalyseCommand::Linear(args) => run_linear(args, out, err),
        AnalyseCommand::Offset(args) => run_offset(args, out, err),
        AnalyseCommand::Frequency(args) => run_frequency(args, out, err),
    }
}

/// Runs `analysis` on the measurement file at `path`, or on standard input read whole for `-`
/// (it cannot be read twice); an unreadable standard input is exit status 2, its message
/// written.
fn with_input<T>(
    path: &std::path::Path,
    err: &mut dyn Write,
    analysis: impl FnOnce(analyse::Input<'_>) -> Result<T, AnalyseError>,
) -> Result<T, u8> {
    let bytes;
    let name = super::common::input_name(path);
    let input = if super::common::is_standard_stream(path) {
        bytes = super::common::read_input(path).map_err(|e| {
            let _ = writeln!(err, "error: cannot read {name}: {e}");
            2u8
        })?;
        analyse::Input::Bytes {
            name: &name,
            bytes: &bytes,
        }
    } else {
        analyse::Input::File(path)
    };
    analysis(input).map_err(|e| failed(e, err))
}

/// A failed analysis reported to `err`, as the exit status: 2 for a file that cannot be read,
/// 1 for data without a result.
fn failed(error: AnalyseError, err: &mut dyn Write) -> u8 {
    let _ = writeln!(err, "error: {error}");
    match error {
        AnalyseError::Read(_) | AnalyseError::Changed { .. } => 2,
        AnalyseError::Engine { .. } => 1,
    }
}

fn run_linear(args: &LinearArgs, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
    // The mapping was checked when the argument was parsed.
    let Ok(r_nom) = args.mapping.r_nom() else {
        return 2;
    };
    let options = LinearOptions {
        trend_order: usize::from(args.trend),
        settle_s: args.settle,
        ..LinearOptions::default()
    };
    let fit = match with_input(&args.file, err, |input| {
        analyse::linear(input, args.conversion, &r_nom, &options)
    }) {
        Ok(fit) => fit,
        Err(status) => return status,
    };
    let label = super::common::input_name(&args.file);
    let written = match args.format {
        OutputFormat::Text => writeln!(out, "Linear calibration of {label} ({})", args.mapping)
            .and_then(|_| writeln!(out))
            .and_then(|_| write!(out, "{}", linear_block(&fit, args.wording.words()))),
        OutputFormat::Json => {
            let entry = LinearResult::new(&label, &label, None, &fit);
            write_json(out, &entry)
        }
    };
    written_status(written, err)
}

fn run_offset(args: &OffsetArgs, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
    let mut pairs: [Option<OffsetPair>; 3] = [None; 3];
    for (axis, pair) in &args.pairs {
        if pairs[axis.index()].replace(*pair).is_some() {
            let _ = writeln!(
                err,
                "error: --pair for axis {} is given twice",
                axis.letter()
            );
            return 2;
        }
    }
    let [Some(x), Some(y), Some(z)] = pairs else {
        let missing: Vec<String> = SensorAxis::ALL
            .iter()
            .filter(|a| pairs[a.index()].is_none())
            .map(|a| a.letter().to_string())
            .collect();
        let _ = writeln!(
            err,
            "error: no --pair for axis {}: give one normal/turned pair per axis, e.g. --pair x=1/2 --pair y=1/2 --pair z=3/4",
            missing.join(", ")
        );
        return 2;
    };
    // Every position given was checked to be a rotation when its argument was read.
    let rotations: BTreeMap<i64, nalgebra::Matrix3<f64>> = args
        .positions
        .iter()
        .filter_map(|(id, m)| Some((*id, m.r_nom().ok()?)))
        .collect();
    let options = OffsetOptions {
        settle_s: args.settle,
    };
    let fit = match with_input(&args.file, err, |input| {
        analyse::offset(input, args.conversion, &[x, y, z], &rotations, &options)
    }) {
        Ok(fit) => fit,
        Err(status) => return status,
    };
    let label = super::common::input_name(&args.file);
    let written = match args.format {
        OutputFormat::Text => writeln!(out, "Offset calculation of {label}")
            .and_then(|_| writeln!(out))
            .and_then(|_| write!(out, "{}", offset_block(&fit, args.wording.words()))),
        OutputFormat::Json => write_json(out, &OffsetResult::new(&label, &label, &fit)),
    };
    written_status(written, err)
}

fn run_frequency(args: &FrequencyArgs, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
    let options = FrequencyOptions {
        nominal_rate_hz: args.nominal_rate,
        corner: match args.method {
            CornerArg::Crossing => CornerMethod::Crossing,
            CornerArg::Fit => CornerMethod::Fit,
        },
        rate_mean: match args.rate_mean {
            RateMeanArg::Weighted => RateMean::Weighted,
            RateMeanArg::Unweighted => RateMean::Unweighted,
        },
        normalisation: args.normalise,
        ..FrequencyOptions::default()
    };
    let analysis = match with_input(&args.file, err, |input| {
        analyse::frequency(input, args.conversion, &options)
    }) {
        Ok(a) => a,
        Err(status) => return status,
    };
    let label = super::common::input_name(&args.file);
    let written = match args.format {
        OutputFormat::Text => writeln!(out, "Frequency analysis of {label}")
            .and_then(|_| writeln!(out))
            .and_then(|_| write!(out, "{}", frequency_block(&analysis))),
        OutputFormat::Json => write_json(out, &FrequencyResult::new(&label, &label, &analysis)),
    };
    written_status(written, err)
}

fn write_json(out: &mut dyn Write, value: &impl serde::Serialize) -> std::io::Result<()> {
    serde_json::to_writer_pretty(&mut *out, value).map_err(std::io::Error::other)?;
    writeln!(out)
}

fn written_status(written: std::io::Result<()>, err: &mut dyn Write) -> u8 {
    match written {
        Ok(()) => 0,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => 0,
        Err(e) => {
            let _ = writeln!(err, "error: cannot write the result: {e}");
            2
        }
    }
}
