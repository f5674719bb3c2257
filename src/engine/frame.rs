//! Coordinate frames: how a mounting position maps coil axes onto sensor axes.
//!
//! A position is written the way the report writes it, `X_m = -Z_c, Y_m = Y_c, Z_m = X_c`:
//! each sensor axis is one coil axis with a sign. The nominal rotation `R_nom` (coil → sensor,
//! `B^c = R_nom B^FLD`) is derived from that mapping and is never typed by hand.

use nalgebra::Matrix3;
use std::fmt;

/// One axis of the coil system (`X_c`, `Y_c`, `Z_c`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CoilAxis {
    /// `X_c`
    X,
    /// `Y_c`
    Y,
    /// `Z_c`
    Z,
}

impl CoilAxis {
    /// All three axes in x, y, z order.
    pub const ALL: [CoilAxis; 3] = [CoilAxis::X, CoilAxis::Y, CoilAxis::Z];

    /// Column index of this axis in coil-frame vectors (0, 1, 2).
    pub fn index(self) -> usize {
        match self {
            CoilAxis::X => 0,
            CoilAxis::Y => 1,
            CoilAxis::Z => 2,
        }
    }
}

impl fmt::Display for CoilAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            CoilAxis::X => "X_c",
            CoilAxis::Y => "Y_c",
            CoilAxis::Z => "Z_c",
        };
        f.write_str(name)
    }
}

/// One axis of the sensor (`X_m`, `Y_m`, `Z_m`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SensorAxis {
    /// `X_m`
    X,
    /// `Y_m`
    Y,
    /// `Z_m`
    Z,
}

impl SensorAxis {
    /// All three axes in x, y, z order.
    pub const ALL: [SensorAxis; 3] = [SensorAxis::X, SensorAxis::Y, SensorAxis::Z];

    /// Row index of this axis in sensor-frame vectors (0, 1, 2).
    pub fn index(self) -> usize {
        match self {
            SensorAxis::X => 0,
            SensorAxis::Y => 1,
            SensorAxis::Z => 2,
        }
    }

    /// Lower-case component letter, as used in tables (`x`, `y`, `z`).
    pub fn letter(self) -> char {
        ['x', 'y', 'z'][self.index()]
    }
}

impl fmt::Display for SensorAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            SensorAxis::X => "X_m",
            SensorAxis::Y => "Y_m",
            SensorAxis::Z => "Z_m",
        };
        f.write_str(name)
    }
}

/// A coil axis with a sign: the right-hand side of `X_m = -Z_c`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SignedAxis {
    /// `true` for `-Z_c`.
    pub negative: bool,
    /// The coil axis.
    pub axis: CoilAxis,
}

impl SignedAxis {
    /// `+axis`.
    pub fn plus(axis: CoilAxis) -> Self {
        SignedAxis {
            negative: false,
            axis,
        }
    }

    /// `-axis`.
    pub fn minus(axis: CoilAxis) -> Self {
        SignedAxis {
            negative: true,
            axis,
        }
    }

    fn sign(self) -> f64 {
        if self.negative { -1.0 } else { 1.0 }
    }
}

impl fmt::Display for SignedAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.negative {
            write!(f, "-{}", self.axis)
        } else {
            write!(f, "{}", self.axis)
        }
    }
}

/// Why an axis mapping does not describe a nominal rotation.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MappingError {
    /// Two sensor axes are mapped onto the same coil axis.
    #[error("{first} and {second} both use {axis}: every coil axis must appear exactly once")]
    AxisReused {
        /// The coil axis used twice.
        axis: CoilAxis,
        /// The first sensor axis that uses it.
        first: SensorAxis,
        /// The second sensor axis that uses it.
        second: SensorAxis,
    },
    /// The mapping is a reflection (determinant −1), not a rotation.
    #[error(
        "the mapping has determinant -1: it mirrors the sensor instead of rotating it; flip the sign of one axis"
    )]
    NotRotation,
}

