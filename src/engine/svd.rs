//! The SVD every analysis takes, bounded: a matrix that is not finite or does not converge
//! gives none instead of a panic or a hang.

/// Sweeps an SVD may take before it is given up: nalgebra converges in a few dozen for any
/// matrix of the sizes here, and the bound stops one that does not (an SVD left unbounded
/// spins for good on a matrix of 10³⁰⁵-sized values).
pub const MAX_SVD_ITERATIONS: usize = 10_000;

/// The convergence threshold of [`bounded_svd`]: nalgebra's own for `svd`, so that a bounded
/// SVD gives the same bits as an unbounded one wherever that one converges.
pub const SVD_EPSILON: f64 = 5.0 * f64::EPSILON;

/// The SVD of `m`, or `None` where it holds a number that is not finite (nalgebra panics on a
/// NaN) or the iteration does not converge within [`MAX_SVD_ITERATIONS`].
pub fn bounded_svd(
    m: nalgebra::DMatrix<f64>,
) -> Option<nalgebra::linalg::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    m.try_svd(true, true, SVD_EPSILON, MAX_SVD_ITERATIONS)
}
