//! The used samples of a streamed linear calibration past its in-memory budget, kept in an
//! anonymous scratch file as their bits, so the residual pass reads them back at disk speed
//! instead of parsing the measurement file a second time.

use std::io::{BufReader, BufWriter, Read, Seek, Write};

use nalgebra::Vector3;

use crate::engine::{UsedSampleSpill, UsedSamples};

/// Bytes of one sample: time, raw output and field, seven `f64`.
const SAMPLE_BYTES: usize = 7 * 8;

/// Samples handed back per call of the replay.
const REPLAY_SAMPLES: usize = 1 << 14;

/// A [`UsedSampleSpill`] in a scratch file the system removes when it is closed, however the
/// process ends.
pub struct FileSpill {
    file: BufWriter<std::fs::File>,
    samples: u64,
}

impl FileSpill {
    /// A spill in a new scratch file of the temporary folder (`TMPDIR`).
    pub fn new() -> std::io::Result<Self> {
        Ok(FileSpill {
            file: BufWriter::with_capacity(1 << 20, tempfile::tempfile()?),
            samples: 0,
        })
    }
}

impl UsedSampleSpill for FileSpill {
    fn append(&mut self, samples: UsedSamples<'_>) -> Result<(), String> {
        let mut record = [0u8; SAMPLE_BYTES];
        let UsedSamples {
            t_s,
            raw_ent,
            field_nt,
        } = samples;
        for ((t, raw), field) in t_s.iter().zip(raw_ent).zip(field_nt) {
            let values = [*t, raw.x, raw.y, raw.z, field.x, field.y, field.z];
            for (bytes, value) in record.chunks_exact_mut(8).zip(values) {
                bytes.copy_from_slice(&value.to_le_bytes());
            }
            self.file.write_all(&record).map_err(|e| e.to_string())?;
        }
        self.samples += t_s.len() as u64;
        Ok(())
    }

    fn replay(&mut self, each: &mut dyn FnMut(UsedSamples<'_>)) -> Result<(), String> {
        self.file.flush().map_err(|e| e.to_string())?;
        let file = self.file.get_mut();
        file.rewind().map_err(|e| e.to_string())?;
        let mut reader = BufReader::with_capacity(1 << 20, &*file);
        let mut bytes = vec![0u8; REPLAY_SAMPLES * SAMPLE_BYTES];
        let (mut t_s, mut raw_ent, mut field_nt) = (Vec::new(), Vec::new(), Vec::new());
        let mut left = self.samples;
        while left > 0 {
            let n = left.min(REPLAY_SAMPLES as u64) as usize;
            let chunk = &mut bytes[..n * SAMPLE_BYTES];
            reader.read_exact(chunk).map_err(|e| e.to_string())?;
            t_s.clear();
            raw_ent.clear();
            field_nt.clear();
            for record in chunk.chunks_exact(SAMPLE_BYTES) {
                let v = |k: usize| {
                    let mut b = [0u8; 8];
                    b.copy_from_slice(&record[8 * k..8 * k + 8]);
                    f64::from_le_bytes(b)
                };
                t_s.push(v(0));
                raw_ent.push(Vector3::new(v(1), v(2), v(3)));
                field_nt.push(Vector3::new(v(4), v(5), v(6)));
            }
            each(UsedSamples {
                t_s: &t_s,
                raw_ent: &raw_ent,
                field_nt: &field_nt,
            });
            left -= n as u64;
        }
        // Appends after a replay go on at the end.
        file.seek(std::io::SeekFrom::End(0))
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replays_every_sample_bit_for_bit_in_order() {
        let mut spill = FileSpill::new().unwrap();
        let n = 3 * REPLAY_SAMPLES + 17;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.1 + 1e-300).collect();
        let raw: Vec<Vector3<f64>> = (0..n)
            .map(|i| Vector3::new(-(i as f64), f64::MIN_POSITIVE, 1.0 / (i as f64 + 3.0)))
            .collect();
        let field: Vec<Vector3<f64>> = (0..n)
            .map(|i| Vector3::new(i as f64 * 1e4, -0.0, f64::MAX))
            .collect();
        let half = n / 2;
        for range in [0..half, half..n] {
            let run = UsedSamples {
                t_s: &t[range.clone()],
                raw_ent: &raw[range.clone()],
                field_nt: &field[range],
            };
            spill.append(run).unwrap();
        }
        let (mut t2, mut raw2, mut field2) = (Vec::new(), Vec::new(), Vec::new());
        spill
            .replay(&mut |run| {
                t2.extend_from_slice(run.t_s);
                raw2.extend_from_slice(run.raw_ent);
                field2.extend_from_slice(run.field_nt);
            })
            .unwrap();
        let bits = |v: &[Vector3<f64>]| -> Vec<[u64; 3]> {
            v.iter()
                .map(|x| [x.x, x.y, x.z].map(f64::to_bits))
                .collect()
        };
        assert_eq!(
            t.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            t2.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(bits(&raw), bits(&raw2));
        assert_eq!(bits(&field), bits(&field2));
    }
}
