//! Which part of the instrument a measurement step calibrates, its sensor, field range and
//! mode, and what that means for reading its file: the sensor's columns and conversion, the
//! mode's rate, and the sensor's mounting on the positions' frame.

use crate::data::{Reading, SensorColumns};
use crate::syntax::{Campaign, ChannelRole, InstrumentPart};
use nalgebra::Matrix3;

/// The part of the instrument one step calibrates, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct StepPart {
    /// The sensor's name, where the instrument declares sensors.
    pub sensor: Option<String>,
    /// The field range's name, where the instrument declares ranges.
    pub range: Option<String>,
    /// The recording mode's name, where the step names one.
    pub mode: Option<String>,
    /// The channel its sensor's temperature is read from, where the sensor names its own
    /// (the instrument's `sensor` channel otherwise).
    pub temperature_channel: Option<String>,
    /// The nominal sample rate the step's data are held to \[Hz\]: its mode's, or the
    /// instrument's.
    pub sample_rate_hz: Option<f64>,
    /// How its file is read: the sensor's columns and conversion.
    pub reading: Reading,
    /// The rotation from the positions' sensor frame to this sensor's (the identity for the
    /// first sensor): this sensor's `R_nom` in a position is this times the position's.
    pub mounting: Matrix3<f64>,
    /// The housekeeping channels the thermal fits over this step are against: its results
    /// carry each one's mean over the file.
    pub housekeeping: Vec<Housekeeping>,
}

/// A housekeeping channel a thermal fit is against (the electronics temperature), and the
/// column of the files that holds it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Housekeeping {
    /// The channel's name in the campaign (`T_ELEC`).
    pub channel: String,
    /// Its column in the files (`t_elec`).
    pub column: String,
    /// The 1σ of its readings \[°C\], where the channel declares one: a thermal fit against
    /// it takes this in place of the facility's thermometer.
    pub thermometer_c: Option<f64>,
}

impl Housekeeping {
    /// The housekeeping channel thermal step `t` of `campaign` is against, where it names one
    /// of a column of its own (a sensor's temperature channel is the step's own temperature).
    pub fn of_thermal(campaign: &Campaign, t: &crate::syntax::ThermalSettings) -> Option<Self> {
        let name = &t.temperature_channel.as_ref()?.value;
        let instrument = campaign.instrument.as_ref()?;
        let channel = instrument.channel(name)?;
        if channel.role.value != ChannelRole::Housekeeping
            || instrument.reads_sensor_temperature(name)
        {
            return None;
        }
        Some(Housekeeping {
            channel: name.clone(),
            column: channel.column.as_ref()?.value.clone(),
            thermometer_c: channel.thermometer.as_ref().map(|q| q.value.value),
        })
    }
}

impl Default for StepPart {
    fn default() -> Self {
        StepPart {
            sensor: None,
            range: None,
            mode: None,
            temperature_channel: None,
            sample_rate_hz: None,
            reading: Reading::default(),
            mounting: Matrix3::identity(),
            housekeeping: Vec::new(),
        }
    }
}

impl StepPart {
    /// The sensor and range as one label, `outboard/R2`, for the groups of results and
    /// calibration files; `None` for an instrument that declares neither.
    pub fn label(&self) -> Option<String> {
        part_label(self.sensor.as_deref(), self.range.as_deref())
    }
}

/// A sensor and a range as one label, `outboard/R2` (or either alone).
pub fn part_label(sensor: Option<&str>, range: Option<&str>) -> Option<String> {
    match (sensor, range) {
        (None, None) => None,
        (Some(s), None) => Some(s.to_owned()),
        (None, Some(r)) => Some(r.to_owned()),
        (Some(s), Some(r)) => Some(format!("{s}/{r}")),
    }
}

