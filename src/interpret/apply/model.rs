//! The model a calibration file gives one sample, ready to evaluate: a step's `Φ` and offset
//! trend, or the combined calibration's σ, ξ and B_off with the changes its 1σ is built from.
//!
//! The combined calibration's terms depend on the sample's temperature only; they are built
//! once per temperature ([`TemperatureTerms`]) and reused while the temperature stays (a
//! housekeeping channel changes far more slowly than the field is sampled). Each term is the
//! matrix and offset the per-sample formula multiplies by, computed with the same operations
//! in the same order, so every sample has the bits it had when each was computed alone.

use nalgebra::{Matrix3, Vector3};

use super::calibrated::ApplyError;
use crate::engine::{Misalignment, Samples};
use crate::results::OffsetTrend;
use crate::results::instrument::{InstrumentCalibration, Polynomials};
use crate::results::polynomials::polynomial_at;

/// One calibrated sample, every column `apply` can write.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CalibratedSample {
    /// `t` \[s\], as in the file.
    pub t_s: f64,
    /// The calibrated field \[nT\].
    pub field_nt: [f64; 3],
    /// `R_nom B^FLD` \[nT\]: the applied field in the same axes, for comparison.
    pub applied_nt: [f64; 3],
    /// The sample's sensor temperature \[°C\].
    pub sensor_temperature_c: f64,
    /// The field's predicted 1σ, all parts \[nT\] (the combined calibration; NaN otherwise).
    pub field_std_nt: [f64; 3],
    /// The facility's part of that 1σ \[nT\] (NaN without one).
    pub field_std_facility_nt: [f64; 3],
}

/// What a calibration file computes for each sample.
pub(super) enum Model<'c> {
    /// A step's `B^c = Φ (B^r − B^or(t))`.
    Linear {
        phi: Matrix3<f64>,
        r_nom: Matrix3<f64>,
        trend: &'c OffsetTrend,
    },
    /// The combined calibration at each sample's temperature.
    Instrument(Box<InstrumentModel<'c>>),
}

/// The combined calibration, with what does not depend on the temperature computed once.
pub(super) struct InstrumentModel<'c> {
    calibration: &'c InstrumentCalibration,
    /// `R_nom ρ₀`.
    mounting: Matrix3<f64>,
    r_nom: Matrix3<f64>,
    /// The rotation's 1σ as a small turn about each axis \[rad\].
    rotation_std_rad: [f64; 3],
    /// Each facility error: the mounting it moves ρ₀ to, and its changes of σ, ξ and B_off
    /// on each axis (their coefficients).
    facility: Vec<(Matrix3<f64>, FacilityChanges<'c>)>,
    model_error_nt: Vector3<f64>,
    /// The temperatures the calibration holds over \[°C\].
    pub(super) validity_c: [f64; 2],
}

/// A facility error's changes of σ, ξ and B_off on each axis: polynomial coefficients
/// (ascending), where the file gives them.
type FacilityChanges<'c> = [[Option<&'c [f64]>; 3]; 3];

/// The field of a sample at one set of the model's terms: `matrix (B^r − offset)`.
#[derive(Debug, Clone, Copy)]
struct Term {
    matrix: Matrix3<f64>,
    offset_ent: Vector3<f64>,
}

impl Term {
    #[inline]
    fn field(&self, raw_ent: &Vector3<f64>) -> Vector3<f64> {
        self.matrix * (raw_ent - self.offset_ent)
    }
}

/// The combined calibration's terms at one temperature: the value, each 1σ change of σ, ξ
/// and B_off on each axis (σ, ξ, B_off for x, then y, then z), and each facility error's.
pub(super) struct TemperatureTerms {
    temperature_bits: u64,
    value: Term,
    changes: [Term; 9],
    facility: Vec<Term>,
}

impl<'c> InstrumentModel<'c> {
    /// The model of `calibration`.
    pub(super) fn new(calibration: &'c InstrumentCalibration) -> Self {
        let matrix = crate::results::matrix3;
        let rotation = &calibration.rotation;
        let r_nom = matrix(&rotation.r_nom);
        let rho = matrix(&rotation.rho);
        let names: std::collections::BTreeSet<&String> = calibration
            .sensitivity
            .systematic_names()
            .chain(calibration.misalignment_deg.systematic_names())
            .chain(calibration.offset_ent.systematic_names())
            .chain(rotation.systematic_components.keys())
            .collect();
        let facility = names
            .into_iter()
            .map(|name| {
                let change = rotation
                    .systematic_components
                    .get(name)
                    .map_or(Matrix3::zeros(), matrix);
                let of = |p: &'c Polynomials| [0, 1, 2].map(|a| p.systematic_coefficients(name, a));
                let changes = [
                    of(&calibration.sensitivity),
                    of(&calibration.misalignment_deg),
                    of(&calibration.offset_ent),
                ];
                (r_nom * (rho + change), changes)
            })
            .collect();
        InstrumentModel {
            calibration,
            mounting: r_nom * rho,
            r_nom,
            rotation_std_rad: rotation
                .rotation_angles_std_deg
                .map_or([0.0; 3], |s| s.map(f64::to_radians)),
            facility,
            model_error_nt: Vector3::from(calibration.model_error_nt),
            validity_c: calibration.validity.sensor_temperature_range_c,
        }
    }

