//! Decomposition of a transfer matrix `Φ = R_nom ρ ω σ` exactly as section 9 of the MASCOT
//! report prescribes.
//!
//! One deliberate departure from the printed text: the report writes the element
//! `Q₁₃ = cos ξ_xz / sin ξ_xy`, but its own equation (2) (`Q₁₃ = sin γ`, the x-component of
//! the unit vector `e^m_z`) and its `Q₃₃` make `Q` the Cholesky factor of the Gram matrix of
//! the sensor base vectors, for which `Q₁₃ = cos ξ_xz`. The printed form makes ρ slightly
//! non-orthogonal; for the MASCOT sensor the two differ by less than 10⁻⁷, far below the
//! report's six printed decimals. `docs/mathematics.md` shows the derivation.

use nalgebra::{Matrix3, Vector3};

use super::EngineError;

/// The parts of a transfer matrix, as the report prints them.
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    /// The transfer matrix `Φ` (coil ← sensor, `B^c = Φ B^m`).
    pub phi: Matrix3<f64>,
    /// The nominal rotation `R_nom` of the mounting position.
    pub r_nom: Matrix3<f64>,
    /// Diagonal of the sensitivity matrix `σ`.
    pub sigma: Vector3<f64>,
    /// `Φ̂ = Φ σ⁻¹`, the transfer matrix without sensitivities.
    pub phi_hat: Matrix3<f64>,
    /// The orthogonalisation (misalignment) matrix `ω = (Qᵀ)⁻¹`.
    pub omega: Matrix3<f64>,
    /// The base-vector orthogonalisation matrix `Q`.
    pub q: Matrix3<f64>,
    /// The real rotation of the sensor against the coil axes, `ρ = R_nom⁻¹ Φ̂ ω⁻¹`.
    pub rho: Matrix3<f64>,
    /// `det ρ` (+1 for a proper rotation).
    pub rho_det: f64,
    /// The reduced transfer matrix `Φ̃ = ω σ`, the calibration for normal use.
    pub phi_reduced: Matrix3<f64>,
    /// Misalignment angles between the sensor base vectors, in degrees.
    pub misalignment: Misalignment,
    /// Rotation angles `λ, μ, ν = arccos ρ₁₁, ρ₂₂, ρ₃₃`, in degrees.
    pub rotation_angles_deg: Vector3<f64>,
    /// The rotation relative to the nominal mounting, `R_nom ρ`: how the sensor's axes sit
    /// against where the position's axis mapping puts them. The literal `ρ` of the report
    /// contains the nominal rotation itself (6.7.1 prints λ_x ≈ 89°); this is the mounting
    /// error alone, and equals `ρ` where `R_nom = I`.
    pub mounting: Matrix3<f64>,
    /// Angles between each nominal sensor axis and the actual one, `arccos` of the diagonal
    /// of [`Self::mounting`], in degrees.
    pub mounting_angles_deg: Vector3<f64>,
}

/// The matrices a decomposition derives from `Φ` beside its parameters: `ρ`, `ω`, `Φ̃`, the
/// mounting rotation `R_nom ρ`, and `det ρ`. Loaders take them as they are, so each element
/// needs a 1σ of its own; the same shape holds a decomposition's values, their 1σ or a change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivedMatrices {
    /// `ρ`.
    pub rho: Matrix3<f64>,
    /// `ω`.
    pub omega: Matrix3<f64>,
    /// `Φ̃ = ω σ`.
    pub phi_reduced: Matrix3<f64>,
    /// `R_nom ρ`.
    pub mounting: Matrix3<f64>,
    /// `det ρ`.
    pub rho_det: f64,
}

impl DerivedMatrices {
    /// How many numbers [`Self::to_flat`] gives.
    pub const LEN: usize = 37;

    /// The elements in one array (matrices row by row, then `det ρ`).
    pub fn to_flat(&self) -> [f64; Self::LEN] {
        let mut out = [0.0; Self::LEN];
        for (m, matrix) in [self.rho, self.omega, self.phi_reduced, self.mounting]
            .iter()
            .enumerate()
        {
            for r in 0..3 {
                for c in 0..3 {
                    out[9 * m + 3 * r + c] = matrix[(r, c)];
                }
            }
        }
        out[36] = self.rho_det;
        out
    }

