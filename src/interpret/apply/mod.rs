//! A calibration applied to a measurement file: a step's file gives the calibrated field of
//! every sample as `B^c = Φ (B^r − B^or(t))`, in the nominal sensor axes of the step's
//! position; the combined instrument calibration evaluates σ, ξ and B_off at each sample's
//! sensor temperature and gives every sample its predicted 1σ.

use std::io::Read;

mod calibrated;
mod cdf;
mod cdf_stream;
mod model;
mod output;
mod samples_csv;
mod stream;
pub use calibrated::{Applied, ApplyError, Calibrated, TEMPERATURE_WARNING_C};
pub use cdf::CdfOptions;
pub use model::CalibratedSample;
pub use output::SamplesTarget;

use nalgebra::{Matrix3, Vector3};

use crate::data::measurement::ReadOptions;
use crate::results::instrument::{self, InstrumentCalibration};
use crate::results::parameters::TestVector;
use crate::results::parameters::{ParameterFile, Release};
use crate::results::{LinearResult, LinearRun};
use cdf_stream::CdfColumns;
use model::{InstrumentModel, Model, instrument_field, linear_field};
use output::{write_assembled, write_streamed};
use samples_csv::{Columns, CsvRows, instrument_header, linear_header};
use stream::{Collect, calibrate_stream, collected};

/// The form calibrated samples are written in.
#[derive(Debug, Clone)]
pub enum SamplesFormat {
    /// CSV with a `#` header of provenance, streamed.
    Csv,
    /// ISTP-compliant CDF, with what it needs beyond the calibration, streamed.
    Cdf(CdfOptions),
}

/// How a file's samples are read for `calibration`'s part (one sensor of several from its own
/// columns, at its own conversion) or at the campaign's conversion.
fn read_options(
    conversion_nt_per_count: f64,
    part: Option<&crate::results::PartResult>,
) -> ReadOptions<'_> {
    ReadOptions {
        declared_positions: None,
        conversion_nt_per_count: conversions(part, conversion_nt_per_count),
        sensor_columns: part.and_then(|p| p.columns.as_ref()),
    }
}

/// The model of a linear step's file for the measurement file `name`: its `Φ` and the offset
/// trend of the run the file is.
fn linear_model<'c>(
    calibration: &'c ParameterFile<LinearResult>,
    name: &str,
) -> Result<Model<'c>, ApplyError> {
    let parameters = &calibration.parameters;
    let trend = match parameters.runs.as_slice() {
        [] => parameters.b_or_trend.as_ref().ok_or_else(|| {
            ApplyError::Calibration(
                "the file holds no offset trend B^or(t) (written before fluxcamp recorded it); run the campaign again".to_owned(),
            )
        })?,
        runs => &run_of(runs, name)?.b_or_trend,
    };
    Ok(Model::Linear {
        phi: Matrix3::from_fn(|r, c| parameters.phi[r][c]),
        r_nom: Matrix3::from_fn(|r, c| parameters.r_nom[r][c]),
        trend,
    })
}

/// `calibration` applied to every sample of the measurement file read from `input` (named
/// `name` in messages; read as counts × the calibration's conversion), kept in memory.
pub fn apply_linear(
    calibration: &ParameterFile<LinearResult>,
    input: impl Read + Send,
    name: &str,
) -> Result<Calibrated, ApplyError> {
    linear_writing(calibration, "", name)?.in_memory(input, name)
}

/// The combined calibration applied to every sample of the measurement file read from
/// `input` (named `name` in messages), kept in memory:
/// `B = R_nom ρ₀ ω(ξ(T)) σ(T) (B^r − B_off(T))` at each sample's sensor temperature `T`, with
/// its predicted 1σ from the uncertainty of σ, ξ, B_off (the fits' and one run's scatter
/// about them), of ρ₀'s angles, the linear model's error, and the facility's errors: each
/// moves σ, ξ, B_off and ρ₀ together by the file's signed components, so its part of the
/// field is taken as one change, not as four independent ones.
pub fn apply_instrument(
    calibration: &InstrumentCalibration,
    input: impl Read + Send,
    name: &str,
) -> Result<Calibrated, ApplyError> {
    instrument_writing(calibration, "", name).in_memory(input, name)
}

/// A linear step's `calibration` (its bytes' sha256 `calibration_sha256`) applied to the
/// measurement file read from `input` (named `name`), written to `target` in `format`, in the
/// memory of one chunk whatever the file's length.
pub fn write_linear(
    calibration: &ParameterFile<LinearResult>,
    calibration_sha256: &str,
    input: impl Read + Send,
    name: &str,
    format: &SamplesFormat,
    target: &SamplesTarget,
) -> Result<Applied, ApplyError> {
    linear_writing(calibration, calibration_sha256, name)?.write(input, name, format, target)
}

