//! The instrument as a campaign declares it: its sensors and their mountings, channels,
//! field ranges, modes and noise; and the turns a mounting is written with.

use super::span::{Span, Spanned};
use super::steps::InstrumentPart;
use super::units::Quantity;
use crate::engine::frame::{CoilAxis, SensorAxis};

/// Role of a temperature channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelRole {
    /// On the sensor (T59).
    Sensor,
    /// On the coil system (T29).
    Coil,
    /// Any other thermistor (electronics, housekeeping).
    Housekeeping,
}

/// `channel T59 sensor`.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// The channel name used in readings and thermal fits.
    pub name: Spanned<String>,
    /// What it measures.
    pub role: Spanned<ChannelRole>,
    /// `column t_elec`: the file's column of a housekeeping channel, or of a sensor's own
    /// temperature where the instrument has several (the format's `t_sensor` otherwise).
    pub column: Option<Spanned<String>>,
    /// `thermometer 0.5 °C`: the 1σ of what a housekeeping channel reads, which a thermal fit
    /// against it takes in place of the facility's thermometer (that certifies the sensor's).
    pub thermometer: Option<Spanned<Quantity>>,
}

/// Phase settings of the three axes, `phase x 104 y 107 z 109`.
#[derive(Debug, Clone, PartialEq)]
pub struct Phases {
    /// Values for X, Y, Z (any may be left out in a change).
    pub values: [Option<Spanned<i64>>; 3],
    /// The whole setting.
    pub span: Span,
}

/// The `instrument { ... }` block.
#[derive(Debug, Clone, PartialEq)]
pub struct Instrument {
    /// Default DUT phase settings.
    pub phase: Option<Phases>,
    /// Nominal sample rate.
    pub sample_rate: Option<Spanned<Quantity>>,
    /// Nominal conversion factor.
    pub conversion: Option<Spanned<Quantity>>,
    /// Temperature channels.
    pub channels: Vec<Channel>,
    /// `noise { … }`: the raw output's noise, which `plan --predict` takes before the twin's.
    pub noise: Option<NoiseDeclaration>,
    /// `sensor outboard { … }`: the sensors of an instrument with several, in order; the
    /// first is the one the format's own columns and the twin hold.
    pub sensors: Vec<SensorDeclaration>,
    /// `range R0 conversion 2 nT/count`: the field ranges, each calibrated on its own.
    pub ranges: Vec<RangeDeclaration>,
    /// `mode burst 128 Hz`: the recording modes and their sample rates.
    pub modes: Vec<ModeDeclaration>,
    /// `spice_frame "NAME" id N relative "REF"`: the SPICE frame of an instrument's one sensor.
    pub spice_frame: Option<Spanned<SpiceFrame>>,
    /// The whole block.
    pub span: Span,
}

/// `spice_frame "HELIX_MAG_OB" id -999101 relative "HELIX_MAG_OB_MOUNT" center -999`: the
/// name and NAIF id a mission gives the sensor's frame, and the frame its mounting is given
/// in, for the frames kernel a run writes.
#[derive(Debug, Clone, PartialEq)]
pub struct SpiceFrame {
    /// The frame's name.
    pub name: Spanned<String>,
    /// Its NAIF id (negative, as the ids of instrument frames are).
    pub id: Spanned<i64>,
    /// The frame the calibration's nominal mounting is, which the mission's kernels define.
    pub relative: Spanned<String>,
    /// The NAIF id of the body it is on: the spacecraft (by NAIF's convention, the id
    /// divided by 1000, where not given).
    pub center: Option<Spanned<i64>>,
}

/// The longest frame name SPICE keeps.
pub const MAX_FRAME_NAME: usize = 32;

/// Why `name` is not a frame name SPICE reads as written, if it is not.
pub fn bad_frame_name(name: &str) -> Option<String> {
    if name.is_empty() || name.len() > MAX_FRAME_NAME {
        return Some(format!(
            "it has {} characters (1 to {MAX_FRAME_NAME})",
            name.chars().count()
        ));
    }
    if !name.starts_with(|c: char| c.is_ascii_uppercase()) {
        return Some("it does not begin with a capital letter".into());
    }
    name.chars()
        .find(|c| !(c.is_ascii_uppercase() || c.is_ascii_digit() || *c == '_'))
        .map(|c| format!("`{c}` is not a capital letter, a digit or `_`"))
}

