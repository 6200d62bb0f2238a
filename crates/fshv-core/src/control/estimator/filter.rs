//! The correction of MODEL.md §17 with §18's gate, on column arrays
//! ([`Cols`](super::covariance::Cols)).
//!
//! A channel left out of 𝒦 is made inert instead of removed: its row and column of
//! S = H P⁻ Hᵀ + R become those of the identity and its column of P⁻Hᵀ and its
//! innovation become zero. Up to a permutation S is then block-diagonal, diag(S_𝒦, I), so
//! K = P⁻Hᵀ S⁻¹ is the kept-subset gain P⁻H_𝒦ᵀ S_𝒦⁻¹ in the kept columns and exact zeros
//! in the others; with those zeros K H = K_𝒦 H_𝒦 and K R Kᵀ = K_𝒦 R_𝒦 K_𝒦ᵀ, so the
//! Joseph update is the subset formula as well. No heap, no branch on |𝒦|.
use super::covariance::{axpy, head, mirror_upper, Cols};
use crate::error::{Error, Result};
use crate::real::{to_f64, wrap_pi, Real};
use nalgebra::{Matrix4, Vector4};

/// Lower Cholesky factor of a symmetric 4×4 matrix; `Err` with the first pivot that is
/// not positive (or not finite).
#[inline(always)]
pub(super) fn cholesky4<T: Real>(s: &Matrix4<T>) -> core::result::Result<Matrix4<T>, T> {
    let mut l = Matrix4::zeros();
    for j in 0..4 {
        let mut d = s[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if d <= T::zero() || !d.is_finite() {
            return Err(d);
        }
        let ljj = d.sqrt();
        l[(j, j)] = ljj;
        for i in j + 1..4 {
            let mut v = s[(i, j)];
            for k in 0..j {
                v -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = v / ljj;
        }
    }
    Ok(l)
}

/// K = P Hᵀ S⁻¹, S = H P Hᵀ + R (channels not `kept` inert), as 4 columns.
///
/// With S = L Lᵀ: Y Lᵀ = P Hᵀ, then K L = Y, each a triangular solve whose unknowns are
/// whole 6-long columns (the four pivots inverted once).
#[inline(always)]
pub(super) fn gain<T: Real>(p: &Cols<T, 6>, r: &Matrix4<T>, kept: [bool; 4]) -> Result<Cols<T, 4>> {
    let mut s = Matrix4::from_fn(|i, j| p[j][i] + r[(i, j)]);
    let mut k: Cols<T, 4> = [p[0], p[1], p[2], p[3]]; // P Hᵀ (P symmetric)
    for i in 0..4 {
        if !kept[i] {
            s.fill_row(i, T::zero());
            s.fill_column(i, T::zero());
            s[(i, i)] = T::one();
            k[i] = [T::zero(); 6];
        }
    }
    let l = cholesky4(&s).map_err(|pivot| {
        Error::singular(
            "estimator innovation covariance H P Hᵀ + R (not positive definite; the value is its failed Cholesky pivot)",
            to_f64(pivot),
        )
    })?;
    let inv: [T; 4] = core::array::from_fn(|i| T::one() / l[(i, i)]);
    for c in 0..4 {
        for m in 0..c {
            let y = k[m];
            axpy(&mut k[c], &y, -l[(c, m)]);
        }
        k[c] = k[c].map(|v| v * inv[c]);
    }
    for c in (0..4).rev() {
        for m in c + 1..4 {
            let y = k[m];
            axpy(&mut k[c], &y, -l[(m, c)]);
        }
        k[c] = k[c].map(|v| v * inv[c]);
    }
    Ok(k)
}

/// x + K ν.
#[inline(always)]
pub(super) fn add_gain<T: Real>(x: &[T; 6], k: &Cols<T, 4>, nu: &Vector4<T>) -> [T; 6] {
    let mut out = *x;
    for i in 0..6 {
        out[i] += k[0][i] * nu[0] + k[1][i] * nu[1] + k[2][i] * nu[2] + k[3][i] * nu[3];
    }
    out
}

/// §18's gate of one tick: the innovations ν = y − H x (heading wrapped) of the channels
/// kept (a sample not finite is left out first, then one with ν_i² / (P_ii + R_ii) >
/// gate), zero for the others.
#[inline(always)]
pub(super) fn innovations<T: Real>(
    x: &[T; 6],
    p: &Cols<T, 6>,
    r: &Matrix4<T>,
    y: &[T; 4],
    gate: T,
) -> (Vector4<T>, [bool; 4]) {
    let mut nu = Vector4::zeros();
    let mut kept = [false; 4];
    for i in 0..4 {
        if !y[i].is_finite() {
            continue;
        }
        let mut v = y[i] - x[i];
        // |v| < 7π/8 wraps to itself (floor((v + π) / 2π) = 0, exactly): no floor then
        if i == 1 && v.abs() >= T::pi() - T::frac_pi_8() {
            v = wrap_pi(v);
        }
        // Never NaN (P_ii + R_ii > 0): an innovation that overflowed to ∞ is kept only
        // with the gate off (∞ ≤ ∞), and then refused as an overflowed state.
        if v * v / (p[i][i] + r[(i, i)]) <= gate {
            kept[i] = true;
            nu[i] = v;
        }
    }
    (nu, kept)
}

/// The Joseph form P⁺ = (I − K H) P (I − K H)ᵀ + K R Kᵀ of a symmetric P, its upper
/// triangle computed and mirrored (P⁺ exactly symmetric); `r_diagonal`: R is
/// ([`Zeros::r`](super::covariance::Zeros::r)).
///
/// H = [I₄ 0] picks rows, so the congruence needs no 6×6 product: M = (I − K H) P =
/// P − K P₀:₄,: and M (I − K H)ᵀ = M − M:,₀:₄ Kᵀ; the two terms are summed as Joseph's
/// (a congruence plus K R Kᵀ).
#[inline(always)]
pub(super) fn joseph<T: Real>(
    p: &Cols<T, 6>,
    k: &Cols<T, 4>,
    r: &Matrix4<T>,
    r_diagonal: bool,
) -> Cols<T, 6> {
    if r_diagonal {
        joseph_in::<T, true>(p, k, r)
    } else {
        joseph_in::<T, false>(p, k, r)
    }
}

/// [`joseph`], K R as K's columns times R_cc if `R_DIAGONAL`.
#[inline(always)]
fn joseph_in<T: Real, const R_DIAGONAL: bool>(
    p: &Cols<T, 6>,
    k: &Cols<T, 4>,
    r: &Matrix4<T>,
) -> Cols<T, 6> {
    let mut m = [[T::zero(); 6]; 6];
    for (mj, pj) in m.iter_mut().zip(p) {
        let mut col = *pj;
        for c in 0..4 {
            axpy(&mut col, &k[c], -pj[c]);
        }
        *mj = col;
    }
    // K R, column c = Σ_d K[:, d] R[d, c] (R diagonal: K[:, c] R_cc, the same value)
    let mut kr = [[T::zero(); 6]; 4];
    for (c, krc) in kr.iter_mut().enumerate() {
        if R_DIAGONAL {
            *krc = k[c].map(|v| v * r[(c, c)]);
            continue;
        }
        for d in 0..4 {
            axpy(krc, &k[d], r[(d, c)]);
        }
    }
    // column j, rows 0..=j (rows 0..4 for j < 4, all for j = 4, 5)
    #[inline(always)]
    fn column<T: Real, const N: usize>(
        m: &Cols<T, 6>,
        k: &Cols<T, 4>,
        kr: &Cols<T, 4>,
        j: usize,
    ) -> [T; 6] {
        let top = |c: &[T; 6]| -> [T; N] { *c.first_chunk().unwrap() };
        let (mut congruence, mut krk) = (top(&m[j]), [T::zero(); N]);
        for c in 0..4 {
            axpy(&mut congruence, &top(&m[c]), -k[c][j]);
            axpy(&mut krk, &top(&kr[c]), k[c][j]);
        }
        axpy(&mut congruence, &krk, T::one());
        let mut col = m[j];
        *head::<T, N>(&mut col) = congruence;
        col
    }
    let mut out = [[T::zero(); 6]; 6];
    for (j, outj) in out.iter_mut().enumerate() {
        *outj = if j < 4 {
            column::<T, 4>(&m, k, &kr, j)
        } else {
            column::<T, 6>(&m, k, &kr, j)
        };
    }
    mirror_upper(&mut out);
    out
}
