//! Thermal calibration over many steps (section 8.1 of the report): polynomials in the sensor
//! temperature of the parameters that single linear, offset and frequency steps produce.
//!
//! - linear (8.1.1): `σ_i(T)`, `ξ_ij(T)` \[deg\] and `B^or_i(T)` over the linear steps' mean
//!   sensor temperatures, with the first step's `ρ` and rotation angles as the "initial sensor
//!   rotation";
//! - offset (8.1.2): `B_off,i(T)`;
//! - frequency (8.1.3): `f_3dB,i(T)`, and the mean and standard deviation of the sample rate.
//!
//! Every polynomial is fitted by [`fit_polynomial`] on centred and scaled temperature
//! `τ = (T − T̄)/s` (an SVD of the design `[τ⁰ … τⁿ]`, never normal equations on raw powers)
//! and reported, like the report prints it, as ascending powers of `T` in °C: the exact linear
//! map of the binomial expansion carries the coefficients and their covariance over.
//!
//! Beyond the report: the 1σ uncertainty of every coefficient and the residual rms, and, for
//! every linear step, the uncertainty of `σ`, `ξ` and the rotation angles propagated from the
//! covariance of `Φ` ([`propagate_linear_uncertainty`]).
//!
//! An input that failed is left out and named in the result's `dropped`; when too few inputs
//! remain the error names the dropped ones.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::EngineError;
use super::decompose::decompose;
use super::frequency::FrequencyAnalysis;
use super::linear::LinearCalibration;
use super::offset::OffsetCalibration;

pub use super::limits::MAX_THERMAL_ORDER;
use super::limits::thermal_min_inputs;

/// A design whose singular values span more than this ratio (in scaled temperature, where a
/// well spread set of temperatures gives 1 to 10 even at order 5) is treated as singular: the
/// temperatures do not separate the powers.
pub const MAX_THERMAL_CONDITION: f64 = 1e8;

/// Relative step of the central differences in [`propagate_phi_uncertainty`]: small against
/// the elements of `Φ`, large against the rounding error of [`decompose`] (≈ 10⁻¹⁵).
const JACOBIAN_RELATIVE_STEP: f64 = 1e-6;

/// A polynomial fitted by least squares to values over temperature, in the report's
/// convention: `p(T) = Σ_k c_k T^k` with `T` in °C.
#[derive(Debug, Clone, PartialEq)]
pub struct PolynomialFit {
    /// Order `n` of the polynomial.
    pub order: usize,
    /// Coefficients `c_0 … c_n` of ascending powers of `T` in °C (unit of the value per °Cᵏ).
    pub coefficients: Vec<f64>,
    /// 1σ uncertainty of every coefficient, from the residual variance; `None` without
    /// degrees of freedom (exactly `n + 1` inputs: the polynomial passes through every point
    /// and the data say nothing about its scatter).
    pub coefficient_std: Option<Vec<f64>>,
    /// Covariance of [`Self::coefficients`], `s² M (AᵀA)⁻¹ Mᵀ` with `A` the scaled design and
    /// `M` the map from scaled to °C coefficients; `None` without degrees of freedom.
    pub covariance: Option<DMatrix<f64>>,
    /// Coefficients of ascending powers of the scaled temperature `τ = (T − T̄)/s`, in which
    /// the fit was solved and in which [`Self::value_at`] evaluates.
    pub scaled_coefficients: Vec<f64>,
    /// Centre `T̄` of the scaled temperature: the mean of the inputs' temperatures [°C].
    pub temperature_centre_c: f64,
    /// Scale `s` of the scaled temperature: half the span of the inputs' temperatures, or 1
    /// for a single temperature [°C].
    pub temperature_scale_c: f64,
    /// Residual `value − p(T)` of every input, in input order.
    pub residuals: Vec<f64>,
    /// Root mean square of the residuals, `√(Σ r² / N)`.
    pub residual_rms: f64,
    /// Estimated scatter of one value about the polynomial, `s = √(Σ r² / (N − n − 1))`;
    /// `None` without degrees of freedom.
    pub residual_std: Option<f64>,
    /// Degrees of freedom `N − n − 1`.
    pub degrees_of_freedom: usize,
    /// Condition number of the scaled design.
    pub condition_number: f64,
}