impl SpiceFrame {
    /// The NAIF id of the frame's centre: as given, or by NAIF's convention for instrument
    /// ids (`-999101` is on spacecraft `-999`).
    pub fn center_id(&self) -> i64 {
        self.center
            .as_ref()
            .map_or(self.id.value / 1000, |c| c.value)
    }
}

impl Instrument {
    /// The sensor called `name`, with its place among the sensors.
    pub fn sensor(&self, name: &str) -> Option<(usize, &SensorDeclaration)> {
        self.sensors
            .iter()
            .enumerate()
            .find(|(_, s)| s.name.value == name)
    }

    /// The range called `name`.
    pub fn range(&self, name: &str) -> Option<&RangeDeclaration> {
        self.ranges.iter().find(|r| r.name.value == name)
    }

    /// The mode called `name`.
    pub fn mode(&self, name: &str) -> Option<&ModeDeclaration> {
        self.modes.iter().find(|m| m.name.value == name)
    }

    /// The sensor, range and mode a step with `part` calibrates: each it names, or the only
    /// one the instrument declares. A name the instrument does not declare, or none where it
    /// declares several, resolves to nothing (`check` says so).
    pub fn resolve(&self, part: &InstrumentPart) -> ResolvedPart<'_> {
        let sensor = match &part.sensor {
            Some(name) => self.sensor(&name.value),
            None if self.sensors.len() == 1 => Some((0, &self.sensors[0])),
            None => None,
        };
        let range = match &part.range {
            Some(name) => self.range(&name.value),
            None if self.ranges.len() == 1 => Some(&self.ranges[0]),
            None => None,
        };
        ResolvedPart {
            sensor,
            range,
            mode: part.mode.as_ref().and_then(|m| self.mode(&m.value)),
        }
    }

    /// The nominal sample rate \[Hz\] a step with `part` is recorded at: its mode's, or the
    /// instrument's `sample_rate`.
    pub fn rate_of(&self, part: &InstrumentPart) -> Option<f64> {
        self.resolve(part)
            .mode
            .map(|m| &m.sample_rate)
            .or(self.sample_rate.as_ref())
            .map(|q| q.value.value)
    }

    /// The channel called `name`.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name.value == name)
    }

    /// Whether channel `name` reads a sensor's temperature: the `sensor` channel, or a
    /// sensor's own `temperature` channel (a fit against it is against the sensor's own).
    pub fn reads_sensor_temperature(&self, name: &str) -> bool {
        self.channel(name)
            .is_some_and(|c| c.role.value == ChannelRole::Sensor)
            || self
                .sensors
                .iter()
                .any(|s| s.temperature.as_ref().is_some_and(|t| t.value == name))
    }
}

/// The parts of the instrument one step calibrates, as [`Instrument::resolve`] finds them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedPart<'a> {
    /// The sensor and its place among the sensors.
    pub sensor: Option<(usize, &'a SensorDeclaration)>,
    /// The field range.
    pub range: Option<&'a RangeDeclaration>,
    /// The recording mode.
    pub mode: Option<&'a ModeDeclaration>,
}

/// A conversion of each raw axis, `conversion 0.25 nT/count` (all three) or
/// `conversion 0.25 nT/count 0.2502 nT/count 0.2497 nT/count` (x, y, z).
pub type AxisConversion = Spanned<[Quantity; 3]>;

/// `sensor inboard { columns raw_ib_x raw_ib_y raw_ib_z; temperature T_IB; turn 2 deg about
/// X_m }`: one sensor of an instrument with several, where its columns are, and how it sits
/// on the mounting the positions describe.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorDeclaration {
    /// Its name, which steps give as `sensor NAME`.
    pub name: Spanned<String>,
    /// Its raw x, y, z columns in the files (the format's `raw_x`, `raw_y`, `raw_z` if not
    /// given).
    pub columns: Option<Spanned<[Spanned<String>; 3]>>,
    /// The channel its temperature is read from (the `sensor` channel's `t_sensor` if not
    /// given).
    pub temperature: Option<Spanned<String>>,
    /// Its own conversion, before the instrument's.
    pub conversion: Option<AxisConversion>,
    /// `rotation [9 numbers]`: its axes in the frame of the mounting the positions describe
    /// (the frame of the first sensor), row by row.
    pub rotation: Option<Spanned<[f64; 9]>>,
    /// Turns after the rotation: a sensor tilted on its bracket.
    pub turns: Vec<Turn>,
    /// `spice_frame "NAME" id N relative "REF"`: the SPICE frame of this sensor.
    pub spice_frame: Option<Spanned<SpiceFrame>>,
    /// The whole declaration.
    pub span: Span,
}