/// The axis mapping of one mounting position: which signed coil axis each sensor axis sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct AxisMapping {
    /// Right-hand sides for `X_m`, `Y_m`, `Z_m`, in that order.
    pub axes: [SignedAxis; 3],
}

impl AxisMapping {
    /// The standard alignment `X_m = X_c, Y_m = Y_c, Z_m = Z_c`.
    pub const IDENTITY: AxisMapping = AxisMapping {
        axes: [
            SignedAxis {
                negative: false,
                axis: CoilAxis::X,
            },
            SignedAxis {
                negative: false,
                axis: CoilAxis::Y,
            },
            SignedAxis {
                negative: false,
                axis: CoilAxis::Z,
            },
        ],
    };

    /// Builds a mapping from the right-hand sides of `X_m`, `Y_m`, `Z_m`.
    pub fn new(x_m: SignedAxis, y_m: SignedAxis, z_m: SignedAxis) -> Self {
        AxisMapping {
            axes: [x_m, y_m, z_m],
        }
    }

    /// The signed coil axis that `sensor` sees.
    pub fn get(&self, sensor: SensorAxis) -> SignedAxis {
        self.axes[sensor.index()]
    }

    /// The nominal rotation `R_nom` (coil → sensor), checked to be a signed permutation with
    /// determinant +1.
    pub fn r_nom(&self) -> Result<Matrix3<f64>, MappingError> {
        for (i, a) in self.axes.iter().enumerate() {
            for (j, b) in self.axes.iter().enumerate().skip(i + 1) {
                if a.axis == b.axis {
                    return Err(MappingError::AxisReused {
                        axis: a.axis,
                        first: SensorAxis::ALL[i],
                        second: SensorAxis::ALL[j],
                    });
                }
            }
        }
        let r = self.matrix();
        if r.determinant() < 0.0 {
            return Err(MappingError::NotRotation);
        }
        Ok(r)
    }

    /// The signed permutation matrix of the mapping, whether or not it is a rotation.
    pub fn matrix(&self) -> Matrix3<f64> {
        let mut r = Matrix3::zeros();
        for (row, a) in self.axes.iter().enumerate() {
            r[(row, a.axis.index())] = a.sign();
        }
        r
    }

    /// Whether `sensor` sees the same coil axis with the opposite sign in `other`: the
    /// condition for a normal/turned offset pair.
    pub fn flips(&self, other: &AxisMapping, sensor: SensorAxis) -> bool {
        let a = self.get(sensor);
        let b = other.get(sensor);
        a.axis == b.axis && a.negative != b.negative
    }
}

impl fmt::Display for AxisMapping {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "X_m={}, Y_m={}, Z_m={}",
            self.axes[0], self.axes[1], self.axes[2]
        )
    }
}

/// Why a written axis mapping could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "cannot read the axis mapping `{text}`: {reason}; write it as the report does, e.g. `X_m=-Z_c, Y_m=Y_c, Z_m=X_c`"
)]
pub struct MappingSyntaxError {
    /// The text as given.
    pub text: String,
    /// What is wrong with it.
    pub reason: String,
}

impl std::str::FromStr for AxisMapping {
    type Err = MappingSyntaxError;