impl PolynomialFit {
    /// The polynomial at temperature `temperature_c` [°C] (evaluated in scaled temperature,
    /// where it is best conditioned).
    pub fn value_at(&self, temperature_c: f64) -> f64 {
        let tau = (temperature_c - self.temperature_centre_c) / self.temperature_scale_c;
        self.scaled_coefficients
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * tau + c)
    }

    /// 1σ of the polynomial's value at `temperature_c` [°C], `√(xᵀ C x)` with
    /// `x = (1, T, …, Tⁿ)` and `C` the coefficients' covariance; `None` without degrees of
    /// freedom.
    pub fn value_std_at(&self, temperature_c: f64) -> Option<f64> {
        let covariance = self.covariance.as_ref()?;
        let x = DVector::from_fn(self.order + 1, |k, _| temperature_c.powi(k as i32));
        Some((x.transpose() * covariance * &x)[(0, 0)].max(0.0).sqrt())
    }
}

/// Fits a polynomial of order `order` to `values` over `temperatures_c` [°C] by unweighted
/// least squares, and reports it in ascending powers of `T` in °C with 1σ uncertainties.
///
/// Errors: lengths that differ, a non-finite input, an order above [`MAX_THERMAL_ORDER`],
/// fewer inputs than `order + 1`, or fewer distinct temperatures than `order + 1` (or
/// temperatures so close that the design is singular).
pub fn fit_polynomial(
    temperatures_c: &[f64],
    values: &[f64],
    order: usize,
) -> Result<PolynomialFit, EngineError> {
    if temperatures_c.len() != values.len() {
        return Err(EngineError::ColumnLengths(format!(
            "{} temperatures, {} values",
            temperatures_c.len(),
            values.len()
        )));
    }
    check_order(order)?;
    if let Some(i) = temperatures_c.iter().position(|t| !t.is_finite()) {
        return Err(EngineError::NonFinite(format!(
            "the temperature of input {i}"
        )));
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(EngineError::NonFinite(format!("the value of input {i}")));
    }
    let design = ThermalDesign::new(temperatures_c, order, &[])?;
    Ok(design.fit(values))
}

/// Two temperatures closer than this fraction of their size (or of 1 °C) are one: their
/// difference is lost in the rounding of the scaled temperature, and a fit that separates
/// them would report coefficients of rounding noise. No thermistor resolves 10⁻⁹.
const SAME_TEMPERATURE_RELATIVE: f64 = 1e-9;

fn same_temperature(a: f64, b: f64) -> bool {
    (a - b).abs() <= SAME_TEMPERATURE_RELATIVE * a.abs().max(b.abs()).max(1.0)
}

fn check_order(order: usize) -> Result<(), EngineError> {
    if order > MAX_THERMAL_ORDER {
        return Err(EngineError::InvalidArgument(format!(
            "thermal polynomial order {order} is not supported: use 0 to {MAX_THERMAL_ORDER}"
        )));
    }
    Ok(())
}

/// The factored design of one set of temperatures, shared by every quantity fitted over
/// them.
struct ThermalDesign {
    order: usize,
    centre_c: f64,
    scale_c: f64,
    /// Rows of the scaled design `[τ⁰ … τⁿ]`.
    a: DMatrix<f64>,
    /// `(AᵀA)⁻¹ = V Σ⁻² Vᵀ`.
    unscaled_covariance: DMatrix<f64>,
    /// Pseudo-inverse `A⁺ = V Σ⁻¹ Uᵀ`.
    pseudo_inverse: DMatrix<f64>,
    /// Map from scaled to °C coefficients.
    to_celsius: DMatrix<f64>,
    condition_number: f64,
}

