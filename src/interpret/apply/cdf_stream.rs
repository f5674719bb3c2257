//! Calibrated samples streamed into a CDF: each record-varying variable's values written, as
//! they come, to a scratch file of its own in the encoding the CDF holds them in; the CDF is
//! put together from those files once the input's sha256 is known, so a file of any length
//! is written in the memory of one chunk.

use std::fs::File;
use std::io::{BufWriter, Write};

use super::calibrated::ApplyError;
use super::cdf::{
    CdfOptions, QUALITY_TEMPERATURE, QUALITY_TIME, SampleColumns, epoch_of, start_of, valid_epochs,
};
use super::model::CalibratedSample;
use super::output::{SamplesTarget, Scratch};
use super::stream::PartSink;
use crate::data::cdf::{Data, DataType, Values};
use crate::results::parameters::Release;

/// Bytes gathered for each variable's scratch file before a write.
const COLUMN_BUFFER_BYTES: usize = 1 << 16;

/// One variable's values, on their way to its scratch file.
struct Column {
    scratch: Scratch,
    writer: BufWriter<File>,
    values: usize,
    data_type: DataType,
}

/// The variables in the order [`CdfColumns::take`] writes them.
const EPOCH: usize = 0;
const T: usize = 1;
const B: usize = 2;
const TEMPERATURE: usize = 3;
const QUALITY: usize = 4;
const B_STD: usize = 5;
const B_STD_FACILITY: usize = 6;

/// The sample variables streamed, stored in scratch files.
pub(super) struct Streamed {
    /// The variables.
    pub(super) columns: SampleColumns,
    /// The file's start (seconds since 1970, UTC) and its first sample's `t` \[s\].
    pub(super) start: (i64, Option<f64>),
    /// The files the values are stored in, removed when this is dropped (after the CDF is
    /// written).
    _scratch: Vec<Scratch>,
}

/// The CDF's sample variables, written as the samples come.
pub(super) struct CdfColumns<'a, F> {
    options: &'a CdfOptions,
    out_of_range: F,
    /// The file's start: seconds since 1970 and TT2000; known from [`PartSink::begin`].
    start: Option<(i64, i64)>,
    valid_epochs: (i64, i64),
    first_t_s: Option<f64>,
    columns: Vec<Column>,
}

impl<'a, F: Fn(f64) -> bool + Sync> CdfColumns<'a, F> {
    /// Scratch files beside `target` for the sample variables (with the 1σ where `with_std`);
    /// `out_of_range` says which temperatures the calibration does not hold at.
    pub(super) fn new(
        target: &SamplesTarget,
        options: &'a CdfOptions,
        release: &Release,
        out_of_range: F,
        with_std: bool,
    ) -> Result<Self, ApplyError> {
        let mut kinds = vec![
            ("epoch", DataType::Tt2000),
            ("t", DataType::Real8),
            ("b", DataType::Real8),
            ("temperature", DataType::Real8),
            ("quality", DataType::Uint1),
        ];
        if with_std {
            kinds.push(("b_std", DataType::Real8));
            kinds.push(("b_std_facility", DataType::Real8));
        }
        let columns = kinds
            .into_iter()
            .map(|(name, data_type)| {
                let (scratch, file) = Scratch::create(target, name)?;
                Ok(Column {
                    scratch,
                    writer: BufWriter::with_capacity(COLUMN_BUFFER_BYTES, file),
                    values: 0,
                    data_type,
                })
            })
            .collect::<Result<_, ApplyError>>()?;
        Ok(CdfColumns {
            options,
            out_of_range,
            start: None,
            valid_epochs: valid_epochs(release),
            first_t_s: None,
            columns,
        })
    }

    /// The sample variables as values stored in the scratch files.
    pub(super) fn finish(self) -> Result<Streamed, ApplyError> {
        let start_unix_s = self.start.map_or(0, |(s, _)| s);
        let mut stored = Vec::new();
        let mut scratches = Vec::new();
        for column in self.columns {
            let file = column
                .writer
                .into_inner()
                .map_err(|e| write_error(e.into_error()))?;
            file.sync_all().map_err(write_error)?;
            stored.push(Values {
                data_type: column.data_type,
                data: Data::Stored {
                    values: column.values,
                    path: column.scratch.path.clone(),
                },
            });
            scratches.push(column.scratch);
        }
        let mut stored = stored.into_iter();
        let mut next = || stored.next().expect("a column per variable");
        let (epoch, t, b, temperature, quality) = (next(), next(), next(), next(), next());
        let b_std = stored.next().zip(stored.next());
        Ok(Streamed {
            columns: SampleColumns {
                epoch,
                t,
                b,
                b_std,
                temperature,
                quality,
            },
            start: (start_unix_s, self.first_t_s),
            _scratch: scratches,
        })
    }
}

fn write_error(source: std::io::Error) -> ApplyError {
    ApplyError::Write {
        what: "the CDF's samples".to_owned(),
        source,
    }
}

impl<F: Fn(f64) -> bool + Sync> PartSink for CdfColumns<'_, F> {
    type Part = ();

    fn process(&self, _: &[CalibratedSample], (): &mut ()) {}

    fn begin(&mut self, metadata: &[(String, String)]) -> Result<(), ApplyError> {
        let start_utc = metadata
            .iter()
            .find(|(k, _)| k == "start_utc")
            .map(|(_, v)| v.as_str());
        self.start = Some(start_of(self.options, start_utc)?);
        Ok(())
    }

    fn take(&mut self, samples: &[CalibratedSample], (): &mut ()) -> Result<(), ApplyError> {
        let (_, start_tt2000) = self.start.expect("begin comes first");
        let (valid_from, valid_to) = self.valid_epochs;
        let with_std = self.columns.len() > B_STD;
        for s in samples {
            self.first_t_s.get_or_insert(s.t_s);
            let epoch = epoch_of(start_tt2000, s.t_s)?;
            let quality = u8::from((self.out_of_range)(s.sensor_temperature_c))
                * QUALITY_TEMPERATURE as u8
                + u8::from(!(valid_from..=valid_to).contains(&epoch)) * QUALITY_TIME as u8;
            let c = &mut self.columns;
            let mut put = |k: usize, bytes: &[u8], values: usize| {
                c[k].values += values;
                c[k].writer.write_all(bytes)
            };
            put(EPOCH, &epoch.to_le_bytes(), 1)
                .and_then(|()| put(T, &s.t_s.to_le_bytes(), 1))
                .and_then(|()| put(B, &le_bytes(s.field_nt), 3))
                .and_then(|()| put(TEMPERATURE, &s.sensor_temperature_c.to_le_bytes(), 1))
                .and_then(|()| put(QUALITY, &[quality], 1))
                .and_then(|()| {
                    if with_std {
                        put(B_STD, &le_bytes(s.field_std_nt), 3)?;
                        put(B_STD_FACILITY, &le_bytes(s.field_std_facility_nt), 3)?;
                    }
                    Ok(())
                })
                .map_err(write_error)?;
        }
        Ok(())
    }
}

/// Three doubles in the CDF's (IBMPC) encoding.
fn le_bytes(v: [f64; 3]) -> [u8; 24] {
    let mut out = [0u8; 24];
    for (chunk, x) in out.chunks_exact_mut(8).zip(v) {
        chunk.copy_from_slice(&x.to_le_bytes());
    }
    out
}
