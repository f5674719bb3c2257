//! The closing chapters: the mathematics of the calibration in brief, and the nomenclature,
//! which names the campaign's own conversion and temperature channels.

use crate::plan::Plan;

/// Section 9 of the report in brief, with the estimators spelled out in docs/mathematics.md.
pub(super) const MATHEMATICS: &str = "The coil system applies the field `B^FLD` in coil coordinates. \
The sensor, mounted in a position with nominal rotation `R_nom` (from the position's axis \
mapping), sees `B^c = R_nom B^FLD`, and its raw output `B^r` [enT] follows the linear model\n\n\
```text\nB^c = Φ (B^r − B^or(t)),    Φ = R_nom ρ ω σ,    B^or = B^off + B^res\n```\n\n\
with `σ` the diagonal sensitivity, `ω = (Qᵀ)⁻¹` the orthogonalisation built from the angles \
`ξ_xy, ξ_xz, ξ_yz` between the sensor's axes, and `ρ` the remaining rotation (angles \
`λ, μ, ν` about x, y, z). One least-squares fit over the settled samples of every field \
block gives `Φ` and a polynomial `B^or(t)` in time; `Φ` is decomposed as \
`Ψ = (Φᵀ)⁻¹`, `σ_i = 1/|Ψ_i|`, `Φ̂ = Φ σ⁻¹`, `Φ̃ = ω σ`, `ρ = R_nom⁻¹ Φ̂ ω⁻¹`.\n\n\
Offsets follow from positions turned by 180° about an axis: \
`B^off = (B^r_0° + B^r_180°)/2` and `B^res = (B^r_0° − B^r_180°)/2` for the two axes the turn \
reverses. The frequency response is the amplitude of a sinusoid fitted to each applied \
frequency, with the instrument's true sampling frequency `f_s` fitted with it; `f_3dB` is \
where the response falls to `1/√2` of its low-frequency value. Every thermal model is a \
polynomial in the sensor temperature, `p(T) = Σ_k p_k T^k`, fitted to the steps' results.\n\n\
Beyond the printed report, fluxcamp states the uncertainty of `Φ` from the fit residuals and \
of every polynomial coefficient from the steps' scatter. The estimators, and where fluxcamp \
departs from the printed formulas (the report's `Q₁₃`, its \"standard deviation\" of an \
offset, its corner frequencies), are given in `docs/mathematics.md` and \
`docs/frequency-response.md`.\n";

/// Section 10 of the report, for the symbols every report uses; [`nomenclature`] adds the
/// campaign's own.
const NOMENCLATURE: &[(&str, &str)] = &[
    (
        "`B^FLD`",
        "Field applied by the coil system, coil coordinates [nT]",
    ),
    (
        "`B^c`",
        "Calibration field in nominal sensor coordinates, `R_nom B^FLD` [nT]",
    ),
    ("`B^r`", "Magnetic field raw data [enT]"),
    ("`B^off`", "Offset of the magnetometer [enT]"),
    ("`B^res`", "Residual field of the coil system [enT]"),
    (
        "`B^or`",
        "`B^off + B^res`, offset plus residual field at the centre of the coil system [enT]",
    ),
    (
        "`B^r_0°`, `B^r_180°`",
        "Raw data measured in the normal and the turned position [enT]",
    ),
    ("`Φ`", "`R_nom ρ ω σ`, calibration transfer matrix"),
    ("`Φ̃`", "`ω σ`, transfer matrix without rotation"),
    ("`Φ̂`", "`Φ σ⁻¹`, reduced transfer matrix"),
    ("`Ψ`", "`(Φᵀ)⁻¹`, auxiliary transfer matrix"),
    ("`Q`", "Base vector orthogonalisation matrix"),
    ("`ω`", "`(Qᵀ)⁻¹`, field components orthogonalisation matrix"),
    (
        "`R_nom`",
        "Nominal rotation matrix of sensor vs. coil system, from the position's axis mapping",
    ),
    ("`ρ`", "Actual rotation matrix"),
    ("`σ`", "Sensitivity matrix (diagonal)"),
    ("`ξ_ij`", "Angle between sensor axes i and j"),
    (
        "`λ, μ, ν`",
        "Rotation angles about x, y, z with respect to the coil system",
    ),
    (
        "`σ_k,i`, `ξ_k,ij`, `B_k`",
        "Coefficient of order k of a polynomial in temperature",
    ),
    ("`f_s`", "The instrument's true sampling frequency [Hz]"),
    (
        "`f_3dB`",
        "Frequency where the response falls to 1/√2 of its low-frequency value [Hz]",
    ),
    ("CCR", "One recorded measurement (the facility's data file)"),
    (".MAG", "The field program that produced a measurement"),
    ("CoC, DUT", "Centre of the coil system; device under test"),
];

/// The nomenclature entries of the Magnetsrode reports' own words.
const MAGNETSRODE_WORDS: &[&str] = &["CCR", ".MAG", "CoC, DUT"];

/// The nomenclature of `plan`'s report: the common symbols, with the campaign's conversion
/// after `B^r_0°` and its temperature channels after `f_3dB`, where the report has them.
pub(super) fn nomenclature(plan: &Plan) -> Vec<(String, String)> {
    let instrument = &plan.instrument;
    let conversion = if instrument.conversion_declared {
        format!(
            "Engineering nanotesla: ADC counts × the nominal {:?} nT/count",
            instrument.conversion_nt_per_count
        )
    } else {
        "Engineering nanotesla: ADC counts read as 1.0 nT/count (the campaign declares no conversion)"
            .to_string()
    };
    let channels = match (&instrument.sensor_channel, &instrument.coil_channel) {
        (Some(s), Some(c)) => Some((
            format!("{s}, {c}"),
            "Sensor and coil system temperature channels [°C]",
        )),
        (Some(s), None) => Some((s.clone(), "Sensor temperature channel [°C]")),
        (None, Some(c)) => Some((c.clone(), "Coil system temperature channel [°C]")),
        (None, None) => None,
    };
    // The facility's own words, only where the report speaks them.
    let magnetsrode = plan.report.wording == crate::syntax::Wording::Magnetsrode;
    let mut out = Vec::new();
    for (item, meaning) in NOMENCLATURE {
        if !magnetsrode && MAGNETSRODE_WORDS.contains(item) {
            continue;
        }
        out.push((item.to_string(), meaning.to_string()));
        if item.starts_with("`B^r_0°`") {
            out.push(("enT".to_string(), conversion.clone()));
        }
        if *item == "`f_3dB`"
            && let Some((names, meaning)) = &channels
        {
            out.push((names.clone(), meaning.to_string()));
        }
    }
    out
}