impl ThermalDesign {
    /// Factors the design over `temperatures_c` (finite, checked by the caller); `dropped`
    /// names the inputs already left out, for the error.
    fn new(
        temperatures_c: &[f64],
        order: usize,
        dropped: &[DroppedInput],
    ) -> Result<ThermalDesign, EngineError> {
        let n = temperatures_c.len();
        let p = thermal_min_inputs(order);
        if n < p {
            return Err(EngineError::TooFewThermalInputs {
                got: n,
                needed: p,
                order,
                dropped: dropped.iter().map(|d| d.to_string()).collect(),
            });
        }
        let mut sorted = temperatures_c.to_vec();
        sorted.sort_by(f64::total_cmp);
        let (first, last) = (sorted[0], sorted[n - 1]);
        sorted.dedup_by(|b, a| same_temperature(*a, *b));
        let distinct = sorted.len();
        let singular = |condition: f64| EngineError::SingularThermalDesign {
            distinct,
            order,
            condition,
        };
        if distinct < p {
            return Err(singular(f64::INFINITY));
        }
        let centre_c = temperatures_c.iter().sum::<f64>() / n as f64;
        let half_span = 0.5 * (last - first);
        let scale_c = if half_span > 0.0 { half_span } else { 1.0 };
        let a = DMatrix::from_fn(n, p, |row, k| {
            ((temperatures_c[row] - centre_c) / scale_c).powi(k as i32)
        });
        let Some(svd) = super::bounded_svd(a.clone()) else {
            return Err(singular(f64::INFINITY));
        };
        let (Some(u), Some(v_t)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
            return Err(singular(f64::INFINITY));
        };
        let max = svd.singular_values.max();
        let min = svd.singular_values.min();
        let condition_number = if min > 0.0 { max / min } else { f64::INFINITY };
        if !(condition_number.is_finite() && condition_number <= MAX_THERMAL_CONDITION) {
            return Err(singular(condition_number));
        }
        let v = v_t.transpose();
        let inv_s = svd.singular_values.map(|s| 1.0 / s);
        let v_scaled = DMatrix::from_fn(p, p, |r, c| v[(r, c)] * inv_s[c]);
        let unscaled_covariance = &v_scaled * v_scaled.transpose();
        let pseudo_inverse = &v_scaled * u.transpose();
        Ok(ThermalDesign {
            order,
            centre_c,
            scale_c,
            a,
            unscaled_covariance,
            pseudo_inverse,
            to_celsius: scaled_to_celsius(order, centre_c, scale_c),
            condition_number,
        })
    }

    fn fit(&self, values: &[f64]) -> PolynomialFit {
        let n = values.len();
        let p = self.order + 1;
        let y = DVector::from_column_slice(values);
        let scaled = &self.pseudo_inverse * &y;
        let residuals: Vec<f64> = (&y - &self.a * &scaled).iter().copied().collect();
        let rss: f64 = residuals.iter().map(|r| r * r).sum();
        let degrees_of_freedom = n - p;
        let residual_rms = (rss / n as f64).sqrt();
        let coefficients: Vec<f64> = (&self.to_celsius * &scaled).iter().copied().collect();
        let (residual_std, covariance) = if degrees_of_freedom > 0 {
            let variance = rss / degrees_of_freedom as f64;
            let covariance = &self.to_celsius
                * (&self.unscaled_covariance * variance)
                * self.to_celsius.transpose();
            (Some(variance.sqrt()), Some(covariance))
        } else {
            (None, None)
        };
        let coefficient_std = covariance
            .as_ref()
            .map(|c| (0..p).map(|k| c[(k, k)].max(0.0).sqrt()).collect());
        PolynomialFit {
            order: self.order,
            coefficients,
            coefficient_std,
            covariance,
            scaled_coefficients: scaled.iter().copied().collect(),
            temperature_centre_c: self.centre_c,
            temperature_scale_c: self.scale_c,
            residuals,
            residual_rms,
            residual_std,
            degrees_of_freedom,
            condition_number: self.condition_number,
        }
    }
}

