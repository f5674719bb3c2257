//! A polynomial in temperature: its fit on centred and scaled temperature by an SVD, carried
//! over to ascending powers of T in °C with its covariance, and the inputs a fit takes or drops.

use super::MAX_THERMAL_ORDER;
use crate::engine::EngineError;
use crate::engine::limits::thermal_min_inputs;
use nalgebra::{DMatrix, DVector, Vector3};

/// A design whose singular values span more than this ratio (in scaled temperature, where a
/// well spread set of temperatures gives 1 to 10 even at order 5) is treated as singular: the
/// temperatures do not separate the powers.
pub const MAX_THERMAL_CONDITION: f64 = 1e8;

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
pub(super) const SAME_TEMPERATURE_RELATIVE: f64 = 1e-9;

pub(super) fn same_temperature(a: f64, b: f64) -> bool {
    (a - b).abs() <= SAME_TEMPERATURE_RELATIVE * a.abs().max(b.abs()).max(1.0)
}

pub(super) fn check_order(order: usize) -> Result<(), EngineError> {
    if order > MAX_THERMAL_ORDER {
        return Err(EngineError::InvalidArgument(format!(
            "thermal polynomial order {order} is not supported: use 0 to {MAX_THERMAL_ORDER}"
        )));
    }
    Ok(())
}

/// The factored design of one set of temperatures, shared by every quantity fitted over
/// them.
pub(super) struct ThermalDesign {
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
        let Some(svd) = crate::engine::bounded_svd(a.clone()) else {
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

    pub(super) fn fit(&self, values: &[f64]) -> PolynomialFit {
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

pub(super) fn binomial(n: usize, k: usize) -> f64 {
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
pub(super) type Prepared<'a, T> = (Vec<(&'a str, &'a T)>, Vec<DroppedInput>, ThermalDesign);

/// Splits inputs into the usable ones and the dropped ones, checks the order and that every
/// usable input's temperature and values are finite, and factors the design.
pub(super) fn prepare<T>(
    inputs: &[(String, Result<T, String>)],
    order: usize,
    temperature_c: impl Fn(&str, &T) -> f64,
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
        if !temperature_c(id, input).is_finite() {
            return Err(EngineError::NonFinite(format!(
                "the mean temperature of step {id}"
            )));
        }
        if values(input).iter().any(|v| !v.is_finite()) {
            return Err(EngineError::NonFinite(format!("the result of step {id}")));
        }
    }
    let temperatures: Vec<f64> = used.iter().map(|(id, x)| temperature_c(id, x)).collect();
    let design = ThermalDesign::new(&temperatures, order, &dropped)?;
    Ok((used, dropped, design))
}

/// Fits one polynomial per component of a vector-valued quantity.
pub(super) fn fit3<T>(
    design: &ThermalDesign,
    used: &[(&str, &T)],
    value: impl Fn(&T) -> [f64; 3],
) -> [PolynomialFit; 3] {
    [0, 1, 2].map(|axis| {
        let values: Vec<f64> = used.iter().map(|(_, x)| value(x)[axis]).collect();
        design.fit(&values)
    })
}

pub(super) fn residuals3(fits: &[PolynomialFit; 3], index: usize) -> Vector3<f64> {
    Vector3::from_fn(|axis, _| fits[axis].residuals[index])
}
