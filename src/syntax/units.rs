//! Units of measure and their physical dimensions.

use std::fmt;

/// The physical dimension of a quantity; a value of the wrong dimension is an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dimension {
    /// Magnetic flux density (nT, engineering nT).
    Field,
    /// Conversion factor, field per ADC count.
    Conversion,
    /// Temperature (°C, engineering °C).
    Temperature,
    /// Duration.
    Time,
    /// Frequency.
    Frequency,
    /// Plane angle.
    Angle,
    /// Electric potential.
    Voltage,
    /// Electric current.
    Current,
    /// A ratio of two like quantities (a relative error).
    Ratio,
}

impl Dimension {
    /// The symbol of the unit [`Unit::to_base`] converts to.
    pub fn base_symbol(self) -> &'static str {
        match self {
            Dimension::Field => "nT",
            Dimension::Conversion => "nT/count",
            Dimension::Temperature => "°C",
            Dimension::Time => "s",
            Dimension::Frequency => "Hz",
            Dimension::Angle => "deg",
            Dimension::Voltage => "V",
            Dimension::Current => "A",
            Dimension::Ratio => "1",
        }
    }

    /// The bare name of the dimension ("frequency").
    pub fn name(self) -> &'static str {
        match self {
            Dimension::Field => "magnetic field",
            Dimension::Conversion => "conversion factor",
            Dimension::Temperature => "temperature",
            Dimension::Time => "duration",
            Dimension::Frequency => "frequency",
            Dimension::Angle => "angle",
            Dimension::Voltage => "voltage",
            Dimension::Current => "current",
            Dimension::Ratio => "ratio",
        }
    }

    /// How the dimension is called in messages, with example units.
    pub fn describe(self) -> &'static str {
        match self {
            Dimension::Field => "a magnetic field (nT, µT, pT or enT)",
            Dimension::Conversion => "a conversion factor (nT/count)",
            Dimension::Temperature => "a temperature (°C, degC, K or e°C)",
            Dimension::Time => "a duration (ms, s, min or h)",
            Dimension::Frequency => "a frequency (Hz)",
            Dimension::Angle => "an angle (deg, °, arcmin or arcsec)",
            Dimension::Voltage => "a voltage (V)",
            Dimension::Current => "a current (A)",
            Dimension::Ratio => "a ratio (ppm or %)",
        }
    }
}

/// A unit the language knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    /// nT
    NanoTesla,
    /// µT (or μT, with the Greek letter), 1000 nT
    MicroTesla,
    /// pT, 0.001 nT
    PicoTesla,
    /// enT, engineering nanotesla (before the sensitivity is applied)
    EngNanoTesla,
    /// nT/count
    NanoTeslaPerCount,
    /// °C or degC
    Celsius,
    /// e°C, engineering degrees (uncalibrated thermistor)
    EngCelsius,
    /// K: a temperature 273.15 above its value in °C; a difference of temperatures is the same
    /// in K as in °C
    Kelvin,
    /// ms
    Millisecond,
    /// s
    Second,
    /// min
    Minute,
    /// h
    Hour,
    /// Hz
    Hertz,
    /// deg or °
    Degree,
    /// arcmin
    Arcminute,
    /// arcsec
    Arcsecond,
    /// V
    Volt,
    /// A
    Ampere,
    /// ppm, parts per million
    PartsPerMillion,
    /// %
    Percent,
}

impl Unit {
    /// The unit for the symbol the grammar accepted, if it is one.
    pub fn from_symbol(s: &str) -> Option<Unit> {
        Some(match s {
            "nT" => Unit::NanoTesla,
            "µT" | "μT" => Unit::MicroTesla,
            "pT" => Unit::PicoTesla,
            "enT" => Unit::EngNanoTesla,
            "nT/count" => Unit::NanoTeslaPerCount,
            "°C" | "degC" => Unit::Celsius,
            "e°C" => Unit::EngCelsius,
            "K" => Unit::Kelvin,
            "ms" => Unit::Millisecond,
            "s" => Unit::Second,
            "min" => Unit::Minute,
            "h" => Unit::Hour,
            "Hz" => Unit::Hertz,
            "deg" | "°" => Unit::Degree,
            "arcmin" => Unit::Arcminute,
            "arcsec" => Unit::Arcsecond,
            "V" => Unit::Volt,
            "A" => Unit::Ampere,
            "ppm" => Unit::PartsPerMillion,
            "%" => Unit::Percent,
            _ => return None,
        })
    }

    /// The dimension of the unit.
    pub fn dimension(self) -> Dimension {
        match self {
            Unit::NanoTesla | Unit::MicroTesla | Unit::PicoTesla | Unit::EngNanoTesla => {
                Dimension::Field
            }
            Unit::NanoTeslaPerCount => Dimension::Conversion,
            Unit::Celsius | Unit::EngCelsius | Unit::Kelvin => Dimension::Temperature,
            Unit::Millisecond | Unit::Second | Unit::Minute | Unit::Hour => Dimension::Time,
            Unit::Hertz => Dimension::Frequency,
            Unit::Degree | Unit::Arcminute | Unit::Arcsecond => Dimension::Angle,
            Unit::Volt => Dimension::Voltage,
            Unit::Ampere => Dimension::Current,
            Unit::PartsPerMillion | Unit::Percent => Dimension::Ratio,
        }
    }

    /// Factor to the base unit of the dimension (nT, °C, s, Hz, degree, V, A, a plain ratio);
    /// an absolute temperature in K also moves by [`Unit::offset_to_base`].
    pub fn to_base(self) -> f64 {
        match self {
            Unit::MicroTesla => 1e3,
            Unit::PicoTesla => 1e-3,
            Unit::Millisecond => 1e-3,
            Unit::Minute => 60.0,
            Unit::Hour => 3600.0,
            Unit::Arcminute => 1.0 / 60.0,
            Unit::Arcsecond => 1.0 / 3600.0,
            Unit::PartsPerMillion => 1e-6,
            Unit::Percent => 1e-2,
            _ => 1.0,
        }
    }
}

impl Unit {
    /// What is added, after [`Unit::to_base`], to an absolute value to give it in the base
    /// unit: −273.15 for K (0 K is −273.15 °C), 0 for every other unit and for differences.
    pub fn offset_to_base(self) -> f64 {
        match self {
            Unit::Kelvin => -273.15,
            _ => 0.0,
        }
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Unit::NanoTesla => "nT",
            Unit::MicroTesla => "µT",
            Unit::PicoTesla => "pT",
            Unit::EngNanoTesla => "enT",
            Unit::NanoTeslaPerCount => "nT/count",
            Unit::Celsius => "°C",
            Unit::EngCelsius => "e°C",
            Unit::Kelvin => "K",
            Unit::Millisecond => "ms",
            Unit::Second => "s",
            Unit::Minute => "min",
            Unit::Hour => "h",
            Unit::Hertz => "Hz",
            Unit::Degree => "deg",
            Unit::Arcminute => "arcmin",
            Unit::Arcsecond => "arcsec",
            Unit::Volt => "V",
            Unit::Ampere => "A",
            Unit::PartsPerMillion => "ppm",
            Unit::Percent => "%",
        })
    }
}

/// A checked quantity: a value in the base unit of its dimension, and the unit it was written
/// in (kept for messages and for engineering units). A temperature is absolute (a set point,
/// a reading: 300 K is 26.85 °C) unless the setting reads it as a difference (a 1σ, a band),
/// where 0.1 K is 0.1 °C.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantity {
    /// The value in the base unit (nT, °C, s, Hz, degree, V, A).
    pub value: f64,
    /// The unit as written.
    pub unit: Unit,
}
