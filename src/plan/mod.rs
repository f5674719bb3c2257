//! A checked campaign lowered into a plan: a list of steps with every input resolved (the
//! file, `R_nom` from the position, the pairs, settle time, trend order, corner method, the
//! inputs of thermal fits) and their dependencies explicit. Nothing is read or computed.

pub mod document;
pub mod facility;
pub mod noise;
pub mod part;
pub mod predict;
pub mod setups;
pub mod timeline;
pub mod uncertainty;

use std::collections::BTreeMap;

use crate::engine::frequency::{CornerMethod, FrequencyOptions};
use crate::engine::{LinearOptions, OffsetOptions, OffsetPair};
use crate::syntax::{self, Campaign, Position, StepKind};

mod model;
pub use model::{
    DeclaredNoise, FILE_NAME_MAX_BYTES, FacilitySettings, FrequencySetup, InstrumentPlan,
    LONGEST_STEP_FILE_SUFFIX, Plan, PlannedKind, PlannedStep, SpiceFramePlan, StepView,
    parameter_output_name, setting_text, unsafe_file_name,
};

/// Lowers a campaign that checks without errors into its plan; the messages say what could
/// not be resolved (which `fluxcamp check` reports as errors first).
pub fn lower(campaign: &Campaign) -> Result<Plan, Vec<String>> {
    let mut problems = Vec::new();
    let header = campaign.header.as_ref();
    let positions = campaign.row_positions();
    let rotations: BTreeMap<i64, nalgebra::Matrix3<f64>> = campaign
        .positions
        .iter()
        .filter_map(|p| Some((p.name.value.parse::<i64>().ok()?, p.r_nom()?)))
        .collect();
    let defaults = campaign.linear_defaults.as_ref();
    let mut steps = Vec::new();
    for step in &campaign.steps {
        let id = step.name.value.clone();
        // A thermal fit's part is its inputs' (below).
        let resolved = match &step.kind {
            StepKind::Thermal(_) => Ok(part::StepPart::default()),
            _ => part::resolve(campaign, &step.part),
        };
        let part = match resolved {
            Ok(p) => p,
            Err(why) => {
                problems.push(format!("step {id}: {why}"));
                continue;
            }
        };
        // A second sensor sits on the positions' mounting turned by its own.
        let mounted = |r: nalgebra::Matrix3<f64>| part.mounting * r;
        let kind = match &step.kind {
            StepKind::Linear(own) => {
                let s = own.merged(defaults);
                let files: Vec<String> =
                    step.kind.files().iter().map(|f| f.value.clone()).collect();
                let Some(file) = files.first().cloned() else {
                    problems.push(format!("step {id}: no file"));
                    continue;
                };
                let position = s
                    .position
                    .as_ref()
                    .map(|p| p.value.clone())
                    .or_else(|| positions.get(file.as_str()).cloned());
                let Some(r_nom) = position
                    .as_deref()
                    .and_then(|p| campaign.position(p))
                    .and_then(Position::r_nom)
                else {
                    problems.push(format!(
                        "step {id}: the position of {file} is unknown or not a rotation"
                    ));
                    continue;
                };
                let mut options = LinearOptions::default();
                if let Some(order) = &s.trend_order {
                    options.trend_order = order.value.max(0) as usize;
                }
                if let Some(settle) = &s.settle {
                    options.settle_s = settle.value.value;
                }
                PlannedKind::Linear {
                    files,
                    position: position.unwrap_or_default(),
                    r_nom: mounted(r_nom),
                    options,
                    facility: FacilitySettings {
                        field_source: s.field_source.as_ref().map(|f| f.value.clone()),
                        coil_correction: s.coil_correction.as_ref().map(|c| c.value),
                        earthfield: s.earthfield.clone().map(|e| e.map(|e| e.value)),
                    },
                }
            }
            StepKind::Offset(s) => {
                let Some(file) = s.file.as_ref().map(|f| f.value.clone()) else {
                    problems.push(format!("step {id}: no file"));
                    continue;
                };
                let mut pairs: [Option<OffsetPair>; 3] = [None; 3];
                for p in &s.pairs {
                    if let (Ok(normal), Ok(turned)) =
                        (p.normal.value.parse(), p.turned.value.parse())
                    {
                        pairs[p.axis.value.index()] = Some(OffsetPair { normal, turned });
                    }
                }
                let [Some(x), Some(y), Some(z)] = pairs else {
                    problems.push(format!(
                        "step {id}: needs a numbered normal/turned pair for x, y and z"
                    ));
                    continue;
                };
                PlannedKind::Offset {
                    file,
                    pairs: [x, y, z],
                    rotations: rotations.iter().map(|(k, r)| (*k, mounted(*r))).collect(),
                    options: OffsetOptions {
                        settle_s: s
                            .settle
                            .as_ref()
                            .map_or(OffsetOptions::default().settle_s, |q| q.value.value),
                    },
                }
            }
            StepKind::Frequency(s) => {
                let Some(file) = s.file.as_ref().map(|f| f.value.clone()) else {
                    problems.push(format!("step {id}: no file"));
                    continue;
                };
                let corner = match s.corner.as_ref().map(|c| c.value) {
                    Some(syntax::CornerMethod::Fit) => CornerMethod::Fit,
                    _ => CornerMethod::Crossing,
                };
                let nominal_rate_hz = part.sample_rate_hz;
                let program_axis = campaign
                    .program_of_file(&file)
                    .and_then(|p| p.axis.as_ref().map(|a| a.value));
                let elevation_azimuth_deg = match (&s.elevation, &s.azimuth) {
                    (Some(e), Some(a)) => Some((e.value.value, a.value.value)),
                    _ => None,
                };
                let coil_to_sensor = match elevation_azimuth_deg {
                    Some((e, a)) => Some(setups::box_rotation(e, a)),
                    None => positions
                        .get(file.as_str())
                        .and_then(|p| campaign.position(p))
                        .and_then(Position::r_nom),
                }
                .map(mounted);
                PlannedKind::Frequency {
                    file,
                    options: FrequencyOptions {
                        nominal_rate_hz,
                        corner,
                        settle_s: s
                            .settle
                            .as_ref()
                            .map_or(FrequencyOptions::default().settle_s, |q| q.value.value),
                        rate_mean: s
                            .rate_mean
                            .as_ref()
                            .map_or_else(Default::default, |r| r.value),
                        normalisation: s
                            .normalise
                            .as_ref()
                            .map_or_else(Default::default, |n| n.value),
                        min_snr: s
                            .snr
                            .as_ref()
                            .map_or(FrequencyOptions::default().min_snr, |r| r.value),
                        ..FrequencyOptions::default()
                    },
                    setup: FrequencySetup {
                        field_axis: s.field.as_ref().map(|f| f.value).or(program_axis),
                        coil_to_sensor,
                        elevation_azimuth_deg,
                    },
                }
            }
            StepKind::Thermal(t) => PlannedKind::Thermal {
                kind: t.kind.value,
                inputs: t.inputs.iter().map(|i| i.value.clone()).collect(),
                order: t.order.as_ref().map_or(1, |o| o.value.max(0) as usize),
                against: part::Housekeeping::of_thermal(campaign, t),
            },
        };
        steps.push(PlannedStep {
            id,
            section: step.section.as_ref().map(|s| s.value.clone()),
            parameter_file: step.parameter_file.as_ref().map(|s| s.value.clone()),
            text: step.text.iter().map(|t| t.value.clone()).collect(),
            reported: step.reported.clone(),
            part,
            kind,
        });
    }
    // A name that becomes a path stays a single file name inside the output folder, whatever
    // reached the planner.
    for step in &campaign.steps {
        if let Some(p) = &step.parameter_file
            && let Some(why) = unsafe_file_name(&p.value)
        {
            problems.push(format!(
                "step {}: parameter file `{}` is not a single file name: {why}",
                step.name.value, p.value
            ));
        }
    }
    // Thermal fits after every step they use, each of the sensor and range of its inputs
    // (which `check` holds to one).
    steps.sort_by_key(|s| matches!(s.kind, PlannedKind::Thermal { .. }));
    let parts: BTreeMap<String, part::StepPart> = steps
        .iter()
        .filter(|s| s.file().is_some())
        .map(|s| (s.id.clone(), s.part.clone()))
        .collect();
    // Each input of a fit against a housekeeping channel reads that channel too.
    let against: Vec<(Vec<String>, part::Housekeeping)> = steps
        .iter()
        .filter_map(|s| match &s.kind {
            PlannedKind::Thermal {
                inputs,
                against: Some(h),
                ..
            } => Some((inputs.clone(), h.clone())),
            _ => None,
        })
        .collect();
    for (inputs, h) in &against {
        for step in steps.iter_mut().filter(|s| inputs.contains(&s.id)) {
            if !step.part.housekeeping.contains(h) {
                step.part.housekeeping.push(h.clone());
            }
        }
    }
    for step in &mut steps {
        if let Some(first) = step.depends_on().iter().find_map(|i| parts.get(i)) {
            // What it fits is of that sensor and range (its noise and truth too).
            step.part = part::StepPart {
                sensor: first.sensor.clone(),
                range: first.range.clone(),
                reading: crate::data::Reading {
                    sensor: first.reading.sensor.clone(),
                    range: first.reading.range.clone(),
                    ..Default::default()
                },
                mounting: first.mounting,
                ..part::StepPart::default()
            };
        }
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    Ok(Plan {
        name: header.map(|h| h.title.value.clone()).unwrap_or_default(),
        document: header
            .and_then(|h| h.document.as_ref())
            .map(|d| d.id.value.clone()),
        twin: header
            .and_then(|h| h.source.twin.as_ref())
            .map(|t| t.value.clone()),
        data: header
            .and_then(|h| h.source.data.as_ref())
            .map(|t| t.value.clone()),
        instrument: InstrumentPlan::of(campaign),
        facility: facility::FacilityPlan::of(campaign),
        recordings: setups::recordings(campaign),
        report: document::Document::of(campaign),
        steps,
    })
}
