//! The triangular factor of a linear calibration's least-squares problem, block by block.

use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};
use std::ops::Range;

use super::MAX_TREND_ORDER;
use super::model::{MAX_PARAMS, TimeScale, UsedBlock};
use crate::engine::samples::{Moments, Samples};

/// Condition number of `R` after scaling its columns to unit length (the columns of `R` have
/// the lengths of the design's columns).
pub(super) fn scaled_condition_number(r: &DMatrix<f64>) -> f64 {
    let mut scaled = r.clone();
    for mut col in scaled.column_iter_mut() {
        let norm = col.norm();
        if norm > 0.0 {
            col /= norm;
        } else {
            return f64::INFINITY;
        }
    }
    let sv = scaled.singular_values();
    let max = sv.max();
    let min = sv.min();
    if min > 0.0 { max / min } else { f64::INFINITY }
}

/// One block's share of the least-squares problem: a square matrix `Z` with `ZᵀZ = AᵀA` for
/// the block's rows `A` of the augmented design, and the scatter of its raw data.
pub(super) struct BlockFactor {
    pub(super) z: DMatrix<f64>,
    pub(super) raw_std_ent: Vector3<f64>,
    pub(super) raw_mean_ent: Vector3<f64>,
}

/// Sums over one block in local, centred coordinates: raw output relative to the block's
/// first sample `r = B^r − B^r₀`, and time `s = τ − τ_b` relative to the block's centre.
struct LocalSums {
    n: usize,
    /// Σ r rᵀ.
    rr: Matrix3<f64>,
    /// Σ r s^j, one column per power j.
    rs: [Vector3<f64>; MAX_TREND_ORDER + 1],
    /// Σ s^p for p = 0 … 2·MAX_TREND_ORDER.
    s_powers: [f64; 2 * MAX_TREND_ORDER + 1],
}

/// The triangular factor `R` of the QR decomposition of the augmented design
/// `[B^r, τ⁰ … τⁿ | B^c]` over the used samples (one row per sample), computed block by block
/// as a tall-skinny QR: every block contributes a small factor `Z_b = Q_bᵀ A_b`, the factors
/// are stacked and decomposed by Householder QR, which gives the `R` of the whole design up to
/// row signs. The raw scatter of every block comes out of the same pass.
///
/// Each block's factor is found in local coordinates, raw output relative to its first sample
/// and time relative to its centre, where the columns are nearly orthogonal (condition number
/// near 1 after scaling, against 10⁴ and more in global coordinates): there the Cholesky
/// factor of the scaled Gram matrix is as accurate as a Householder factor at a fraction of
/// the cost (CholeskyQR), and the exact change of basis back to `[B^r, τ⁰ … τⁿ]` is a small
/// matrix product. Within a block of constant field the `B^c` columns are multiples of the `τ⁰`
/// column, so their part of `Z_b` follows from it and their residual is zero. A block whose
/// field varies, or whose local Gram matrix is not positive definite, is decomposed by
/// Householder QR directly.
pub(super) fn block_qr(
    samples: &Samples,
    r_nom: &Matrix3<f64>,
    used: &[UsedBlock],
    time: &TimeScale,
    n_poly: usize,
) -> (DMatrix<f64>, Vec<Vector3<f64>>) {
    let mut stack = FactorStack::new(3 + n_poly + 3, None);
    let mut raw_std = Vec::with_capacity(used.len());
    for block in used {
        let factor = block_factor(
            samples,
            &block.range,
            block.constant_field,
            r_nom,
            time,
            n_poly,
        );
        stack.push(&factor.z);
        raw_std.push(factor.raw_std_ent);
    }
    (stack.finish(), raw_std)
}

/// The factor of one used block: from its local Gram matrix where its field is constant,
/// else (or where that matrix is not positive definite) by Householder QR of its rows.
pub(super) fn block_factor(
    samples: &Samples,
    range: &Range<usize>,
    constant_field: Option<Vector3<f64>>,
    r_nom: &Matrix3<f64>,
    time: &TimeScale,
    n_poly: usize,
) -> BlockFactor {
    constant_field
        .and_then(|f| local_factor(samples, range, time, n_poly, &(r_nom * f)))
        .unwrap_or_else(|| householder_factor(samples, r_nom, range, time, n_poly))
}

