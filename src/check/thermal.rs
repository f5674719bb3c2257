//! Rules on what a thermal fit mixes: inputs that measure different quantities under one name.

use crate::diagnostic::Diagnostic;
use crate::engine::frame::AxisMapping;
use crate::syntax::{Campaign, StepKind, ThermalKind};

/// `camp::thermal::mixed_positions`: a thermal linear fit whose inputs were measured in mounting
/// positions of different axis mappings. `B^or` carries the coil residual field seen through each
/// position's `R_nom` (and ρ differs between mountings), so its polynomial would mix quantities
/// that differ by more than their temperature dependence. A warning: σ and ξ are the sensor's
/// own in every position, and a campaign may accept the mix on purpose (MASCOT's 8.1.1 does).
pub fn mixed_positions(c: &Campaign, diags: &mut Vec<Diagnostic>) {
    let rows = c.row_positions();
    let defaults = c.linear_defaults.as_ref();
    for step in &c.steps {
        let StepKind::Thermal(t) = &step.kind else {
            continue;
        };
        if t.kind.value != ThermalKind::Linear {
            continue;
        }
        // Each input's position and its mapping, where both resolve (other rules report the rest).
        type Inputs<'a> = Vec<(&'a crate::syntax::Spanned<String>, String)>;
        let mut by_mapping: Vec<(AxisMapping, Inputs)> = Vec::new();
        for input in &t.inputs {
            let Some(StepKind::Linear(own)) = c
                .steps
                .iter()
                .find(|s| s.name.value == input.value)
                .map(|s| &s.kind)
            else {
                continue;
            };
            let settings = own.merged(defaults);
            let position = settings
                .position
                .as_ref()
                .map(|p| p.value.clone())
                .or_else(|| {
                    settings
                        .file
                        .as_ref()
                        .and_then(|f| rows.get(f.value.as_str()).cloned())
                });
            let Some(position) = position else {
                continue;
            };
            let Some(mapping) = c.position(&position).and_then(|p| p.mapping()) else {
                continue;
            };
            match by_mapping.iter_mut().find(|(m, _)| *m == mapping) {
                Some((_, inputs)) => inputs.push((input, position)),
                None => by_mapping.push((mapping, vec![(input, position)])),
            }
        }
        if by_mapping.len() < 2 {
            continue;
        }
        // The mapping most inputs share is the fit's; the others are labelled.
        let Some((main_key, main)) = by_mapping.iter().max_by_key(|(_, inputs)| inputs.len())
        else {
            continue;
        };
        let main_positions: Vec<String> = {
            let mut p: Vec<String> = main.iter().map(|(_, p)| p.clone()).collect();
            p.sort();
            p.dedup();
            p
        };
        let mut d = Diagnostic::warning(
            "camp::thermal::mixed_positions",
            format!(
                "the thermal fit `{}` mixes inputs measured in differently mapped positions",
                step.name.value
            ),
        );
        for (key, inputs) in &by_mapping {
            if key == main_key {
                continue;
            }
            for (input, position) in inputs {
                d = d.label(
                    input.span,
                    format!(
                        "measured in position {position}, mapped otherwise than {} ({} of {} inputs)",
                        main_positions.join(", "),
                        main.len(),
                        t.inputs.len()
                    ),
                );
            }
        }
        diags.push(d.help(
            "B^or holds the coil's residual field as each position's R_nom turns it, so its \
             polynomial mixes two quantities; fit the inputs of one mapping, or keep the mix \
             on purpose and say why in a comment",
        ));
    }
}