/// The matrix `M` with `c = M a`, where `a` are the coefficients of `τ = (T − c₀)/s` and `c`
/// those of `T`: `τᵏ = s⁻ᵏ Σ_j C(k, j) (−c₀)^(k−j) Tʲ`.
pub fn scaled_to_celsius(order: usize, centre_c: f64, scale_c: f64) -> DMatrix<f64> {
    let p = order + 1;
    DMatrix::from_fn(p, p, |j, k| {
        if j > k {
            0.0
        } else {
            binomial(k, j) * (-centre_c).powi((k - j) as i32) / scale_c.powi(k as i32)
        }
    })
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// An input left out of a thermal fit, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DroppedInput {
    /// The step's id.
    pub id: String,
    /// Why it has no result.
    pub reason: String,
}

impl std::fmt::Display for DroppedInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.id, self.reason)
    }
}

/// The usable inputs (id and value, in input order), the dropped ones, and the design over
/// the usable inputs' temperatures.
type Prepared<'a, T> = (Vec<(&'a str, &'a T)>, Vec<DroppedInput>, ThermalDesign);

/// Splits inputs into the usable ones and the dropped ones, checks the order and that every
/// usable input's temperature and values are finite, and factors the design.
fn prepare<T>(
    inputs: &[(String, Result<T, String>)],
    order: usize,
    temperature_c: impl Fn(&T) -> f64,
    values: impl Fn(&T) -> Vec<f64>,
) -> Result<Prepared<'_, T>, EngineError> {
    check_order(order)?;
    let mut used = Vec::new();
    let mut dropped = Vec::new();
    for (id, input) in inputs {
        match input {
            Ok(value) => used.push((id.as_str(), value)),
            Err(reason) => dropped.push(DroppedInput {
                id: id.clone(),
                reason: reason.clone(),
            }),
        }
    }
    for (id, input) in &used {
        if !temperature_c(input).is_finite() {
            return Err(EngineError::NonFinite(format!(
                "the mean sensor temperature of step {id}"
            )));
        }
        if values(input).iter().any(|v| !v.is_finite()) {
            return Err(EngineError::NonFinite(format!("the result of step {id}")));
        }
    }
    let temperatures: Vec<f64> = used.iter().map(|(_, x)| temperature_c(x)).collect();
    let design = ThermalDesign::new(&temperatures, order, &dropped)?;
    Ok((used, dropped, design))
}

/// Fits one polynomial per component of a vector-valued quantity.
fn fit3<T>(
    design: &ThermalDesign,
    used: &[(&str, &T)],
    value: impl Fn(&T) -> [f64; 3],
) -> [PolynomialFit; 3] {
    [0, 1, 2].map(|axis| {
        let values: Vec<f64> = used.iter().map(|(_, x)| value(x)[axis]).collect();
        design.fit(&values)
    })
}

fn residuals3(fits: &[PolynomialFit; 3], index: usize) -> Vector3<f64> {
    Vector3::from_fn(|axis, _| fits[axis].residuals[index])
}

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
}

/// Propagates the covariance of `Φ` of one linear calibration to its decomposition: see
/// [`propagate_phi_uncertainty`].
pub fn propagate_linear_uncertainty(
    calibration: &LinearCalibration,
) -> Result<LinearUncertainty, EngineError> {
    let d = &calibration.decomposition;
    propagate_phi_uncertainty(&d.phi, &d.r_nom, &calibration.phi_row_covariance)
}

/// Propagates the covariance of `Φ` to `σ`, `ξ` and the rotation angles, to first order: the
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
    let outputs = |phi: &Matrix3<f64>| -> Result<[f64; 9], EngineError> {
        let d = decompose(phi, r_nom)?;
        let m = d.misalignment.as_array();
        let r = d.rotation_angles_deg;
        Ok([
            d.sigma.x, d.sigma.y, d.sigma.z, m[0], m[1], m[2], r.x, r.y, r.z,
        ])
    };
    outputs(phi)?;
    let floor = JACOBIAN_RELATIVE_STEP * phi.amax();
    // jacobian[row][col]: derivatives of the nine outputs by Φ[(row, col)].
    let mut jacobian = [[[0.0; 9]; 3]; 3];
    for (row, row_jacobian) in jacobian.iter_mut().enumerate() {
        for (col, derivative) in row_jacobian.iter_mut().enumerate() {
            let h = (JACOBIAN_RELATIVE_STEP * phi[(row, col)].abs()).max(floor);
            let mut plus = *phi;
            plus[(row, col)] += h;
            let mut minus = *phi;
            minus[(row, col)] -= h;
            let (up, down) = (outputs(&plus)?, outputs(&minus)?);
            let step = plus[(row, col)] - minus[(row, col)];
            for k in 0..9 {
                derivative[k] = (up[k] - down[k]) / step;
            }
        }
    }
    let mut variance = [0.0; 9];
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
    })
}