/// Block factors stacked row by row; the `R` of the stack is that of the whole design.
/// With a limit, the stack is replaced by its own `R` whenever it grows past the limit, so a
/// design of any length is factored in the memory of the limit.
pub(super) struct FactorStack {
    n_cols: usize,
    fold_rows: Option<usize>,
    rows: Vec<f64>,
    n_rows: usize,
}

impl FactorStack {
    pub(super) fn new(n_cols: usize, fold_rows: Option<usize>) -> Self {
        FactorStack {
            n_cols,
            fold_rows,
            rows: Vec::new(),
            n_rows: 0,
        }
    }

    pub(super) fn push(&mut self, z: &DMatrix<f64>) {
        for row in z.row_iter() {
            self.rows.extend(row.iter());
        }
        self.n_rows += z.nrows();
        if self.fold_rows.is_some_and(|limit| self.n_rows > limit) {
            let r = self.r();
            self.rows.clear();
            for row in r.row_iter() {
                self.rows.extend(row.iter());
            }
            self.n_rows = r.nrows();
        }
    }

    /// The triangular factor of the rows so far.
    fn r(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.n_rows, self.n_cols, &self.rows)
            .qr()
            .unpack_r()
    }

    /// The `n_cols × n_cols` triangular factor of everything pushed, padded with zero rows
    /// where there were fewer rows than columns (so the residual block exists).
    pub(super) fn finish(self) -> DMatrix<f64> {
        let r = self.r();
        if r.nrows() == self.n_cols {
            return r;
        }
        let mut padded = DMatrix::zeros(self.n_cols, self.n_cols);
        padded
            .view_mut((0, 0), (r.nrows(), self.n_cols))
            .copy_from(&r);
        padded
    }
}

fn local_sums(
    samples: &Samples,
    block: &Range<usize>,
    tau_centre: f64,
    time: &TimeScale,
    n_poly: usize,
) -> LocalSums {
    // Dispatch on the trend order so the inner loops have constant bounds and unroll.
    match n_poly {
        1 => local_sums_for::<1>(samples, block, tau_centre, time),
        2 => local_sums_for::<2>(samples, block, tau_centre, time),
        3 => local_sums_for::<3>(samples, block, tau_centre, time),
        _ => local_sums_for::<4>(samples, block, tau_centre, time),
    }
}

fn local_sums_for<const N_POLY: usize>(
    samples: &Samples,
    block: &Range<usize>,
    tau_centre: f64,
    time: &TimeScale,
) -> LocalSums {
    let raw0 = samples.raw_ent[block.start];
    // Σ r rᵀ as its six distinct elements xx, xy, xz, yy, yz, zz.
    let mut rr = [0.0; 6];
    let mut rs = [Vector3::zeros(); MAX_TREND_ORDER + 1];
    let mut s_powers = [0.0; 2 * MAX_TREND_ORDER + 1];
    let raw = &samples.raw_ent[block.clone()];
    let t = &samples.t_s[block.clone()];
    for (v, &t) in raw.iter().zip(t) {
        let r = v - raw0;
        let s = time.scaled(t) - tau_centre;
        rr[0] += r.x * r.x;
        rr[1] += r.x * r.y;
        rr[2] += r.x * r.z;
        rr[3] += r.y * r.y;
        rr[4] += r.y * r.z;
        rr[5] += r.z * r.z;
        let mut power = 1.0;
        for (p, sum) in s_powers.iter_mut().enumerate().take(2 * N_POLY - 1) {
            *sum += power;
            if p < N_POLY {
                rs[p] += r * power;
            }
            power *= s;
        }
    }
    LocalSums {
        n: block.len(),
        rr: Matrix3::new(
            rr[0], rr[1], rr[2], rr[1], rr[3], rr[4], rr[2], rr[4], rr[5],
        ),
        rs,
        s_powers,
    }
}