    /// The terms at `t_c`, from `cache` where it holds that temperature.
    fn terms<'t>(
        &self,
        t_c: f64,
        cache: &'t mut Option<TemperatureTerms>,
    ) -> Result<&'t TemperatureTerms, ApplyError> {
        if cache
            .as_ref()
            .is_none_or(|c| c.temperature_bits != t_c.to_bits())
        {
            *cache = Some(self.build_terms(t_c)?);
        }
        Ok(cache.as_ref().expect("filled above"))
    }

    fn build_terms(&self, t_c: f64) -> Result<TemperatureTerms, ApplyError> {
        let c = self.calibration;
        let (sigma, xi, offset) = (&c.sensitivity, &c.misalignment_deg, &c.offset_ent);
        let at = AtTemperature::new(c, t_c)?;
        let mounting = &self.mounting;
        let value = at.term(mounting, [[0.0; 3]; 3])?;
        let mut changes = [value; 9];
        for a in 0..3 {
            let mut d = [0.0; 3];
            d[a] = sigma.std_without_systematic(a, t_c);
            changes[3 * a] = at.term(mounting, [d, [0.0; 3], [0.0; 3]])?;
            d[a] = xi.std_without_systematic(a, t_c);
            changes[3 * a + 1] = at.term(mounting, [[0.0; 3], d, [0.0; 3]])?;
            d[a] = offset.std_without_systematic(a, t_c);
            changes[3 * a + 2] = at.term(mounting, [[0.0; 3], [0.0; 3], d])?;
        }
        let facility = self
            .facility
            .iter()
            .map(|(moved, [dsigma, dxi, doff])| {
                let change = |p: &[Option<&[f64]>; 3]| p.map(|c| polynomial_at(c, t_c));
                at.term(moved, [change(dsigma), change(dxi), change(doff)])
            })
            .collect::<Result<_, _>>()?;
        Ok(TemperatureTerms {
            temperature_bits: t_c.to_bits(),
            value,
            changes,
            facility,
        })
    }

    /// Sample `i` of `samples`: `B = R_nom ρ₀ ω(ξ(T)) σ(T) (B^r − B_off(T))` with its 1σ from
    /// the uncertainty of σ, ξ, B_off (the fits' and one run's scatter about them), of ρ₀'s
    /// angles, the linear model's error, and the facility's errors: each of those moves σ, ξ,
    /// B_off and ρ₀ together by the file's signed components, so its part of the field is
    /// taken as one change, not as four independent ones.
    #[inline]
    fn sample(
        &self,
        samples: &Samples,
        i: usize,
        cache: &mut Option<TemperatureTerms>,
    ) -> Result<CalibratedSample, ApplyError> {
        let t_c = samples.t_sensor_c[i];
        let terms = self.terms(t_c, cache)?;
        let raw = samples.raw_ent[i];
        let b = terms.value.field(&raw);
        // The field moves linearly with each parameter over its 1σ: one step of 1σ each.
        let mut variance = Vector3::zeros();
        for a in 0..3 {
            for change in &terms.changes[3 * a..3 * a + 3] {
                variance += (change.field(&raw) - b).map(|x| x * x);
            }
            // A turn by δ about axis a moves the other two components by δ times the field.
            let turn = Vector3::from_fn(|k, _| {
                if k == a {
                    self.rotation_std_rad[a]
                } else {
                    0.0
                }
            });
            variance += turn.cross(&b).map(|x| x * x);
        }
        let mut facility = Vector3::zeros();
        for change in &terms.facility {
            facility += (change.field(&raw) - b).map(|x| x * x);
        }
        variance += facility;
        variance += self.model_error_nt.map(|x| x * x);
        let applied = self.r_nom * samples.field_nt[i];
        Ok(CalibratedSample {
            t_s: samples.t_s[i],
            field_nt: [b.x, b.y, b.z],
            applied_nt: [applied.x, applied.y, applied.z],
            sensor_temperature_c: t_c,
            field_std_nt: [variance.x.sqrt(), variance.y.sqrt(), variance.z.sqrt()],
            field_std_facility_nt: [facility.x.sqrt(), facility.y.sqrt(), facility.z.sqrt()],
        })
    }
}