    /// The inverse of [`Self::to_flat`].
    pub fn from_flat(flat: &[f64; Self::LEN]) -> Self {
        let matrix = |m: usize| Matrix3::from_fn(|r, c| flat[9 * m + 3 * r + c]);
        DerivedMatrices {
            rho: matrix(0),
            omega: matrix(1),
            phi_reduced: matrix(2),
            mounting: matrix(3),
            rho_det: flat[36],
        }
    }

    /// Each element's half-difference between `plus` and `minus`: the change at +1σ of an
    /// error taken symmetrically.
    pub fn half_difference(plus: &Self, minus: &Self) -> Self {
        let (p, m) = (plus.to_flat(), minus.to_flat());
        Self::from_flat(&std::array::from_fn(|i| 0.5 * (p[i] - m[i])))
    }
}

impl Decomposition {
    /// The matrices derived from `Φ` (see [`DerivedMatrices`]).
    pub fn derived(&self) -> DerivedMatrices {
        DerivedMatrices {
            rho: self.rho,
            omega: self.omega,
            phi_reduced: self.phi_reduced,
            mounting: self.mounting,
            rho_det: self.rho_det,
        }
    }
}

/// Angles between the affine sensor base vectors, in degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Misalignment {
    /// `ξ_xy`, between `e^m_x` and `e^m_y`.
    pub xy_deg: f64,
    /// `ξ_xz`, between `e^m_x` and `e^m_z`.
    pub xz_deg: f64,
    /// `ξ_yz`, between `e^m_y` and `e^m_z`.
    pub yz_deg: f64,
}

impl Misalignment {
    /// The three angles in the order xy, xz, yz.
    pub fn as_array(&self) -> [f64; 3] {
        [self.xy_deg, self.xz_deg, self.yz_deg]
    }

    /// `Q` from the three angles (section 9, with `Q₁₃ = cos ξ_xz`).
    pub fn q(&self) -> Result<Matrix3<f64>, EngineError> {
        let (cxy, sxy) = cos_sin_deg(self.xy_deg);
        let (cxz, sxz) = cos_sin_deg(self.xz_deg);
        let (cyz, _) = cos_sin_deg(self.yz_deg);
        if sxy.abs() < 1e-12 {
            return Err(EngineError::Degenerate(
                "the sensor's X and Y axes are parallel".into(),
            ));
        }
        let q23 = (cyz - cxy * cxz) / sxy;
        let q33_squared = sxz * sxz - q23 * q23;
        if q33_squared <= 0.0 {
            return Err(EngineError::Degenerate(
                "the sensor's Z axis lies in its XY plane".into(),
            ));
        }
        Ok(Matrix3::new(
            1.0,
            cxy,
            cxz,
            0.0,
            sxy,
            q23,
            0.0,
            0.0,
            q33_squared.sqrt(),
        ))
    }

    /// `ω = (Qᵀ)⁻¹`: turns field components of the skew sensor system into orthogonal ones.
    pub fn omega(&self) -> Result<Matrix3<f64>, EngineError> {
        let q = self.q()?;
        q.transpose()
            .try_inverse()
            .ok_or_else(|| EngineError::Degenerate("Q is singular".into()))
    }
}

fn cos_sin_deg(angle_deg: f64) -> (f64, f64) {
    let (s, c) = angle_deg.to_radians().sin_cos();
    (c, s)
}

