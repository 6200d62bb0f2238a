//! The covariance time update of MODEL.md §17, P⁻ ← A_d P⁺ A_dᵀ + Q_d, and the array
//! helpers of the filter's kernels.
//!
//! Matrices are column arrays (`[[T; 6]; C]`, column j = `m[j]`, nalgebra's own layout),
//! and every kernel is written as 6-long column updates (`col += a · s`), which LLVM
//! turns into packed arithmetic: no nalgebra generics on the per-tick path.
//!
//! A P Aᵀ of a symmetric P is computed as its upper triangle and mirrored, so P⁻ is
//! exactly symmetric (rounding would leave it asymmetric by ~1e-16 a tick, which would
//! accumulate into the gate's P⁻_ii over a long run).
//!
//! A_d of MODEL.md §17 has exact zeros the kernels skip when they are there ([`Zeros`]):
//! A_d = [[F, G], [0, D]] with the bias block D diagonal (b_p and b_r depend on
//! themselves only), and A_d's ψ column is e_ψ (at x = 0 nothing depends on ψ); R is
//! diagonal. A skipped term adds an exact zero (a unit term, an exact copy) in the dense
//! sum, whose order is kept, so both paths give the same values.
use crate::real::Real;

/// A 6 × C matrix as its C columns.
pub(super) type Cols<T, const C: usize> = [[T; 6]; C];

/// The exact zeros of A_d and R that the kernels may skip, found at construction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Zeros {
    /// A_d's rows 4–5 are diagonal and its column 1 (ψ) is e_ψ.
    pub a: bool,
    /// R is diagonal.
    pub r: bool,
}

impl Zeros {
    /// Which of the zeros `a` (column arrays) and `r` have.
    pub(super) fn of<T: Real>(a: &Cols<T, 6>, r: &nalgebra::Matrix4<T>) -> Self {
        let (zero, one) = (T::zero(), T::one());
        let bias = (0..6).all(|j| (4..6).all(|i| i == j || a[j][i] == zero));
        let psi = (0..6).all(|i| a[1][i] == if i == 1 { one } else { zero });
        let r_diag = (0..4).all(|j| (0..4).all(|i| i == j || r[(i, j)] == zero));
        Self {
            a: bias && psi,
            r: r_diag,
        }
    }
}

/// A P Aᵀ + Q of a symmetric P (`sparse`: [`Zeros::a`] holds for A).
#[inline(always)]
pub(super) fn propagate<T: Real>(
    a: &Cols<T, 6>,
    p: &Cols<T, 6>,
    q: &Cols<T, 6>,
    sparse: bool,
) -> Cols<T, 6> {
    if sparse {
        propagate_in::<T, true>(a, p, q)
    } else {
        propagate_in::<T, false>(a, p, q)
    }
}

/// [`propagate`], skipping [`Zeros::a`]'s zeros if `SPARSE`.
#[inline(always)]
fn propagate_in<T: Real, const SPARSE: bool>(
    a: &Cols<T, 6>,
    p: &Cols<T, 6>,
    q: &Cols<T, 6>,
) -> Cols<T, 6> {
    // A P, column j = Σ_m A[:, m] P[m, j] (sparse: rows 0..4 so, rows 4..6 A_ii P[i, j])
    let mut ap = [[T::zero(); 6]; 6];
    for (apj, pj) in ap.iter_mut().zip(p) {
        let mut col = [T::zero(); 6];
        for m in 0..6 {
            if !SPARSE {
                axpy(&mut col, &a[m], pj[m]);
            } else if m == 1 {
                col[1] += pj[1];
            } else {
                axpy(head::<T, 4>(&mut col), a[m].first_chunk().unwrap(), pj[m]);
            }
        }
        if SPARSE {
            col[4] = a[4][4] * pj[4];
            col[5] = a[5][5] * pj[5];
        }
        *apj = col;
    }
    // (A P) Aᵀ + Q, column j = Q[:, j] + Σ_m (A P)[:, m] A[j, m], upper triangle: rows
    // 0..4 for j < 4, all for j = 4, 5
    let mut out = [[T::zero(); 6]; 6];
    for (j, (outj, qj)) in out.iter_mut().zip(q).enumerate() {
        let mut col = *qj;
        if SPARSE && j >= 4 {
            axpy(&mut col, &ap[j], a[j][j]);
            *outj = col;
            continue;
        }
        for m in 0..6 {
            if SPARSE && m == 1 {
                if j == 1 {
                    axpy(
                        head::<T, 4>(&mut col),
                        ap[1].first_chunk().unwrap(),
                        T::one(),
                    );
                }
            } else if j < 4 {
                axpy(
                    head::<T, 4>(&mut col),
                    ap[m].first_chunk().unwrap(),
                    a[m][j],
                );
            } else {
                axpy(&mut col, &ap[m], a[m][j]);
            }
        }
        *outj = col;
    }
    mirror_upper(&mut out);
    out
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
        for (a, &v) in acc.iter_mut().zip(col) {
            *a += v * T::zero();
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + (acc[4] + acc[5]) == T::zero()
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