impl SensorDeclaration {
    /// The rotation from the positions' sensor frame to this sensor's: `R_nom` of this sensor
    /// in a position is this times the position's.
    pub fn mounting(&self) -> nalgebra::Matrix3<f64> {
        let r = match &self.rotation {
            Some(m) => nalgebra::Matrix3::from_row_slice(&m.value),
            None => nalgebra::Matrix3::identity(),
        };
        apply_turns(r, &self.turns)
    }
}

/// `range R2 conversion 0.125 nT/count`: a field range of the instrument, calibrated on its
/// own; its conversion, where given, before the sensor's and the instrument's.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeDeclaration {
    /// Its name, which steps give as `range NAME`.
    pub name: Spanned<String>,
    /// The counts' size in this range.
    pub conversion: Option<AxisConversion>,
    /// The whole declaration.
    pub span: Span,
}

/// `mode burst 128 Hz`: a recording mode and its nominal sample rate.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeDeclaration {
    /// Its name, which steps give as `mode NAME`.
    pub name: Spanned<String>,
    /// Its nominal sample rate.
    pub sample_rate: Spanned<Quantity>,
    /// The whole declaration.
    pub span: Span,
}

/// `noise { white 0.003 enT; pink_corner 14 Hz; field 0.121 enT 0.085 enT 0.147 enT at 11000 nT;
/// field_exponent 0.5; field_correlation 3 s }`: the instrument's noise as a prediction models
/// it, each part optional.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseDeclaration {
    /// The white part, rms per sample.
    pub white: Option<Spanned<Quantity>>,
    /// Where the 1/f part's density equals the white part's.
    pub pink_corner: Option<Spanned<Quantity>>,
    /// The field-dependent part's rms per sensor axis, at the field of the second value.
    pub field: Option<Spanned<([Quantity; 3], Quantity)>>,
    /// How the field-dependent part grows with the field: `rms ∝ |B|^exponent`.
    pub field_exponent: Option<Spanned<f64>>,
    /// The field-dependent part's correlation time.
    pub field_correlation: Option<Spanned<Quantity>>,
    /// The whole block.
    pub span: Span,
}

/// The axis a `turn` is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurnAxis {
    /// One of the sensor's own axes, as mounted so far.
    Sensor(SensorAxis),
    /// One of the coil system's axes.
    Coil(CoilAxis),
}

/// `turn 2.5 deg about X_m`: the sensor turned right-handedly by the angle about the axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Turn {
    /// The angle.
    pub angle: Spanned<Quantity>,
    /// The axis.
    pub about: Spanned<TurnAxis>,
}

/// `r` (coil → sensor) after `turns`, in the order written: about a sensor axis the sensor
/// turns about its own axis as mounted so far, about a coil axis its axes turn in coil
/// coordinates.
pub fn apply_turns(mut r: nalgebra::Matrix3<f64>, turns: &[Turn]) -> nalgebra::Matrix3<f64> {
    for turn in turns {
        let angle_rad = turn.angle.value.value.to_radians();
        let unit = nalgebra::Vector3::ith_axis;
        r = match turn.about.value {
            // The sensor's axes turn about its own axis: R' = Qᵀ R with Q about that axis
            // in sensor coordinates.
            TurnAxis::Sensor(a) => {
                nalgebra::Rotation3::from_axis_angle(&unit(a.index()), angle_rad)
                    .into_inner()
                    .transpose()
                    * r
            }
            // About a coil axis: the sensor's axes (the rows) turn in coil coordinates.
            TurnAxis::Coil(a) => {
                r * nalgebra::Rotation3::from_axis_angle(&unit(a.index()), angle_rad)
                    .into_inner()
                    .transpose()
            }
        };
    }
    r
}