/// One linear step of a thermal linear calibration: its values, their residuals from the
/// thermal model and their uncertainty.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalLinearStep {
    /// The step's id.
    pub id: String,
    /// Mean sensor temperature of the step [°C].
    pub temperature_c: f64,
    /// Sensitivities of the step.
    pub sigma: Vector3<f64>,
    /// Misalignment angles `ξ_xy, ξ_xz, ξ_yz` of the step \[deg\].
    pub misalignment_deg: Vector3<f64>,
    /// Mean `B^or` of the step \[enT\].
    pub b_or_ent: Vector3<f64>,
    /// Rotation angles `λ, μ, ν` of the step \[deg\] ("sensor rotation during test").
    pub rotation_angles_deg: Vector3<f64>,
    /// Residual `σ − σ(T)` of the thermal model.
    pub sigma_residual: Vector3<f64>,
    /// Residual `ξ − ξ(T)` of the thermal model \[deg\].
    pub misalignment_residual_deg: Vector3<f64>,
    /// Residual `B^or − B^or(T)` of the thermal model \[enT\].
    pub b_or_residual_ent: Vector3<f64>,
    /// Smallest residual of the step's own field model \[nT\].
    pub model_error_min_nt: Vector3<f64>,
    /// Largest residual of the step's own field model \[nT\].
    pub model_error_max_nt: Vector3<f64>,
    /// Uncertainty of the step's `σ`, `ξ` and rotation angles from the covariance of its `Φ`;
    /// an error where the propagation failed (the fit does not depend on it).
    pub uncertainty: Result<LinearUncertainty, EngineError>,
}

/// The thermal calibration of the linear axes (8.1.1).
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalLinear {
    /// Order of every polynomial.
    pub order: usize,
    /// `σ_x(T), σ_y(T), σ_z(T)`.
    pub sigma: [PolynomialFit; 3],
    /// `ξ_xy(T), ξ_xz(T), ξ_yz(T)` \[deg\].
    pub misalignment_deg: [PolynomialFit; 3],
    /// `B^or_x(T), B^or_y(T), B^or_z(T)` \[enT\], from each step's mean `B^or`.
    pub b_or_ent: [PolynomialFit; 3],
    /// Id of the first used step, whose rotation is the initial one.
    pub initial_step: String,
    /// "Calculated initial sensor rotation": `ρ` of the first used step.
    pub initial_rho: Matrix3<f64>,
    /// Initial rotation angles `λ, μ, ν` \[deg\], of the first used step.
    pub initial_rotation_angles_deg: Vector3<f64>,
    /// `det ρ` of the first used step.
    pub initial_rho_det: f64,
    /// Every used step, in input order (the order of the fits' residuals).
    pub steps: Vec<ThermalLinearStep>,
    /// Inputs left out because they failed.
    pub dropped: Vec<DroppedInput>,
}

