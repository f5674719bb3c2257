//! The facility's part of a calibration's uncertainty (systematic): what the coil system's own
//! errors do to every result, the same draw for every run of a campaign.
//!
//! Every field error of the facility is a matrix `M` that takes the field the facility sets
//! (`B_set`, what the measurement file records) to the field it applies, in coil axes:
//! `B_applied = M B_set`, with `M = I + E`. A coil constant's relative error `ε_i` is
//! `E = ε_i e_i e_iᵀ`; a pair of coil axes that is not orthogonal by `γ` tilts the second axis
//! towards the first (`E = γ e_i e_jᵀ`); an error `δ` of the alignment reference behind `ρ`
//! (the cube or theodolite that ties the coil axes to the sensor's mounting) is the rotation
//! `E = [δ]×`. A linear fit against the set field then finds, exactly, `Φ_est = M'⁻¹ Φ` with
//! `M' = R_nom M R_nomᵀ` (the fit is linear in its targets), so each error's effect on σ, ξ, the
//! angles and `Φ` is the decomposition of that `Φ_est` less the decomposition of `Φ`: no
//! derivative is taken by hand. The thermometer's error shifts every temperature of the
//! campaign alike; the time base's relative error `τ` scales every frequency the facility
//! applies, so a fitted `f_s` and a corner read on the set frequencies come out `1/(1 + τ)`
//! of the truth.
//!
//! The errors are independent, so a quantity's systematic variance is the sum over the
//! components of its change at each one's 1σ (the GUM's law of propagation, exact here to first
//! order); each component is the same in every run, so a thermal fit takes each component's
//! changes of all its inputs together and never averages them down.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::EngineError;
use super::decompose::decompose;

/// The facility's declared 1σ errors, each one draw for the whole campaign.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FacilityBudget {
    /// Relative 1σ of each coil axis's field per current (`X_c, Y_c, Z_c`).
    pub coil_constant: [f64; 3],
    /// 1σ of each pair of coil axes' departure from 90° (`xy, xz, yz`) \[deg\].
    pub coil_orthogonality_deg: [f64; 3],
    /// 1σ of the alignment reference's rotation about each coil axis \[deg\].
    pub alignment_deg: [f64; 3],
    /// 1σ of every sensor temperature the campaign reads \[°C\].
    pub thermometer_c: f64,
    /// Relative 1σ of the facility's time and frequency base.
    pub timing: f64,
}

/// One error of the facility at its 1σ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Component {
    /// A field error: `B_applied = M B_set` in coil axes.
    Field(Matrix3<f64>),
    /// Every sensor temperature read this much high \[°C\].
    Thermometer(f64),
    /// Every applied frequency `(1 + τ)` times the set one.
    Timing(f64),
}

const AXES: [&str; 3] = ["x", "y", "z"];
const PAIRS: [(&str, usize, usize); 3] = [("xy", 0, 1), ("xz", 0, 2), ("yz", 1, 2)];

impl FacilityBudget {
    /// Whether any error is declared.
    pub fn is_declared(&self) -> bool {
        !self.components().is_empty()
    }

    /// Each declared error at its 1σ, named as results name them (`coil_constant.x`,
    /// `coil_orthogonality.xy`, `alignment.z`, `thermometer`, `timing`); errors of 0 are left
    /// out.
    pub fn components(&self) -> Vec<(String, Component)> {
        self.components_at(&[1.0; 11])
    }