/// The part a step with `part` calibrates in `campaign`, or why it has none (which `check`
/// reports first).
pub fn resolve(campaign: &Campaign, part: &InstrumentPart) -> Result<StepPart, String> {
    let instrument_rate_hz = campaign
        .instrument
        .as_ref()
        .and_then(|i| i.sample_rate.as_ref())
        .map(|q| q.value.value);
    let Some(instrument) = campaign.instrument.as_ref() else {
        return match (&part.sensor, &part.range, &part.mode) {
            (None, None, None) => Ok(StepPart::default()),
            _ => Err("it names a part of an instrument the campaign does not declare".into()),
        };
    };
    let found = instrument.resolve(part);
    let sensor = declared_or_none(
        found.sensor,
        instrument.sensors.is_empty() && part.sensor.is_none(),
        "sensor",
    )?;
    let range = declared_or_none(
        found.range,
        instrument.ranges.is_empty() && part.range.is_none(),
        "range",
    )?;
    let mode = match (found.mode, &part.mode) {
        (Some(m), _) => Some(m),
        (None, None) => None,
        (None, Some(m)) => return Err(format!("the instrument declares no mode `{}`", m.value)),
    };
    let columns = match sensor {
        Some((index, s)) => {
            let temperature = match &s.temperature {
                Some(channel) => {
                    let declared = instrument.channel(&channel.value).ok_or_else(|| {
                        format!("the instrument declares no channel `{}`", channel.value)
                    })?;
                    match (&declared.column, declared.role.value) {
                        (Some(column), _) => Some(column.value.clone()),
                        (None, ChannelRole::Sensor) => None,
                        (None, _) => {
                            return Err(format!(
                                "channel `{}` names no column of the files",
                                channel.value
                            ));
                        }
                    }
                }
                None => None,
            };
            let raw = s.columns.as_ref().map(|c| c.value.clone().map(|n| n.value));
            match (raw, temperature) {
                (None, None) if index == 0 => None,
                (None, _) if index > 0 => {
                    return Err(format!(
                        "sensor `{}` names no columns; the format's own are the first sensor's",
                        s.name.value
                    ));
                }
                (raw, temperature) => {
                    let plain = SensorColumns::default();
                    Some(SensorColumns {
                        raw: raw.unwrap_or(plain.raw),
                        temperature: temperature.unwrap_or(plain.temperature),
                    })
                }
            }
        }
        None => None,
    };
    let conversion = range
        .and_then(|r| r.conversion.as_ref())
        .or_else(|| sensor.and_then(|(_, s)| s.conversion.as_ref()))
        .map(|c| c.value.map(|q| q.value));
    Ok(StepPart {
        sensor: sensor.map(|(_, s)| s.name.value.clone()),
        range: range.map(|r| r.name.value.clone()),
        mode: mode.map(|m| m.name.value.clone()),
        temperature_channel: sensor
            .and_then(|(_, s)| s.temperature.as_ref().map(|t| t.value.clone())),
        sample_rate_hz: mode
            .map(|m| m.sample_rate.value.value)
            .or(instrument_rate_hz),
        reading: Reading {
            sensor: sensor.map(|(index, s)| (index, s.name.value.clone())),
            range: range.map(|r| r.name.value.clone()),
            columns,
            conversion_nt_per_count: conversion,
            mode_rate_hz: mode.map(|m| m.sample_rate.value.value),
            housekeeping: None,
        },
        housekeeping: Vec::new(),
        mounting: sensor.map_or_else(Matrix3::identity, |(_, s)| s.mounting()),
    })
}

/// The part `found`, or none where the instrument declares none and the step names none
/// (`unnamed`); otherwise the step names an undeclared one, or none of several.
fn declared_or_none<T>(found: Option<T>, unnamed: bool, what: &str) -> Result<Option<T>, String> {
    match found {
        Some(f) => Ok(Some(f)),
        None if unnamed => Ok(None),
        None => Err(format!(
            "its {what} is not one the instrument declares, or it names none of several"
        )),
    }
}