/// The polynomials' values at one temperature, and the orthogonalisation of the angles
/// there: what every term at that temperature starts from.
struct AtTemperature {
    t_c: f64,
    sigma: [f64; 3],
    xi_deg: [f64; 3],
    offset_ent: [f64; 3],
    /// ω of the angles unchanged (each `+ 0.0`, as a term without a change of ξ has them).
    omega: Matrix3<f64>,
}

impl AtTemperature {
    fn new(calibration: &InstrumentCalibration, t_c: f64) -> Result<Self, ApplyError> {
        let at = |p: &Polynomials| [0, 1, 2].map(|a| p.value(a, t_c));
        let xi_deg = at(&calibration.misalignment_deg);
        Ok(AtTemperature {
            t_c,
            sigma: at(&calibration.sensitivity),
            xi_deg,
            offset_ent: at(&calibration.offset_ent),
            omega: omega_of(xi_deg, [0.0; 3], t_c)?,
        })
    }

    /// The term with σ, ξ and B_off each moved by its row of `change` (zeros for the value):
    /// `mounting ω(ξ) σ` and `B_off`.
    fn term(&self, mounting: &Matrix3<f64>, change: [[f64; 3]; 3]) -> Result<Term, ApplyError> {
        let [dsigma, dxi, doff] = change;
        let s = Vector3::from_fn(|a, _| self.sigma[a] + dsigma[a]);
        let offset_ent = Vector3::from_fn(|a, _| self.offset_ent[a] + doff[a]);
        // The same angles give the same ω: only a change of ξ needs its own.
        let omega = if dxi.iter().all(|d| d.to_bits() == 0) {
            self.omega
        } else {
            omega_of(self.xi_deg, dxi, self.t_c)?
        };
        Ok(Term {
            matrix: mounting * omega * Matrix3::from_diagonal(&s),
            offset_ent,
        })
    }
}

/// ω of the angles `xi_deg` moved by `dxi` at `t_c` (named in the error).
fn omega_of(xi_deg: [f64; 3], dxi: [f64; 3], t_c: f64) -> Result<Matrix3<f64>, ApplyError> {
    Misalignment {
        xy_deg: xi_deg[0] + dxi[0],
        xz_deg: xi_deg[1] + dxi[1],
        yz_deg: xi_deg[2] + dxi[2],
    }
    .omega()
    .map_err(|e| {
        ApplyError::Calibration(format!(
            "the angles at {t_c:.1} °C give no orthogonalisation: {e}"
        ))
    })
}

/// The combined calibration's field at one sample of sensor temperature `t_c` \[nT\] (no 1σ):
/// what its test vectors hold.
pub(super) fn instrument_field(
    calibration: &InstrumentCalibration,
    t_c: f64,
    raw_ent: &Vector3<f64>,
) -> Result<Vector3<f64>, ApplyError> {
    let matrix = crate::results::matrix3;
    let mounting = matrix(&calibration.rotation.r_nom) * matrix(&calibration.rotation.rho);
    let at = AtTemperature::new(calibration, t_c)?;
    Ok(at.term(&mounting, [[0.0; 3]; 3])?.field(raw_ent))
}

/// A linear step's model at one sample: `B^c = Φ (B^r − B^or(t))` \[nT\], `raw_ent` \[enT\].
pub(super) fn linear_field(
    phi: &Matrix3<f64>,
    trend: &OffsetTrend,
    t_s: f64,
    raw_ent: &Vector3<f64>,
) -> Vector3<f64> {
    let b_or = Vector3::from(trend.at(t_s));
    phi * (raw_ent - b_or)
}

impl Model<'_> {
    /// Calibrates samples `range` of `samples` into `out` (cleared first), reusing `cache`.
    pub(super) fn calibrate(
        &self,
        samples: &Samples,
        range: std::ops::Range<usize>,
        cache: &mut Option<TemperatureTerms>,
        out: &mut Vec<CalibratedSample>,
    ) -> Result<(), ApplyError> {
        out.clear();
        match self {
            Model::Linear { phi, r_nom, trend } => {
                for i in range {
                    let b = linear_field(phi, trend, samples.t_s[i], &samples.raw_ent[i]);
                    let applied = r_nom * samples.field_nt[i];
                    out.push(CalibratedSample {
                        t_s: samples.t_s[i],
                        field_nt: [b.x, b.y, b.z],
                        applied_nt: [applied.x, applied.y, applied.z],
                        sensor_temperature_c: samples.t_sensor_c[i],
                        field_std_nt: [f64::NAN; 3],
                        field_std_facility_nt: [f64::NAN; 3],
                    });
                }
            }
            Model::Instrument(model) => {
                for i in range {
                    out.push(model.sample(samples, i, cache)?);
                }
            }
        }
        Ok(())
    }

    /// The temperatures the calibration holds over \[°C\], where it has a range.
    pub(super) fn validity_c(&self) -> Option<[f64; 2]> {
        match self {
            Model::Linear { .. } => None,
            Model::Instrument(model) => Some(model.validity_c),
        }
    }
}