    /// The components at `draws` times their 1σ, in the order of [`Self::components`]'s
    /// names before zeros are dropped: three coil constants, three pairs, three alignment
    /// angles, the thermometer, the timing. The twin draws a campaign's errors so.
    pub fn components_at(&self, draws: &[f64; 11]) -> Vec<(String, Component)> {
        let mut out = Vec::new();
        for (i, axis) in AXES.iter().enumerate() {
            let s = self.coil_constant[i] * draws[i];
            if self.coil_constant[i] != 0.0 {
                let mut m = Matrix3::identity();
                m[(i, i)] += s;
                out.push((format!("coil_constant.{axis}"), Component::Field(m)));
            }
        }
        for (k, (name, i, j)) in PAIRS.iter().enumerate() {
            let g = self.coil_orthogonality_deg[k].to_radians() * draws[3 + k];
            if self.coil_orthogonality_deg[k] != 0.0 {
                let mut m = Matrix3::identity();
                m[(*i, *j)] += g;
                out.push((format!("coil_orthogonality.{name}"), Component::Field(m)));
            }
        }
        for (i, axis) in AXES.iter().enumerate() {
            let d = self.alignment_deg[i].to_radians() * draws[6 + i];
            if self.alignment_deg[i] != 0.0 {
                let mut about = Vector3::zeros();
                about[i] = d;
                // The rotation to first order, `I + [δ]×`: its + and − errors are then exact
                // opposites, and nothing of second order enters a shift.
                let m = Matrix3::identity() + about.cross_matrix();
                out.push((format!("alignment.{axis}"), Component::Field(m)));
            }
        }
        if self.thermometer_c != 0.0 {
            out.push((
                "thermometer".into(),
                Component::Thermometer(self.thermometer_c * draws[9]),
            ));
        }
        if self.timing != 0.0 {
            out.push(("timing".into(), Component::Timing(self.timing * draws[10])));
        }
        out
    }

    /// The field matrix of all field errors at `draws` together (`M = Π M_k`, each to first
    /// order, so `M = I + Σ E_k` to first order), as the twin applies a campaign's drawn errors.
    pub fn field_matrix_at(&self, draws: &[f64; 11]) -> Matrix3<f64> {
        self.components_at(draws)
            .into_iter()
            .fold(Matrix3::identity(), |m, (_, c)| match c {
                Component::Field(e) => e * m,
                _ => m,
            })
    }
}

/// What one field error does to a linear step: the change of each quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearShift {
    /// Of every element of `Φ`.
    pub phi: Matrix3<f64>,
    /// Of `σ_x, σ_y, σ_z`.
    pub sigma: Vector3<f64>,
    /// Of `ξ_xy, ξ_xz, ξ_yz` \[deg\].
    pub misalignment_deg: [f64; 3],
    /// Of the rotation angles `λ, μ, ν` \[deg\].
    pub rotation_angles_deg: [f64; 3],
    /// Of the mounting rotation's angles \[deg\].
    pub mounting_angles_deg: [f64; 3],
    /// Of every element of the derived matrices and of `det ρ`.
    pub derived: crate::engine::decompose::DerivedMatrices,
}

/// The change of a linear step's results (its fitted `phi` in a position of nominal rotation
/// `r_nom`) that the field error `m` (coil axes) makes: the decomposition of `M'⁻¹ Φ` less that
/// of `Φ`, taken as the half-difference of `+E` and `−E` so a quantity that depends on the
/// error's square does not masquerade as a shift.
pub fn linear_shift(
    phi: &Matrix3<f64>,
    r_nom: &Matrix3<f64>,
    m: &Matrix3<f64>,
) -> Result<LinearShift, EngineError> {
    let e = m - Matrix3::identity();
    let at = |sign: f64| -> Result<_, EngineError> {
        let applied = r_nom * (Matrix3::identity() + e * sign) * r_nom.transpose();
        let inverse = applied
            .try_inverse()
            .ok_or_else(|| EngineError::SingularTransfer("a facility error".into()))?;
        decompose(&(inverse * phi), r_nom)
    };
    let (plus, minus) = (at(1.0)?, at(-1.0)?);
    let half = |a: [f64; 3], b: [f64; 3]| [0, 1, 2].map(|i| 0.5 * (a[i] - b[i]));
    Ok(LinearShift {
        phi: (plus.phi - minus.phi) * 0.5,
        sigma: (plus.sigma - minus.sigma) * 0.5,
        misalignment_deg: half(plus.misalignment.as_array(), minus.misalignment.as_array()),
        rotation_angles_deg: half(
            plus.rotation_angles_deg.into(),
            minus.rotation_angles_deg.into(),
        ),
        mounting_angles_deg: half(
            plus.mounting_angles_deg.into(),
            minus.mounting_angles_deg.into(),
        ),
        derived: crate::engine::decompose::DerivedMatrices::half_difference(
            &plus.derived(),
            &minus.derived(),
        ),
    })
}