/// [`write_linear`] of the combined instrument calibration.
pub fn write_instrument(
    calibration: &InstrumentCalibration,
    calibration_sha256: &str,
    input: impl Read + Send,
    name: &str,
    format: &SamplesFormat,
    target: &SamplesTarget,
) -> Result<Applied, ApplyError> {
    instrument_writing(calibration, calibration_sha256, name).write(input, name, format, target)
}

/// The `#` lines and column names of a CSV output, made once the file's totals are known.
type Header<'a> = Box<dyn Fn(&Applied) -> Vec<u8> + 'a>;

/// What applying one calibration file needs, whichever kind it is: its model, how the file is
/// read, and what its CSV and CDF outputs say of it.
struct Writing<'a> {
    model: Model<'a>,
    read: ReadOptions<'a>,
    columns: Columns,
    header: Header<'a>,
    source: cdf::Source<'a>,
    release: &'a Release,
    out_of_range: Box<dyn Fn(f64) -> bool + Sync + 'a>,
    temperature_name: String,
}

/// [`Writing`] of a linear step's file for the measurement file `name`.
fn linear_writing<'a>(
    calibration: &'a ParameterFile<LinearResult>,
    calibration_sha256: &'a str,
    name: &'a str,
) -> Result<Writing<'a>, ApplyError> {
    Ok(Writing {
        model: linear_model(calibration, name)?,
        read: read_options(
            calibration.provenance.conversion_nt_per_count,
            calibration.part.as_ref(),
        ),
        columns: Columns::Linear,
        header: Box::new(move |applied| {
            linear_header(calibration, calibration_sha256, name, applied)
        }),
        source: cdf::linear_source(calibration, calibration_sha256),
        release: &calibration.release,
        out_of_range: Box::new(cdf::linear_out_of_range(calibration)),
        temperature_name: "sensor_temperature_c".to_owned(),
    })
}

/// [`Writing`] of the combined instrument calibration.
fn instrument_writing<'a>(
    calibration: &'a InstrumentCalibration,
    calibration_sha256: &'a str,
    name: &'a str,
) -> Writing<'a> {
    Writing {
        model: Model::Instrument(Box::new(InstrumentModel::new(calibration))),
        read: read_options(
            calibration.provenance.conversion_nt_per_count,
            calibration.part.as_ref(),
        ),
        columns: Columns::Instrument {
            validity_c: calibration.validity.sensor_temperature_range_c,
        },
        header: Box::new(move |applied| {
            instrument_header(calibration, calibration_sha256, name, applied)
        }),
        source: cdf::instrument_source(calibration, calibration_sha256),
        release: &calibration.release,
        out_of_range: Box::new(cdf::instrument_out_of_range(calibration)),
        temperature_name: calibration.temperature_csv_column(),
    }
}

impl Writing<'_> {
    /// Whether the output carries each sample's 1σ.
    fn with_std(&self) -> bool {
        matches!(self.columns, Columns::Instrument { .. })
    }

    /// Every calibrated sample of `input`, kept in memory.
    fn in_memory(&self, input: impl Read + Send, name: &str) -> Result<Calibrated, ApplyError> {
        let mut kept = Collect::default();
        let applied = calibrate_stream(&self.model, input, name, &self.read, &mut kept)?;
        Ok(collected(&kept.samples, applied, self.with_std()))
    }

    /// The calibrated samples of `input` streamed to `target` in `format`.
    fn write(
        &self,
        input: impl Read + Send,
        name: &str,
        format: &SamplesFormat,
        target: &SamplesTarget,
    ) -> Result<Applied, ApplyError> {
        match format {
            SamplesFormat::Csv => write_streamed(
                target,
                |body| {
                    let mut rows = CsvRows {
                        body,
                        columns: self.columns,
                    };
                    calibrate_stream(&self.model, input, name, &self.read, &mut rows)
                },
                |applied| (self.header)(applied),
            ),
            SamplesFormat::Cdf(options) => {
                let out_of_range = &*self.out_of_range;
                let mut columns =
                    CdfColumns::new(target, options, self.release, out_of_range, self.with_std())?;
                let applied = calibrate_stream(&self.model, input, name, &self.read, &mut columns)?;
                let streamed = columns.finish()?;
                let file = cdf::product(
                    streamed.columns,
                    streamed.start,
                    &applied.input_sha256,
                    &self.source,
                    options,
                    &self.temperature_name,
                );
                write_assembled(target, |out| crate::data::cdf::write_cdf(&file, out))?;
                Ok(applied)
            }
        }
    }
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
    let temperatures = [lo, 0.5 * (lo + hi), hi];
    test_raw(TEST_FIELD_NT, conversion)
        .into_iter()
        .zip(temperatures.into_iter().cycle())
        .map(|(raw, t_c)| {
            let raw_ent = Vector3::from_fn(|a, _| raw[a] * conversion[a]);
            let b = instrument_field(calibration, t_c, &raw_ent)?;
            Ok(TestVector {
                t_s: None,
                temperature_c: Some(t_c),
                raw,
                b_nt: [b.x, b.y, b.z],
            })
        })
        .collect()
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
