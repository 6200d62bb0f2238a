//! The covariance time update of MODEL.md §17, P⁻ ← A_d P⁺ A_dᵀ + Q_d, and the array
//! helpers of the filter's kernels.
//!
//! Matrices are column arrays (`[[T; 6]; C]`, column j = `m[j]`, nalgebra's own layout),
//! and every kernel is written as 6-long column updates (`col += a · s`), which LLVM
//! turns into packed arithmetic: no nalgebra generics on the per-tick path.
//!
//! A P Aᵀ of a symmetric P is computed as its upper triangle and mirrored, so P⁻ is
//! exactly symmetric (rounding would leave it asymmetric by ~1e-16 a tick, which would
//! accumulate into the gate's P⁻_ii over a long run). A_d of MODEL.md §17 is block upper
//! triangular, A_d = [[F, G], [0, D]] with the bias block D diagonal (b_p and b_r depend
//! on themselves only): then the rows and terms of D's zeros are skipped. Skipped terms
//! add exact zeros in the dense sum, so both paths give the same bits.
use crate::real::Real;

/// A 6 × C matrix as its C columns.
pub(super) type Cols<T, const C: usize> = [[T; 6]; C];

/// Whether rows 4 and 5 of `a` (column arrays) are diagonal: b_p, b_r driven by
/// themselves only, as A_d = e^{A_c T_s} has them.
pub(super) fn bias_block_diagonal<T: Real>(a: &Cols<T, 6>) -> bool {
    (0..6).all(|j| (4..6).all(|i| i == j || a[j][i] == T::zero()))
}

/// A P Aᵀ + Q of a symmetric P (`bias_diagonal`: [`bias_block_diagonal`] holds for A),
/// into `out`.
pub(super) fn propagate<T: Real>(
    a: &Cols<T, 6>,
    p: &Cols<T, 6>,
    q: &Cols<T, 6>,
    bias_diagonal: bool,
    out: &mut Cols<T, 6>,
) {
    if bias_diagonal {
        propagate_rows::<T, 4>(a, p, q, out)
    } else {
        propagate_rows::<T, 6>(a, p, q, out)
    }
}

/// [`propagate`] with rows N.. of A diagonal (N = 6: A dense).
#[inline(always)]
fn propagate_rows<T: Real, const N: usize>(
    a: &Cols<T, 6>,
    p: &Cols<T, 6>,
    q: &Cols<T, 6>,
    out: &mut Cols<T, 6>,
) {
    // A P, column j = Σ_m A[:, m] P[m, j]; its rows N.. are A_ii P[i, j]
    let mut ap = [[T::zero(); 6]; 6];
    for (apj, pj) in ap.iter_mut().zip(p) {
        let top = head::<T, N>(apj);
        for (am, &s) in a.iter().zip(pj) {
            axpy(top, am.first_chunk().unwrap(), s);
        }
        for i in N..6 {
            apj[i] = a[i][i] * pj[i];
        }
    }
    // (A P) Aᵀ + Q, column j = Q[:, j] + Σ_m (A P)[:, m] A[j, m], upper triangle: rows
    // 0..4 for j < 4, all for j = 4, 5
    *out = *q;
    for j in 0..4 {
        for m in 0..6 {
            axpy(
                head::<T, 4>(&mut out[j]),
                ap[m].first_chunk().unwrap(),
                a[m][j],
            );
        }
    }
    for j in 4..6 {
        let terms = if j < N { 0..6 } else { j..j + 1 };
        for m in terms {
            axpy(&mut out[j], &ap[m], a[m][j]);
        }
    }
    mirror_upper(out);
}

/// y += a · s, entry by entry (packed by LLVM). With −s it is y −= a · s to the bit.
#[inline(always)]
pub(super) fn axpy<T: Real, const N: usize>(y: &mut [T; N], a: &[T; N], s: T) {
    for i in 0..N {
        y[i] += a[i] * s;
    }
}

/// The first N entries of a column.
#[inline(always)]
pub(super) fn head<T, const N: usize>(v: &mut [T; 6]) -> &mut [T; N] {
    v.first_chunk_mut().unwrap()
}

/// Copies the upper triangle into the lower (m_ij = m_ji for i > j).
#[inline(always)]
pub(super) fn mirror_upper<T: Real>(m: &mut Cols<T, 6>) {
    for i in 1..6 {
        let (left, right) = m.split_at_mut(i);
        for (j, col) in left.iter_mut().enumerate() {
            col[i] = right[0][j];
        }
    }
}

/// Whether every entry is finite (x · 0 is 0 for a finite x, NaN otherwise; six
/// independent sums, no branch per entry).
#[inline(always)]
pub(super) fn all_finite<T: Real, const C: usize>(m: &[[T; 6]; C]) -> bool {
    let mut acc = [T::zero(); 6];
    for col in m {
        for i in 0..6 {
            acc[i] += col[i] * T::zero();
        }
    }
    acc.iter().all(|&v| v == T::zero())
}

/// max |a_ij − b_ij| (both finite).
#[inline(always)]
pub(super) fn max_abs_diff<T: Real>(a: &Cols<T, 6>, b: &Cols<T, 6>) -> T {
    let mut worst = [T::zero(); 6];
    for (ac, bc) in a.iter().zip(b) {
        for i in 0..6 {
            let d = (ac[i] - bc[i]).abs();
            worst[i] = if d > worst[i] { d } else { worst[i] };
        }
    }
    worst
        .into_iter()
        .fold(T::zero(), |w, d| if d > w { d } else { w })
}