/// The change of a frequency the facility's time base makes: a fitted `f_s` or a corner read
/// on the set frequencies is `1/(1 + τ)` of the truth, so it changes by `−τ/(1 + τ) f`.
pub fn timing_shift(frequency_hz: f64, timing: f64) -> f64 {
    -timing / (1.0 + timing) * frequency_hz
}

/// The change of a polynomial's ascending coefficients when every temperature it was fitted
/// over reads `delta_c` high: the fit finds `c'(T) = c(T − δ)`.
pub fn thermometer_shift(coefficients: &[f64], delta_c: f64) -> Vec<f64> {
    let n = coefficients.len();
    let mut shifted = vec![0.0; n];
    // c(T − δ) = Σ_k c_k Σ_j C(k, j) T^j (−δ)^(k−j)
    for (k, c) in coefficients.iter().enumerate() {
        let mut binomial = 1.0;
        for j in (0..=k).rev() {
            // binomial = C(k, j), walking j down from k
            shifted[j] += c * binomial * (-delta_c).powi((k - j) as i32);
            binomial *= j as f64 / (k - j + 1) as f64;
        }
    }
    shifted
        .iter()
        .zip(coefficients)
        .map(|(s, c)| s - c)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::decompose::{Misalignment, compose};

    fn mascot_r_nom() -> Matrix3<f64> {
        // X_m = −Z_c, Y_m = Y_c, Z_m = X_c, as rows: B^m = R_nom B^c.
        Matrix3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0)
    }

    /// `Φ` of a sensor mounted a little off its nominal axes (`B^c` is the applied field in
    /// the position's nominal sensor axes, so a good mounting gives `Φ ≈ σ`).
    fn phi() -> Matrix3<f64> {
        let misalignment = Misalignment {
            xy_deg: 89.68,
            xz_deg: 89.71,
            yz_deg: 90.11,
        };
        let mounting = *nalgebra::Rotation3::from_euler_angles(0.002, -0.001, 0.0015).matrix();
        compose(
            &Matrix3::identity(),
            &mounting,
            &misalignment,
            &Vector3::new(0.9985, 0.9991, 0.9990),
        )
        .unwrap()
    }

    #[test]
    fn a_coil_constant_error_scales_the_sensitivity_of_the_axis_it_drives() {
        // Z_c is X_m's coil axis: a Z_c constant 10⁻⁴ high applies 10⁻⁴ more field than set, so
        // the fit finds σ_x 10⁻⁴ (relative) low and leaves σ_y alone.
        let budget = FacilityBudget {
            coil_constant: [0.0, 0.0, 1e-4],
            ..Default::default()
        };
        let components = budget.components();
        assert_eq!(components.len(), 1);
        assert_eq!(components[0].0, "coil_constant.z");
        let Component::Field(m) = components[0].1 else {
            panic!("a field error")
        };
        let shift = linear_shift(&phi(), &mascot_r_nom(), &m).unwrap();
        assert!(
            (shift.sigma.x / 0.9985 + 1e-4).abs() < 1e-7,
            "{}",
            shift.sigma
        );
        assert!(shift.sigma.y.abs() < 1e-8, "{}", shift.sigma);
    }

    #[test]
    fn an_alignment_error_moves_the_rotation_angles_and_not_the_sensitivities() {
        let budget = FacilityBudget {
            alignment_deg: [0.0, 0.01, 0.0],
            ..Default::default()
        };
        let (_, Component::Field(m)) = budget.components()[0] else {
            panic!("a field error")
        };
        let shift = linear_shift(&phi(), &mascot_r_nom(), &m).unwrap();
        assert!(shift.sigma.amax() < 1e-10, "{}", shift.sigma);
        assert!(
            shift.misalignment_deg.iter().all(|x| x.abs() < 1e-9),
            "{:?}",
            shift.misalignment_deg
        );
        // The fit puts the whole error into ρ: ρ_est is the rotation part of M⁻¹ ρ, the
        // rotation by −δ to second order, so the angles move as those of R_nom R(∓δ) ρ do.
        let d = decompose(&phi(), &mascot_r_nom()).unwrap();
        let angles = |about_y_deg: f64| {
            let r = nalgebra::Rotation3::new(Vector3::new(0.0, about_y_deg.to_radians(), 0.0));
            let mounting = mascot_r_nom() * r.matrix() * d.rho;
            [0, 1, 2].map(|i| mounting[(i, i)].clamp(-1.0, 1.0).acos().to_degrees())
        };
        let (plus, minus) = (angles(-0.01), angles(0.01));
        for i in 0..3 {
            let expected = 0.5 * (plus[i] - minus[i]);
            assert!(
                (shift.mounting_angles_deg[i] - expected).abs() < 1e-6,
                "{i}: {:?} against {expected}",
                shift.mounting_angles_deg
            );
        }
        assert!(shift.mounting_angles_deg[0].abs() > 1e-3, "λ moves");
    }

    #[test]
    fn a_non_orthogonal_pair_of_coil_axes_moves_the_misalignment() {
        let budget = FacilityBudget {
            coil_orthogonality_deg: [0.0, 0.01, 0.0],
            ..Default::default()
        };
        let (_, Component::Field(m)) = budget.components()[0] else {
            panic!("a field error")
        };
        let shift = linear_shift(&phi(), &mascot_r_nom(), &m).unwrap();
        // X_c and Z_c drive Z_m and X_m: their angle ξ_xz moves by the pair's departure.
        assert!(
            (shift.misalignment_deg[1].abs() - 0.01).abs() < 1e-4,
            "{:?}",
            shift.misalignment_deg
        );
        assert!(
            shift.misalignment_deg[0].abs() < 1e-2 * shift.misalignment_deg[1].abs(),
            "{:?}",
            shift.misalignment_deg
        );
    }

    #[test]
    fn a_thermometer_error_moves_a_polynomial_along_the_temperature_axis() {
        // c(T) = 1 + 2 T + 3 T²: c(T − δ) = (1 − 2δ + 3δ²) + (2 − 6δ) T + 3 T².
        let d = 0.5;
        let shift = thermometer_shift(&[1.0, 2.0, 3.0], d);
        let expected = [-2.0 * d + 3.0 * d * d, -6.0 * d, 0.0];
        for (s, e) in shift.iter().zip(expected) {
            assert!((s - e).abs() < 1e-12, "{shift:?}");
        }
    }

    #[test]
    fn a_slow_time_base_makes_every_fitted_frequency_high() {
        assert!((timing_shift(10.0, 1e-6) + 1e-5).abs() < 1e-10);
        // The errors combine to one field matrix whose first order is the sum.
        let budget = FacilityBudget {
            coil_constant: [1e-4, 2e-4, 3e-4],
            coil_orthogonality_deg: [0.001; 3],
            ..Default::default()
        };
        let m = budget.field_matrix_at(&[1.0; 11]);
        assert!((m[(1, 1)] - 1.0 - 2e-4).abs() < 1e-8);
        assert!((m[(0, 1)] - 0.001f64.to_radians()).abs() < 1e-8);
    }
}