    /// Reads the report's notation `X_m=-Z_c, Y_m=Y_c, Z_m=X_c` (commas or semicolons between
    /// the three equations, spaces anywhere, sensor axes in any order, each exactly once).
    /// Only the notation is checked here; [`AxisMapping::r_nom`] checks that it is a rotation.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let fail = |reason: String| MappingSyntaxError {
            text: text.to_string(),
            reason,
        };
        let mut axes: [Option<SignedAxis>; 3] = [None; 3];
        let equations: Vec<&str> = text
            .split([',', ';'])
            .map(str::trim)
            .filter(|e| !e.is_empty())
            .collect();
        if equations.len() != 3 {
            return Err(fail(format!(
                "found {} equations, expected one for each of X_m, Y_m, Z_m",
                equations.len()
            )));
        }
        for equation in equations {
            let (lhs, rhs) = equation
                .split_once('=')
                .ok_or_else(|| fail(format!("`{equation}` has no `=`")))?;
            let sensor = match lhs.trim() {
                "X_m" | "x_m" => SensorAxis::X,
                "Y_m" | "y_m" => SensorAxis::Y,
                "Z_m" | "z_m" => SensorAxis::Z,
                other => {
                    return Err(fail(format!(
                        "`{other}` is not a sensor axis (X_m, Y_m, Z_m)"
                    )));
                }
            };
            let rhs = rhs.trim();
            let (negative, name) = match rhs.strip_prefix('-') {
                Some(rest) => (true, rest.trim()),
                None => (false, rhs.strip_prefix('+').unwrap_or(rhs).trim()),
            };
            let axis = match name {
                "X_c" | "x_c" => CoilAxis::X,
                "Y_c" | "y_c" => CoilAxis::Y,
                "Z_c" | "z_c" => CoilAxis::Z,
                other => {
                    return Err(fail(format!(
                        "`{other}` is not a coil axis (X_c, Y_c, Z_c)"
                    )));
                }
            };
            let slot = &mut axes[sensor.index()];
            if slot.is_some() {
                return Err(fail(format!("{sensor} is given twice")));
            }
            *slot = Some(SignedAxis { negative, axis });
        }
        match axes {
            [Some(x), Some(y), Some(z)] => Ok(AxisMapping::new(x, y, z)),
            _ => Err(fail("every sensor axis needs one equation".into())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_notation_parses() {
        let m: AxisMapping = "X_m = -Z_c, Y_m = Y_c, Z_m = X_c".parse().unwrap();
        assert_eq!(m.to_string(), "X_m=-Z_c, Y_m=Y_c, Z_m=X_c");
        let m: AxisMapping = "Z_m=Z_c;X_m=X_c;Y_m=Y_c".parse().unwrap();
        assert_eq!(m, AxisMapping::IDENTITY);
        for bad in [
            "X_m=X_c,Y_m=Y_c",
            "X_m=X_c,X_m=Y_c,Z_m=Z_c",
            "X_m=W_c,Y_m=Y_c,Z_m=Z_c",
            "X_m X_c,Y_m=Y_c,Z_m=Z_c",
        ] {
            assert!(bad.parse::<AxisMapping>().is_err(), "{bad}");
        }
    }

    #[test]
    fn position_4_of_the_report_gives_its_printed_r_nom() {
        // 6.7.1: X_m = -Z_c, Y_m = Y_c, Z_m = X_c.
        let m = AxisMapping::new(
            SignedAxis::minus(CoilAxis::Z),
            SignedAxis::plus(CoilAxis::Y),
            SignedAxis::plus(CoilAxis::X),
        );
        let r = m.r_nom().unwrap();
        let printed = Matrix3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
        assert_eq!(r, printed);
    }

    #[test]
    fn reused_axis_is_rejected() {
        let m = AxisMapping::new(
            SignedAxis::plus(CoilAxis::X),
            SignedAxis::plus(CoilAxis::X),
            SignedAxis::plus(CoilAxis::Z),
        );
        assert!(matches!(
            m.r_nom(),
            Err(MappingError::AxisReused {
                axis: CoilAxis::X,
                ..
            })
        ));
    }

    #[test]
    fn reflection_is_rejected() {
        let m = AxisMapping::new(
            SignedAxis::minus(CoilAxis::X),
            SignedAxis::plus(CoilAxis::Y),
            SignedAxis::plus(CoilAxis::Z),
        );
        assert_eq!(m.r_nom(), Err(MappingError::NotRotation));
    }

    #[test]
    fn report_offset_pairs_flip() {
        let p1 = AxisMapping::IDENTITY;
        let p2 = AxisMapping::new(
            SignedAxis::minus(CoilAxis::X),
            SignedAxis::minus(CoilAxis::Y),
            SignedAxis::plus(CoilAxis::Z),
        );
        assert!(p1.flips(&p2, SensorAxis::X));
        assert!(p1.flips(&p2, SensorAxis::Y));
        assert!(!p1.flips(&p2, SensorAxis::Z));
    }
}