/// Fits `σ_i(T)`, `ξ_ij(T)` and `B^or_i(T)` of order `order` over the mean sensor
/// temperatures of the linear steps that succeeded; failed inputs are dropped and named.
pub fn thermal_linear(
    inputs: &[(String, Result<&LinearCalibration, String>)],
    order: usize,
) -> Result<ThermalLinear, EngineError> {
    let (used, dropped, design) = prepare(
        inputs,
        order,
        |c| c.mean_sensor_temperature_c,
        |c| {
            let d = &c.decomposition;
            let mut v: Vec<f64> = d.sigma.iter().copied().collect();
            v.extend(d.misalignment.as_array());
            v.extend(c.b_or_mean_ent.iter());
            v.extend(d.rotation_angles_deg.iter());
            v
        },
    )?;
    let sigma = fit3(&design, &used, |c| c.decomposition.sigma.into());
    let misalignment_deg = fit3(&design, &used, |c| c.decomposition.misalignment.as_array());
    let b_or_ent = fit3(&design, &used, |c| c.b_or_mean_ent.into());
    let steps = used
        .iter()
        .enumerate()
        .map(|(index, (id, c))| {
            let d = &c.decomposition;
            ThermalLinearStep {
                id: id.to_string(),
                temperature_c: c.mean_sensor_temperature_c,
                sigma: d.sigma,
                misalignment_deg: d.misalignment.as_array().into(),
                b_or_ent: c.b_or_mean_ent,
                rotation_angles_deg: d.rotation_angles_deg,
                sigma_residual: residuals3(&sigma, index),
                misalignment_residual_deg: residuals3(&misalignment_deg, index),
                b_or_residual_ent: residuals3(&b_or_ent, index),
                model_error_min_nt: c.model_error_nt.min,
                model_error_max_nt: c.model_error_nt.max,
                uncertainty: propagate_linear_uncertainty(c),
            }
        })
        .collect();
    // `prepare` guarantees at least order + 1 ≥ 1 used steps.
    let (first_id, first) = used[0];
    Ok(ThermalLinear {
        order,
        sigma,
        misalignment_deg,
        b_or_ent,
        initial_step: first_id.to_string(),
        initial_rho: first.decomposition.rho,
        initial_rotation_angles_deg: first.decomposition.rotation_angles_deg,
        initial_rho_det: first.decomposition.rho_det,
        steps,
        dropped,
    })
}

/// One offset step of a thermal offset calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalOffsetStep {
    /// The step's id.
    pub id: String,
    /// Mean sensor temperature of the step [°C].
    pub temperature_c: f64,
    /// Offsets of the step \[enT\].
    pub offset_ent: Vector3<f64>,
    /// Standard error of the step's offsets \[enT\].
    pub offset_sem_ent: Vector3<f64>,
    /// Residual field of the coil system in the step \[enT\] (the report's figure 57).
    pub residual_field_ent: Vector3<f64>,
    /// Residual `B_off − B_off(T)` of the thermal model \[enT\].
    pub offset_residual_ent: Vector3<f64>,
}

/// The thermal calibration of the sensor offsets (8.1.2).
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalOffset {
    /// Order of every polynomial.
    pub order: usize,
    /// `B_off,x(T), B_off,y(T), B_off,z(T)` \[enT\].
    pub offset_ent: [PolynomialFit; 3],
    /// Every used step, in input order.
    pub steps: Vec<ThermalOffsetStep>,
    /// Inputs left out because they failed.
    pub dropped: Vec<DroppedInput>,
}

/// Fits `B_off,i(T)` of order `order` over the offset steps that succeeded.
pub fn thermal_offset(
    inputs: &[(String, Result<&OffsetCalibration, String>)],
    order: usize,
) -> Result<ThermalOffset, EngineError> {
    let (used, dropped, design) = prepare(
        inputs,
        order,
        |c| c.mean_sensor_temperature_c,
        |c| c.offset_ent.iter().copied().collect(),
    )?;
    let offset_ent = fit3(&design, &used, |c| c.offset_ent.into());
    let steps = used
        .iter()
        .enumerate()
        .map(|(index, (id, c))| ThermalOffsetStep {
            id: id.to_string(),
            temperature_c: c.mean_sensor_temperature_c,
            offset_ent: c.offset_ent,
            offset_sem_ent: c.offset_sem_ent,
            residual_field_ent: c.residual_ent,
            offset_residual_ent: residuals3(&offset_ent, index),
        })
        .collect();
    Ok(ThermalOffset {
        order,
        offset_ent,
        steps,
        dropped,
    })
}

/// What a thermal frequency calibration needs of one frequency step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyStepSummary {
    /// Mean sensor temperature of the step [°C].
    pub mean_sensor_temperature_c: f64,
    /// −3 dB corner frequency of each axis \[Hz\].
    pub f3db_hz: [f64; 3],
    /// Sample rate of the instrument found in the step \[Hz\].
    pub sample_rate_hz: f64,
    /// Scatter of the sample rate within the step \[Hz\], where the analysis gives one: the
    /// report's "mean standard deviation of samplerate" reads as the mean of these.
    pub sample_rate_std_hz: Option<f64>,
}

