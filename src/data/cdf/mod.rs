//! NASA's Common Data Format (CDF, version 3), the format mission data live in: the subset a
//! calibration pipeline exchanges, written and read from the format's specification (CDF
//! Internal Format Description, version 3.9). One uncompressed single-file CDF of zVariables
//! and attributes; the writer uses the IBMPC (little-endian) encoding and row majority, the
//! reader takes any IEEE encoding of either byte order and refuses compression, VAX floats
//! and rVariables with a message that says so.
//!
//! No maintained crate writes CDF (the one published, `cdf` 0.1, has one author and no
//! writer of ISTP attributes), and the part a calibration file needs is small; independent
//! readers (cdflib) check what is written here, in the tests.

mod model;
mod read;
pub mod tt2000;
mod write;

pub use model::{Cdf, Data, DataType, MAGIC, Values, Variable, is_cdf};
pub use read::{CdfError, read_cdf};
pub use write::write_cdf;

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) fn example() -> Cdf {
        let epoch = Values::integers(DataType::Tt2000, vec![1, 2, 3]);
        Cdf {
            globals: vec![
                ("Project".into(), vec![Values::text("fluxcamp")]),
                (
                    "Parents".into(),
                    vec![Values::text("a.toml"), Values::text("b.csv")],
                ),
            ],
            variables: vec![
                Variable {
                    name: "Epoch".into(),
                    dims: vec![],
                    record_varying: true,
                    values: epoch,
                    pad: Some(Values::integers(DataType::Tt2000, vec![i64::MIN])),
                    attributes: vec![("UNITS".into(), Values::text("ns"))],
                },
                Variable {
                    name: "b".into(),
                    dims: vec![3],
                    record_varying: true,
                    values: Values::real8(vec![
                        0.1,
                        -2.5e-300,
                        f64::MAX,
                        1.0,
                        2.0,
                        3.0,
                        -0.0,
                        7.0,
                        8.0,
                    ]),
                    pad: Some(Values::real8(vec![-1e31])),
                    attributes: vec![
                        ("UNITS".into(), Values::text("nT")),
                        ("VALIDMIN".into(), Values::real8(vec![-1e6])),
                    ],
                },
                Variable {
                    name: "label".into(),
                    dims: vec![3],
                    record_varying: false,
                    values: Values {
                        data_type: DataType::Char,
                        data: Data::Text(vec!["B_x".into(), "B_y".into(), "B_z".into()]),
                    },
                    pad: None,
                    attributes: vec![],
                },
                Variable {
                    name: "quality".into(),
                    dims: vec![],
                    record_varying: true,
                    values: Values::integers(DataType::Uint1, vec![0, 1, 3]),
                    pad: None,
                    attributes: vec![(
                        "FILLVAL".into(),
                        Values::integers(DataType::Uint1, vec![255]),
                    )],
                },
            ],
        }
    }

    #[test]
    fn what_is_written_reads_back_to_the_bit() {
        let cdf = example();
        let mut bytes = Vec::new();
        write_cdf(&cdf, &mut bytes).unwrap();
        assert!(is_cdf(&bytes));
        let back = read_cdf(&bytes).unwrap();
        assert_eq!(back, cdf);
        let b = back.variable("b").unwrap();
        assert_eq!(b.records(), 3);
        let Data::Float(v) = &b.values.data else {
            panic!("b reads as doubles")
        };
        assert_eq!(v[1].to_bits(), (-2.5e-300f64).to_bits());
        assert_eq!(v[6].to_bits(), (-0.0f64).to_bits());
    }

    /// Values stored in files, encoded as the writer encodes them, give the bytes the same
    /// values in memory give; a file of the wrong length is refused.
    #[test]
    fn stored_values_write_the_bytes_of_values_in_memory() {
        let cdf = example();
        let mut in_memory = Vec::new();
        write_cdf(&cdf, &mut in_memory).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let mut stored = cdf.clone();
        for (k, variable) in stored.variables.iter_mut().enumerate() {
            if !variable.record_varying {
                continue;
            }
            let mut encoded = Vec::new();
            match &variable.values.data {
                Data::Float(v) => v.iter().for_each(|x| encoded.extend(x.to_le_bytes())),
                Data::Integer(v) if variable.values.data_type == DataType::Uint1 => {
                    v.iter().for_each(|x| encoded.push(*x as u8))
                }
                Data::Integer(v) => v.iter().for_each(|x| encoded.extend(x.to_le_bytes())),
                _ => unreachable!("the example's varying variables are numbers"),
            }
            let path = dir.path().join(format!("{k}.bin"));
            std::fs::write(&path, &encoded).unwrap();
            let values = variable.values.data.len();
            variable.values.data = Data::Stored { values, path };
        }
        let mut from_files = Vec::new();
        write_cdf(&stored, &mut from_files).unwrap();
        assert_eq!(from_files, in_memory);
        let Data::Stored { path, .. } = &stored.variables[0].values.data else {
            panic!("Epoch is stored")
        };
        std::fs::write(path, [0u8; 3]).unwrap();
        let err = write_cdf(&stored, &mut Vec::new()).unwrap_err().to_string();
        assert!(err.contains("not the 24"), "{err}");
    }

    #[test]
    fn a_variable_without_records_reads_back_empty() {
        let mut cdf = example();
        cdf.variables.truncate(1);
        cdf.variables[0].values = Values::integers(DataType::Tt2000, vec![]);
        let mut bytes = Vec::new();
        write_cdf(&cdf, &mut bytes).unwrap();
        assert_eq!(read_cdf(&bytes).unwrap(), cdf);
    }

    #[test]
    fn damaged_files_are_refused_with_a_reason_never_a_panic() {
        let mut bytes = Vec::new();
        write_cdf(&example(), &mut bytes).unwrap();
        // Every truncation, and every byte set to 0xFF in turn, reads or fails cleanly.
        for end in 0..bytes.len() {
            let _ = read_cdf(&bytes[..end]);
        }
        for at in 0..bytes.len() {
            let mut damaged = bytes.clone();
            damaged[at] = 0xFF;
            let _ = read_cdf(&damaged);
            damaged[at] = 0x7F;
            let _ = read_cdf(&damaged);
        }
        let err = read_cdf(&bytes[..100]).unwrap_err().to_string();
        assert!(err.contains("ends"), "{err}");
        let mut compressed = bytes.clone();
        compressed[4..8].copy_from_slice(&[0xCC, 0xCC, 0x00, 0x01]);
        let err = read_cdf(&compressed).unwrap_err().to_string();
        assert!(err.contains("compressed"), "{err}");
    }
}