fn acos_deg(x: f64) -> f64 {
    x.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Decomposes `Φ` with the nominal rotation `r_nom` into `ρ`, `ω` and `σ` (section 9).
pub fn decompose(phi: &Matrix3<f64>, r_nom: &Matrix3<f64>) -> Result<Decomposition, EngineError> {
    if phi.iter().chain(r_nom.iter()).any(|v| !v.is_finite()) {
        return Err(EngineError::NonFinite("the transfer matrix".into()));
    }
    let singular = || {
        EngineError::SingularTransfer(format!(
            "det Φ = {:.3e}: the sensor output does not span three dimensions",
            phi.determinant()
        ))
    };
    // Ψ = (Φᵀ)⁻¹; the lengths of its columns are 1/σ_i.
    let psi = phi.transpose().try_inverse().ok_or_else(singular)?;
    let column_lengths = Vector3::from_fn(|i, _| psi.column(i).norm());
    if column_lengths.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(singular());
    }
    let sigma = column_lengths.map(|l| 1.0 / l);
    let phi_hat = Matrix3::from_fn(|r, c| phi[(r, c)] / sigma[c]);

    // e^m_i = (Φ̂ᵀ)⁻¹ e_i: the columns of (Φ̂ᵀ)⁻¹, unit vectors by construction.
    let base = phi_hat.transpose().try_inverse().ok_or_else(singular)?;
    let ex = base.column(0).normalize();
    let ey = base.column(1).normalize();
    let ez = base.column(2).normalize();
    let misalignment = Misalignment {
        xy_deg: acos_deg(ex.dot(&ey)),
        xz_deg: acos_deg(ex.dot(&ez)),
        yz_deg: acos_deg(ey.dot(&ez)),
    };
    let q = misalignment.q()?;
    let omega = misalignment.omega()?;
    let omega_inv = q.transpose();
    let r_nom_inv = r_nom
        .try_inverse()
        .ok_or_else(|| EngineError::Degenerate("the nominal rotation R_nom is singular".into()))?;
    let rho = r_nom_inv * phi_hat * omega_inv;
    let rho_det = rho.determinant();
    let phi_reduced = omega * Matrix3::from_diagonal(&sigma);
    let rotation_angles_deg = Vector3::new(
        acos_deg(rho[(0, 0)]),
        acos_deg(rho[(1, 1)]),
        acos_deg(rho[(2, 2)]),
    );
    let mounting = r_nom * rho;
    let mounting_angles_deg = Vector3::new(
        acos_deg(mounting[(0, 0)]),
        acos_deg(mounting[(1, 1)]),
        acos_deg(mounting[(2, 2)]),
    );
    Ok(Decomposition {
        phi: *phi,
        r_nom: *r_nom,
        sigma,
        phi_hat,
        omega,
        q,
        rho,
        rho_det,
        phi_reduced,
        misalignment,
        rotation_angles_deg,
        mounting,
        mounting_angles_deg,
    })
}

/// Builds `Φ = R_nom ρ ω σ` from its parts: the inverse of [`decompose`], used to make
/// synthetic truth and by the digital twin.
pub fn compose(
    r_nom: &Matrix3<f64>,
    rho: &Matrix3<f64>,
    misalignment: &Misalignment,
    sigma: &Vector3<f64>,
) -> Result<Matrix3<f64>, EngineError> {
    let omega = misalignment.omega()?;
    Ok(r_nom * rho * omega * Matrix3::from_diagonal(sigma))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn compose_then_decompose_is_identity() {
        let r_nom = Matrix3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
        let rho = *Rotation3::from_euler_angles(0.01, -0.02, 0.005).matrix();
        let mis = Misalignment {
            xy_deg: 89.68,
            xz_deg: 89.71,
            yz_deg: 90.11,
        };
        let sigma = Vector3::new(0.9985, 0.9991, 0.9990);
        let phi = compose(&r_nom, &rho, &mis, &sigma).unwrap();
        let d = decompose(&phi, &r_nom).unwrap();
        assert!((d.sigma - sigma).amax() < 1e-12);
        assert!((d.rho - rho).amax() < 1e-12);
        assert!((d.misalignment.xy_deg - mis.xy_deg).abs() < 1e-10);
        assert!((d.misalignment.xz_deg - mis.xz_deg).abs() < 1e-10);
        assert!((d.misalignment.yz_deg - mis.yz_deg).abs() < 1e-10);
        assert!((d.rho_det - 1.0).abs() < 1e-12);
    }

    #[test]
    fn singular_phi_is_an_error() {
        let phi = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0);
        assert!(matches!(
            decompose(&phi, &Matrix3::identity()),
            Err(EngineError::SingularTransfer(_))
        ));
    }
}

#[cfg(test)]
mod printed_q_formula {
    use super::*;

    /// The report prints `Q₁₃ = cos ξ_xz / sin ξ_xy`; for the MASCOT sensor (2.2.1) that form
    /// changes ω by less than 10⁻⁷, so the printed results cannot tell the two apart.
    #[test]
    fn printed_q13_differs_from_the_cholesky_form_below_print_precision() {
        let mis = Misalignment {
            xy_deg: 89.0 + 41.0 / 60.0 + 1.0 / 3600.0,
            xz_deg: 89.0 + 42.0 / 60.0 + 29.0 / 3600.0,
            yz_deg: 90.0 + 7.0 / 60.0 + 4.0 / 3600.0,
        };
        let q = mis.q().unwrap();
        let mut printed = q;
        printed[(0, 2)] = q[(0, 2)] / q[(1, 1)];
        let omega = q.transpose().try_inverse().unwrap();
        let omega_printed = printed.transpose().try_inverse().unwrap();
        let diff = (omega - omega_printed).amax();
        assert!(diff < 1e-7, "{diff:e}");
        assert!(diff > 0.0);
    }
}
