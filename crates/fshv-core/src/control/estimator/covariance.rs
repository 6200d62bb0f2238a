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
use crate::error::{Error, Result};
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

/// The filter's P in two slots: a kernel writes the next P into the spare slot, which
/// becomes the current one only once nothing can fail, so that an error leaves P as it
/// was without the commit copying P's 288 bytes (about 2 % of a realistic run, in
/// `memcpy`). Equal, and printed, by the current slot alone: the spare one holds nothing.
#[derive(Clone, Copy)]
pub(super) struct Slots<T> {
    slot: [Cols<T, 6>; 2],
    /// The current slot is the second one.
    second: bool,
}

impl<T: Real> Slots<T> {
    pub(super) fn new(p: &Cols<T, 6>) -> Self {
        Self {
            slot: [*p; 2],
            second: false,
        }
    }

    /// The current P.
    #[inline(always)]
    pub(super) fn get(&self) -> &Cols<T, 6> {
        &self.slot[usize::from(self.second)]
    }

    /// The current P, and the spare slot to write the next one into.
    #[inline(always)]
    pub(super) fn split(&mut self) -> (&Cols<T, 6>, &mut Cols<T, 6>) {
        let [a, b] = &mut self.slot;
        if self.second {
            (b, a)
        } else {
            (a, b)
        }
    }

    /// The spare slot (written by [`split`](Self::split)'s caller) becomes the current P.
    #[inline(always)]
    pub(super) fn commit(&mut self) {
        self.second = !self.second;
    }

    /// The current P as a matrix.
    pub(super) fn matrix(&self) -> nalgebra::Matrix6<T> {
        nalgebra::Matrix6::from_data(nalgebra::ArrayStorage(*self.get()))
    }

    /// P := `p`.
    pub(super) fn set(&mut self, p: &Cols<T, 6>) {
        self.slot[usize::from(self.second)] = *p;
    }
}

impl<T: Real> core::fmt::Debug for Slots<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        self.get().fmt(f)
    }
}

impl<T: Real> PartialEq for Slots<T> {
    fn eq(&self, other: &Self) -> bool {
        self.get() == other.get()
    }
}

/// `out` := A P Aᵀ + Q of a symmetric P (`sparse`: [`Zeros::a`] holds for A).
#[inline(always)]
pub(super) fn propagate<T: Real>(
    a: &Cols<T, 6>,
    p: &Cols<T, 6>,
    q: &Cols<T, 6>,
    sparse: bool,
    out: &mut Cols<T, 6>,
) {
    if sparse {
        propagate_in::<T, true>(a, p, q, out)
    } else {
        propagate_dense(a, p, q, out)
    }
}

/// [`propagate`] of an A_d without [`Zeros::a`]'s zeros (hand-typed constants), out of
/// line: the tick's code keeps to the path it takes.
#[cold]
#[inline(never)]
fn propagate_dense<T: Real>(a: &Cols<T, 6>, p: &Cols<T, 6>, q: &Cols<T, 6>, out: &mut Cols<T, 6>) {
    propagate_in::<T, false>(a, p, q, out)
}

/// [`propagate`], skipping [`Zeros::a`]'s zeros if `SPARSE`.
#[inline(always)]
fn propagate_in<T: Real, const SPARSE: bool>(
    a: &Cols<T, 6>,
    p: &Cols<T, 6>,
    q: &Cols<T, 6>,
    dst: &mut Cols<T, 6>,
) {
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
    symmetric_from_upper(&out, dst)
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

/// `out` := the symmetric matrix of `m`'s upper triangle (m_ij for i ≤ j; the lower one
/// is not read). Each column is gathered whole from the scalars it needs and then written
/// whole: scalars written into columns that are next read as vectors would stall those
/// loads (a load spanning several smaller stores is not forwarded from them). Written in
/// place, not returned: a returned P was built on the stack and then copied (`memcpy`).
#[inline(always)]
pub(super) fn symmetric_from_upper<T: Real>(m: &Cols<T, 6>, out: &mut Cols<T, 6>) {
    for (j, dst) in out.iter_mut().enumerate() {
        let mut col = m[j];
        for (i, v) in col.iter_mut().enumerate().skip(j + 1) {
            *v = m[i][j];
        }
        *dst = col;
    }
}

/// Whether every entry is finite. Their sum is finite if they are, save when it
/// overflows; only then (or when one is not) are they looked at one by one.
#[inline(always)]
pub(super) fn all_finite<T: Real, const C: usize>(m: &[[T; 6]; C]) -> bool {
    let mut acc = m[0];
    for col in &m[1..] {
        for i in 0..6 {
            acc[i] += col[i];
        }
    }
    let sum = (acc[0] + acc[1]) + (acc[2] + acc[3]) + (acc[4] + acc[5]);
    sum.is_finite() || each_finite(m.as_flattened())
}

#[cold]
#[inline(never)]
fn each_finite<T: Real>(v: &[T]) -> bool {
    v.iter().all(|x| x.is_finite())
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

#[inline(always)]
pub(super) fn check_state<T: Real>(x: &[T; 6]) -> Result<()> {
    if all_finite(&[*x]) {
        Ok(())
    } else {
        Err(first_non_finite("estimator state (overflowed)", x))
    }
}

#[inline(always)]
pub(super) fn check_covariance<T: Real>(p: &Cols<T, 6>) -> Result<()> {
    if all_finite(p) {
        Ok(())
    } else {
        Err(first_non_finite(
            "estimator covariance (overflowed)",
            p.as_flattened(),
        ))
    }
}

/// The `NonFinite` error of the first entry of `v` that is not finite (`v` has one).
#[cold]
pub(super) fn first_non_finite<T: Real>(field: &'static str, v: &[T]) -> Error {
    let bad = v
        .iter()
        .copied()
        .find(|x| !x.is_finite())
        .unwrap_or(T::zero());
    Error::NonFinite {
        field,
        value: crate::real::to_f64(bad),
    }
}
