//! What the twin plays: a field program as segments of applied field, and the recording
//! (file, orientation, temperatures) each measurement was made with.

use crate::engine::CoilAxis;
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

/// A field program (a facility `.MAG` file) as the twin plays it.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldProgram {
    /// Steps of every level (with both signs where the program says `±`) on each axis in turn,
    /// each held for `dwell_s`, optionally with zero field between steps; the program starts
    /// and ends at zero field.
    Linearity {
        /// Axes stepped, in order.
        axes: Vec<CoilAxis>,
        /// Step magnitudes \[nT\].
        levels_nt: Vec<f64>,
        /// Whether each level is applied with both signs, `+` first.
        both_signs: bool,
        /// Duration of each step \[s\].
        dwell_s: f64,
        /// Whether a zero-field step follows every step.
        zero_between: bool,
    },
    /// Field vectors in turn, each held for `dwell_s`, optionally with zero field between
    /// them; the program starts and ends at zero field. A turning field is one of these.
    Vectors {
        /// The fields in the order played, coil coordinates \[nT\].
        fields_nt: Vec<Vector3<f64>>,
        /// Duration of each field \[s\].
        dwell_s: f64,
        /// Whether a zero-field step follows every field.
        zero_between: bool,
    },
    /// Zero field in each listed position in turn (the box is turned between them).
    Offset {
        /// Position ids in the order visited.
        visits: Vec<i64>,
        /// Time in each position \[s\].
        dwell_s: f64,
    },
    /// Zero field throughout.
    ZeroField {
        /// Length of the recording \[s\].
        duration_s: f64,
    },
    /// A sinusoid on one axis at each frequency in turn.
    Frequency {
        /// The axis carrying the field.
        axis: CoilAxis,
        /// Peak amplitude \[nT\].
        amplitude_nt: f64,
        /// Frequencies in the order applied \[Hz\].
        frequencies_hz: Vec<f64>,
        /// Time at each frequency \[s\].
        dwell_s: f64,
    },
}

/// One stretch of a program: a constant DC field or one sinusoid, in one position.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Length \[s\].
    pub duration_s: f64,
    /// DC field, coil coordinates \[nT\].
    pub field_nt: Vector3<f64>,
    /// An AC field: axis, peak amplitude \[nT\] and frequency \[Hz\].
    pub ac: Option<(CoilAxis, f64, f64)>,
    /// Position id, where the program moves the box.
    pub position: Option<i64>,
}

impl FieldProgram {
    /// The program as a sequence of segments.
    pub fn segments(&self) -> Vec<Segment> {
        let dc = |duration_s: f64, field_nt: Vector3<f64>| Segment {
            duration_s,
            field_nt,
            ac: None,
            position: None,
        };
        match self {
            FieldProgram::Linearity {
                axes,
                levels_nt,
                both_signs,
                dwell_s,
                zero_between,
            } => {
                let mut out = vec![dc(*dwell_s, Vector3::zeros())];
                let signs: &[f64] = if *both_signs { &[1.0, -1.0] } else { &[1.0] };
                for axis in axes {
                    for level in levels_nt {
                        for sign in signs {
                            let mut field = Vector3::zeros();
                            field[axis.index()] = sign * level;
                            out.push(dc(*dwell_s, field));
                            if *zero_between {
                                out.push(dc(*dwell_s, Vector3::zeros()));
                            }
                        }
                    }
                }
                if !zero_between {
                    out.push(dc(*dwell_s, Vector3::zeros()));
                }
                out
            }
            FieldProgram::Vectors {
                fields_nt,
                dwell_s,
                zero_between,
            } => {
                let mut out = vec![dc(*dwell_s, Vector3::zeros())];
                for field in fields_nt {
                    out.push(dc(*dwell_s, *field));
                    if *zero_between {
                        out.push(dc(*dwell_s, Vector3::zeros()));
                    }
                }
                if !zero_between {
                    out.push(dc(*dwell_s, Vector3::zeros()));
                }
                out
            }
            FieldProgram::Offset { visits, dwell_s } => visits
                .iter()
                .map(|p| Segment {
                    position: Some(*p),
                    ..dc(*dwell_s, Vector3::zeros())
                })
                .collect(),
            FieldProgram::ZeroField { duration_s } => vec![dc(*duration_s, Vector3::zeros())],
            FieldProgram::Frequency {
                axis,
                amplitude_nt,
                frequencies_hz,
                dwell_s,
            } => frequencies_hz
                .iter()
                .map(|f| Segment {
                    ac: Some((*axis, *amplitude_nt, *f)),
                    ..dc(*dwell_s, Vector3::zeros())
                })
                .collect(),
        }
    }
}

/// How the sensor sits in the coil system during a measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct Orientation {
    /// The mounting position's name, for the twin's per-position mounting truth.
    pub position: Option<String>,
    /// Rotation from coil coordinates to the ideal sensor frame (`R_nom` for a mounting
    /// position; a general rotation for a setup given by elevation and azimuth).
    pub coil_to_sensor: Matrix3<f64>,
}

/// One recording as the campaign plans it: which program played where and when. The twin
/// turns it into a [`MeasurementSetup`] by adding the temperatures of its model
/// ([`super::thermal::setups`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The file, as the campaign writes it.
    pub file: String,
    /// The program played; a zero-field run lasts until the next recording (unbounded for the
    /// last one) and the twin cuts it to its truth's longest zero-field recording.
    pub program: FieldProgram,
    /// The orientation for programs that do not move the box.
    pub orientation: Orientation,
    /// Orientations by position id, for programs that visit positions.
    pub positions: BTreeMap<i64, Orientation>,
    /// Start of the recording, seconds since the campaign's first day began.
    pub start_s: f64,
}

/// Everything the twin needs to know about one measurement besides its truth.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementSetup {
    /// The file, as the campaign writes it (also the seed of its random stream).
    pub file: String,
    /// The program played.
    pub program: FieldProgram,
    /// The orientation for programs that do not move the box.
    pub orientation: Orientation,
    /// Orientations by position id, for programs that visit positions.
    pub positions: BTreeMap<i64, Orientation>,
    /// Start of the recording, seconds since the campaign's first day began (for the drift).
    pub start_s: f64,
    /// Sensor temperature at the start and at the end of the recording [°C].
    pub sensor_temperature_c: (f64, f64),
    /// Coil-system temperature at the start and at the end [°C]; `None` takes the truth's
    /// `coil.temperature_c` throughout.
    pub coil_temperature_c: Option<(f64, f64)>,
}