impl From<&FrequencyAnalysis> for FrequencyStepSummary {
    /// The rate is the mean over the three axes (`fs_mean_hz`), its scatter the mean of the
    /// per-axis standard deviations of the per-segment rates (`fs_std_hz`), left out where it
    /// is not a number (it is secondary: the step's corner frequencies still count).
    fn from(analysis: &FrequencyAnalysis) -> Self {
        FrequencyStepSummary {
            mean_sensor_temperature_c: analysis.mean_sensor_temperature_c,
            f3db_hz: analysis.f3db_hz,
            sample_rate_hz: analysis.fs_mean_hz,
            sample_rate_std_hz: Some(analysis.fs_std_hz.iter().sum::<f64>() / 3.0)
                .filter(|s| s.is_finite()),
        }
    }
}

/// One frequency step of a thermal frequency calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalFrequencyStep {
    /// The step's id.
    pub id: String,
    /// The step's values.
    pub summary: FrequencyStepSummary,
    /// Residual `f_3dB − f_3dB(T)` of the thermal model \[Hz\].
    pub f3db_residual_hz: Vector3<f64>,
}

/// The thermal calibration of the AC transfer function (8.1.3).
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalFrequency {
    /// Order of every polynomial.
    pub order: usize,
    /// `f_3dB,x(T), f_3dB,y(T), f_3dB,z(T)` \[Hz\].
    pub f3db_hz: [PolynomialFit; 3],
    /// Mean sample rate over the used steps \[Hz\].
    pub sample_rate_mean_hz: f64,
    /// Sample standard deviation (N − 1) of the sample rate over the used steps \[Hz\]; `None`
    /// with a single step.
    pub sample_rate_std_hz: Option<f64>,
    /// Mean over the used steps of each step's own scatter of the sample rate \[Hz\]; `None`
    /// where no step gives one.
    pub sample_rate_mean_step_std_hz: Option<f64>,
    /// Every used step, in input order.
    pub steps: Vec<ThermalFrequencyStep>,
    /// Inputs left out because they failed.
    pub dropped: Vec<DroppedInput>,
}

