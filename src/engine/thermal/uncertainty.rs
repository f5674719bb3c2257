//! The 1σ of σ, ξ and the rotation angles of one linear step, propagated from the
//! covariance of its Φ through the decomposition of section 9.

use crate::engine::EngineError;
use crate::engine::decompose::{DerivedMatrices, decompose};
use crate::engine::linear::LinearCalibration;
use nalgebra::{Matrix3, Vector3};

/// Relative step of the central differences in [`propagate_phi_uncertainty`]: small against
/// the elements of `Φ`, large against the rounding error of [`decompose`] (≈ 10⁻¹⁵).
pub(super) const JACOBIAN_RELATIVE_STEP: f64 = 1e-6;

/// 1σ uncertainties of the parts of one step's `Φ`, propagated from the covariance of its
/// rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearUncertainty {
    /// 1σ of the sensitivities `σ_x, σ_y, σ_z`.
    pub sigma: Vector3<f64>,
    /// 1σ of the misalignment angles `ξ_xy, ξ_xz, ξ_yz` \[deg\].
    pub misalignment_deg: Vector3<f64>,
    /// 1σ of the rotation angles `λ, μ, ν` \[deg\].
    pub rotation_angles_deg: Vector3<f64>,
    /// 1σ of each element of `ρ`, `ω`, `Φ̃`, `R_nom ρ` and of `det ρ`.
    pub derived: DerivedMatrices,
}

/// Propagates the covariance of `Φ` of one linear calibration to its decomposition: see
/// [`propagate_phi_uncertainty`].
pub fn propagate_linear_uncertainty(
    calibration: &LinearCalibration,
) -> Result<LinearUncertainty, EngineError> {
    let d = &calibration.decomposition;
    propagate_phi_uncertainty(&d.phi, &d.r_nom, &calibration.phi_row_covariance)
}

/// Propagates the covariance of `Φ` to `σ`, `ξ`, the rotation angles and the matrices derived
/// from them ([`DerivedMatrices`]), to first order: the
/// rows of `Φ` are independent (each output axis has its own residuals), row `i` has the
/// covariance `row_covariance[i]` over its three elements, and the Jacobian of [`decompose`]
/// comes from central differences with a step of 10⁻⁶ of each element's size. Valid while the
/// uncertainty is small against the curvature of the decomposition; a rotation angle near 0
/// (where `arccos` has no derivative) is not.
pub fn propagate_phi_uncertainty(
    phi: &Matrix3<f64>,
    r_nom: &Matrix3<f64>,
    row_covariance: &[Matrix3<f64>; 3],
) -> Result<LinearUncertainty, EngineError> {
    if row_covariance
        .iter()
        .flat_map(|c| c.iter())
        .any(|v| !v.is_finite())
    {
        return Err(EngineError::NonFinite("the covariance of Φ".into()));
    }
    const OUTPUTS: usize = 9 + DerivedMatrices::LEN;
    let outputs = |phi: &Matrix3<f64>| -> Result<[f64; OUTPUTS], EngineError> {
        let d = decompose(phi, r_nom)?;
        let m = d.misalignment.as_array();
        let r = d.rotation_angles_deg;
        let mut out = [0.0; OUTPUTS];
        out[..9].copy_from_slice(&[
            d.sigma.x, d.sigma.y, d.sigma.z, m[0], m[1], m[2], r.x, r.y, r.z,
        ]);
        out[9..].copy_from_slice(&d.derived().to_flat());
        Ok(out)
    };
    outputs(phi)?;
    let floor = JACOBIAN_RELATIVE_STEP * phi.amax();
    // jacobian[row][col]: derivatives of the nine outputs by Φ[(row, col)].
    let mut jacobian = [[[0.0; OUTPUTS]; 3]; 3];
    for (row, row_jacobian) in jacobian.iter_mut().enumerate() {
        for (col, derivative) in row_jacobian.iter_mut().enumerate() {
            let h = (JACOBIAN_RELATIVE_STEP * phi[(row, col)].abs()).max(floor);
            let mut plus = *phi;
            plus[(row, col)] += h;
            let mut minus = *phi;
            minus[(row, col)] -= h;
            let (up, down) = (outputs(&plus)?, outputs(&minus)?);
            let step = plus[(row, col)] - minus[(row, col)];
            for k in 0..OUTPUTS {
                derivative[k] = (up[k] - down[k]) / step;
            }
        }
    }
    let mut variance = [0.0; OUTPUTS];
    for (k, v) in variance.iter_mut().enumerate() {
        for (row, covariance) in row_covariance.iter().enumerate() {
            let g = Vector3::from_fn(|col, _| jacobian[row][col][k]);
            *v += (g.transpose() * covariance * g)[(0, 0)];
        }
    }
    let std = variance.map(|v| v.max(0.0).sqrt());
    Ok(LinearUncertainty {
        sigma: Vector3::new(std[0], std[1], std[2]),
        misalignment_deg: Vector3::new(std[3], std[4], std[5]),
        rotation_angles_deg: Vector3::new(std[6], std[7], std[8]),
        derived: DerivedMatrices::from_flat(std[9..].try_into().expect("37 derived elements")),
    })
}
