//! The facility's declared errors as a plan holds them: the budget every step's systematic
//! part is propagated from, and what the report says of each (its value, its source, whether
//! it is assumed).

use serde::Serialize;

use crate::engine::facility::FacilityBudget;
use crate::syntax::{Campaign, Declared, Quantity, Spanned};

/// The campaign's `facility_uncertainty` block, planned.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FacilityPlan {
    /// The 1σ of each error, in base units (a ratio, degrees, °C).
    pub budget: FacilityBudget,
    /// Each declared error, in the block's order.
    pub declared: Vec<DeclaredError>,
}

/// One declared error of the facility.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeclaredError {
    /// Its keyword (`coil_constant`, `coil_orthogonality`, `alignment`, `thermometer`,
    /// `timing`).
    pub name: String,
    /// Its 1σ per axis (or pair) in base units, one value for a scalar.
    pub values: Vec<f64>,
    /// The unit of `values` (`1`, `deg`, `°C`).
    pub unit: String,
    /// Where it comes from, as the campaign says.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// Whether it is assumed (taken from a facility of its class) rather than stated.
    pub assumed: bool,
}

fn entry<T>(
    name: &str,
    declared: &Spanned<Declared<T>>,
    values: Vec<f64>,
    unit: &str,
) -> DeclaredError {
    DeclaredError {
        name: name.to_owned(),
        values,
        unit: unit.to_owned(),
        source: declared.value.source.as_ref().map(|s| s.value.clone()),
        assumed: declared.value.assumed,
    }
}

fn three(q: &[Quantity; 3]) -> [f64; 3] {
    [q[0].value, q[1].value, q[2].value]
}

impl FacilityPlan {
    /// The campaign's declaration, where it has one.
    pub fn of(campaign: &Campaign) -> Option<FacilityPlan> {
        let f = campaign.facility_uncertainty.as_ref()?;
        let mut budget = FacilityBudget::default();
        let mut declared = Vec::new();
        if let Some(d) = &f.coil_constant {
            budget.coil_constant = three(&d.value.value.value);
            declared.push(entry(
                "coil_constant",
                d,
                budget.coil_constant.to_vec(),
                "1",
            ));
        }
        if let Some(d) = &f.coil_orthogonality {
            budget.coil_orthogonality_deg = three(&d.value.value.value);
            let values = budget.coil_orthogonality_deg.to_vec();
            declared.push(entry("coil_orthogonality", d, values, "deg"));
        }
        if let Some(d) = &f.alignment {
            budget.alignment_deg = three(&d.value.value.value);
            declared.push(entry("alignment", d, budget.alignment_deg.to_vec(), "deg"));
        }
        if let Some(d) = &f.thermometer {
            budget.thermometer_c = d.value.value.value.value;
            declared.push(entry("thermometer", d, vec![budget.thermometer_c], "°C"));
        }
        if let Some(d) = &f.timing {
            budget.timing = d.value.value.value.value;
            declared.push(entry("timing", d, vec![budget.timing], "1"));
        }
        Some(FacilityPlan { budget, declared })
    }
}