/// Fits `f_3dB,i(T)` of order `order` over the frequency steps that succeeded, with the mean
/// and standard deviation of their sample rates.
pub fn thermal_frequency(
    inputs: &[(String, Result<FrequencyStepSummary, String>)],
    order: usize,
) -> Result<ThermalFrequency, EngineError> {
    let (used, dropped, design) = prepare(
        inputs,
        order,
        |s| s.mean_sensor_temperature_c,
        |s| {
            let mut v = s.f3db_hz.to_vec();
            v.push(s.sample_rate_hz);
            v.extend(s.sample_rate_std_hz);
            v
        },
    )?;
    let f3db_hz = fit3(&design, &used, |s| s.f3db_hz);
    let rates: Vec<f64> = used.iter().map(|(_, s)| s.sample_rate_hz).collect();
    let n = rates.len() as f64;
    let sample_rate_mean_hz = rates.iter().sum::<f64>() / n;
    let sample_rate_std_hz = (rates.len() > 1).then(|| {
        (rates
            .iter()
            .map(|r| (r - sample_rate_mean_hz).powi(2))
            .sum::<f64>()
            / (n - 1.0))
            .sqrt()
    });
    let step_stds: Vec<f64> = used
        .iter()
        .filter_map(|(_, s)| s.sample_rate_std_hz)
        .collect();
    let sample_rate_mean_step_std_hz =
        (!step_stds.is_empty()).then(|| step_stds.iter().sum::<f64>() / step_stds.len() as f64);
    let steps = used
        .iter()
        .enumerate()
        .map(|(index, (id, s))| ThermalFrequencyStep {
            id: id.to_string(),
            summary: **s,
            f3db_residual_hz: residuals3(&f3db_hz, index),
        })
        .collect();
    Ok(ThermalFrequency {
        order,
        f3db_hz,
        sample_rate_mean_hz,
        sample_rate_std_hz,
        sample_rate_mean_step_std_hz,
        steps,
        dropped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_to_celsius_is_the_binomial_expansion() {
        // a(τ) = 1 + 2τ + 3τ², τ = (T − 10)/4 ⇒ c = (1 − 5 + 18.75, 0.5 − 3.75, 0.1875).
        let m = scaled_to_celsius(2, 10.0, 4.0);
        let c = m * DVector::from_vec(vec![1.0, 2.0, 3.0]);
        let expected = [1.0 - 5.0 + 18.75, 0.5 - 3.75, 0.1875];
        for (c, e) in c.iter().zip(expected) {
            assert!((c - e).abs() < 1e-14, "{c} vs {e}");
        }
    }

    #[test]
    fn a_polynomial_through_order_plus_one_points_has_no_uncertainty() {
        let fit = fit_polynomial(&[-50.0, 0.0, 60.0], &[1.0, 2.0, 0.5], 2).unwrap();
        assert_eq!(fit.degrees_of_freedom, 0);
        assert!(fit.coefficient_std.is_none() && fit.covariance.is_none());
        assert!(fit.residual_std.is_none());
        assert!(fit.residual_rms < 1e-14);
        assert!((fit.value_at(60.0) - 0.5).abs() < 1e-14);
    }

    #[test]
    fn a_frequency_analysis_is_a_thermal_input() {
        let analysis = FrequencyAnalysis {
            nominal_rate_hz: 10.0,
            segments: Vec::new(),
            fs_hz: [9.9990, 9.9992, 9.9994],
            fs_std_hz: [0.001, 0.002, 0.003],
            fs_mean_hz: 9.9992,
            fs_mean_std_hz: 0.0002,
            f3db_hz: [5.48, 5.37, 5.45],
            corner: crate::engine::frequency::CornerMethod::Crossing,
            plateau_ent: [1000.0; 3],
            mean_sensor_temperature_c: -18.1,
        };
        let summary = FrequencyStepSummary::from(&analysis);
        assert_eq!(summary.mean_sensor_temperature_c, -18.1);
        assert_eq!(summary.f3db_hz, analysis.f3db_hz);
        assert_eq!(summary.sample_rate_hz, 9.9992);
        assert!((summary.sample_rate_std_hz.unwrap() - 0.002).abs() < 1e-15);
        let nan = FrequencyAnalysis {
            fs_std_hz: [f64::NAN; 3],
            ..analysis
        };
        assert_eq!(FrequencyStepSummary::from(&nan).sample_rate_std_hz, None);
    }

    #[test]
    fn a_straight_line_is_known_best_at_its_centre() {
        let t = [-80.0, -40.0, 0.0, 40.0, 80.0];
        let v = [1.0, 2.2, 2.9, 4.1, 5.0];
        let fit = fit_polynomial(&t, &v, 1).unwrap();
        let s = fit.residual_std.unwrap();
        // At the mean temperature the line is the mean of the values: s/√N.
        let centre = fit.value_std_at(0.0).unwrap();
        assert!(
            (centre - s / 5f64.sqrt()).abs() < 1e-14 * s,
            "{centre} vs {}",
            s / 5f64.sqrt()
        );
        // At the ends: s √(1/N + T²/Σ T²) = s √(1/5 + 6400/16000).
        let end = fit.value_std_at(80.0).unwrap();
        assert!((end - s * (0.2f64 + 0.4).sqrt()).abs() < 1e-13 * s);
    }

    #[test]
    fn order_zero_over_one_temperature_is_the_mean() {
        let fit = fit_polynomial(&[20.0, 20.0, 20.0], &[1.0, 2.0, 3.0], 0).unwrap();
        assert!((fit.coefficients[0] - 2.0).abs() < 1e-15);
        let std = fit.coefficient_std.unwrap()[0];
        // s = 1, and the mean of three values has 1/√3 of it.
        assert!((std - 1.0 / 3f64.sqrt()).abs() < 1e-15);
    }
}
