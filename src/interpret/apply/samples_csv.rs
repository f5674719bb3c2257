//! Calibrated samples as CSV: a header of `#` lines that says what the numbers are and where
//! they came from (written last, as it holds the input's sha256 and counts), the column names,
//! then one row per sample, each number in its shortest form that reads back to the same bits.

use super::calibrated::Applied;
use super::calibrated::ApplyError;
use super::model::CalibratedSample;
use super::stream::PartSink;
use crate::data::decimal::push_shortest;
use crate::results::LinearResult;
use crate::results::instrument::InstrumentCalibration;
use crate::results::parameters::ParameterFile;

/// The `#` lines and column names of a linear step's calibrated samples.
pub(super) fn linear_header(
    calibration: &ParameterFile<LinearResult>,
    calibration_sha256: &str,
    input: &str,
    applied: &Applied,
) -> Vec<u8> {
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
        input_sha256 = applied.input_sha256,
        conversion = p.conversion_nt_per_count,
    );
    if p.simulated {
        header.push_str("# SIMULATED: the calibration was computed from the digital twin\n");
    }
    if let Some(t) = calibration.validity.sensor_temperature_c {
        header.push_str(&format!(
            "# valid at a sensor temperature of {t:.1} °C; this file's mean is {:.1} °C\n",
            applied.mean_sensor_temperature_c
        ));
    }
    let mut bytes = header.into_bytes();
    push_names(&mut bytes, &["t", "b_x", "b_y", "b_z"]);
    bytes
}

/// The `#` lines and column names of the combined calibration's calibrated samples: beside
/// the field, the sample's sensor temperature, the predicted 1σ of each component, its
/// facility part, and whether the temperature lies outside the calibration's validity.
pub(super) fn instrument_header(
    calibration: &InstrumentCalibration,
    calibration_sha256: &str,
    input: &str,
    applied: &Applied,
) -> Vec<u8> {
    let p = &calibration.provenance;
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
        input_sha256 = applied.input_sha256,
        conversion = p.conversion_nt_per_count,
        outside = applied.outside_validity,
        n = applied.samples,
    );
    if p.simulated {
        header.push_str("# SIMULATED: the calibration was computed from the digital twin\n");
    }
    let mut bytes = header.into_bytes();
    push_names(
        &mut bytes,
        &[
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
        ],
    );
    bytes
}

/// The column names as one CSV record, quoted where a name needs it.
fn push_names(out: &mut Vec<u8>, names: &[&str]) {
    let mut writer = csv::Writer::from_writer(out);
    // Writing to memory cannot fail, and the names are one record of plain fields.
    writer
        .write_record(names)
        .and_then(|()| writer.flush().map_err(csv::Error::from))
        .expect("a record written to memory");
}

/// Which columns a row has.
#[derive(Debug, Clone, Copy)]
pub(super) enum Columns {
    /// `t,b_x,b_y,b_z`.
    Linear,
    /// The combined calibration's twelve, with the validity range the flag is set outside.
    Instrument { validity_c: [f64; 2] },
}

impl Columns {
    /// Appends the row of `s`.
    #[inline]
    pub(super) fn push_row(self, out: &mut Vec<u8>, s: &CalibratedSample) {
        push_shortest(out, s.t_s);
        for v in s.field_nt {
            out.push(b',');
            push_shortest(out, v);
        }
        if let Columns::Instrument {
            validity_c: [lo, hi],
        } = self
        {
            out.push(b',');
            push_shortest(out, s.sensor_temperature_c);
            for v in s.field_std_nt.into_iter().chain(s.field_std_facility_nt) {
                out.push(b',');
                push_shortest(out, v);
            }
            let outside = !(lo..=hi).contains(&s.sensor_temperature_c);
            out.extend_from_slice(if outside { b",1" } else { b",0" });
        }
        out.push(b'\n');
    }
}

/// Rows formatted side by side and written in order to `body`.
pub(super) struct CsvRows<W> {
    pub(super) body: W,
    pub(super) columns: Columns,
}

impl<W: std::io::Write + Sync> PartSink for CsvRows<W> {
    type Part = Vec<u8>;

    fn process(&self, samples: &[CalibratedSample], part: &mut Vec<u8>) {
        part.clear();
        for s in samples {
            self.columns.push_row(part, s);
        }
    }

    fn take(&mut self, _: &[CalibratedSample], part: &mut Vec<u8>) -> Result<(), ApplyError> {
        self.body
            .write_all(part)
            .map_err(|source| ApplyError::Write {
                what: "the calibrated samples".to_owned(),
                source,
            })
    }
}