/// A block's factor from the Cholesky factor of its local Gram matrix; `None` where that
/// matrix is not numerically positive definite.
pub(super) fn local_factor(
    samples: &Samples,
    block: &Range<usize>,
    time: &TimeScale,
    n_poly: usize,
    bc: &Vector3<f64>,
) -> Option<BlockFactor> {
    let n_params = 3 + n_poly;
    let n_cols = n_params + 3;
    let tau_centre =
        0.5 * (time.scaled(samples.t_s[block.start]) + time.scaled(samples.t_s[block.end - 1]));
    let sums = local_sums(samples, block, tau_centre, time, n_poly);

    let n = sums.n as f64;
    let raw_mean = sums.rs[0] / n;
    let raw_std_ent = if sums.n > 1 {
        Vector3::from_fn(|a, _| {
            ((sums.rr[(a, a)] - n * raw_mean[a] * raw_mean[a]) / (n - 1.0))
                .max(0.0)
                .sqrt()
        })
    } else {
        Vector3::zeros()
    };

    // Gram matrix of the local columns [r, s⁰ … sⁿ], padded to the largest design with unit
    // columns orthogonal to everything, so all the small matrices have a fixed size; the
    // padding only adds zero rows to the used columns of the factor.
    let used_column = |a: usize| a < n_params;
    let gram = SMatrix::<f64, MAX_PARAMS, MAX_PARAMS>::from_fn(|a, b| {
        if !(used_column(a) && used_column(b)) {
            return if a == b { 1.0 } else { 0.0 };
        }
        match (a < 3, b < 3) {
            (true, true) => sums.rr[(a, b)],
            (true, false) => sums.rs[b - 3][a],
            (false, true) => sums.rs[a - 3][b],
            (false, false) => sums.s_powers[(a - 3) + (b - 3)],
        }
    });
    let scale = SVector::<f64, MAX_PARAMS>::from_fn(|a, _| gram[(a, a)].sqrt());
    if scale.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
        return None;
    }
    let scaled = SMatrix::<f64, MAX_PARAMS, MAX_PARAMS>::from_fn(|a, b| {
        gram[(a, b)] / (scale[a] * scale[b])
    });
    let mut r_local = scaled.cholesky()?.l().transpose();
    for (b, d) in scale.iter().enumerate() {
        r_local.column_mut(b).scale_mut(*d);
    }
    let diagonal_ok = (0..n_params).all(|a| r_local[(a, a)].abs() > 1e-9 * scale[a]);
    if !diagonal_ok {
        return None;
    }

    // Back to global columns: B^r = r + B^r₀·s⁰ and τ^k = Σ_j C(k, j) τ_b^(k−j) s^j.
    let raw0 = samples.raw_ent[block.start];
    let mut basis = SMatrix::<f64, MAX_PARAMS, MAX_PARAMS>::identity();
    for a in 0..3 {
        basis[(3, a)] = raw0[a];
    }
    for k in 0..n_poly {
        for j in 0..=k {
            basis[(3 + j, 3 + k)] = binomial(k, j) * tau_centre.powi((k - j) as i32);
        }
    }
    let z_params = r_local * basis;
    let z = DMatrix::from_fn(n_params, n_cols, |row, col| {
        if col < n_params {
            z_params[(row, col)]
        } else {
            r_local[(row, 3)] * bc[col - n_params]
        }
    });
    Some(BlockFactor {
        z,
        raw_std_ent,
        raw_mean_ent: raw0 + raw_mean,
    })
}

/// A block's factor by Householder QR of its rows of the augmented design.
pub(super) fn householder_factor(
    samples: &Samples,
    r_nom: &Matrix3<f64>,
    block: &Range<usize>,
    time: &TimeScale,
    n_poly: usize,
) -> BlockFactor {
    let n_params = 3 + n_poly;
    let n_cols = n_params + 3;
    let mut a = DMatrix::<f64>::zeros(block.len(), n_cols);
    for (row, i) in block.clone().enumerate() {
        let raw = samples.raw_ent[i];
        let bc = r_nom * samples.field_nt[i];
        let tau = time.scaled(samples.t_s[i]);
        let mut power = 1.0;
        for k in 0..n_poly {
            a[(row, 3 + k)] = power;
            power *= tau;
        }
        for axis in 0..3 {
            a[(row, axis)] = raw[axis];
            a[(row, n_params + axis)] = bc[axis];
        }
    }
    let moments = Moments::of(&samples.raw_ent[block.clone()]);
    BlockFactor {
        z: a.qr().unpack_r(),
        raw_std_ent: moments.std(),
        raw_mean_ent: moments.mean(),
    }
}

pub(super) fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}
