//! The correction of MODEL.md §17 with §18's gate, on column arrays
//! ([`Cols`]).
//!
//! A channel left out of 𝒦 is made inert instead of removed: its row and column of
//! S = H P⁻ Hᵀ + R become those of the identity and its column of P⁻Hᵀ and its
//! innovation become zero. Up to a permutation S is then block-diagonal, diag(S_𝒦, I), so
//! K = P⁻Hᵀ S⁻¹ is the kept-subset gain P⁻H_𝒦ᵀ S_𝒦⁻¹ in the kept columns and exact zeros
//! in the others; with those zeros K H = K_𝒦 H_𝒦 and K R Kᵀ = K_𝒦 R_𝒦 K_𝒦ᵀ, so the
//! Joseph update is the subset formula as well. No heap, no branch on |𝒦|.
use super::covariance::{axpy, head, symmetric_from_upper, Cols};
use crate::error::{Error, Result};
use crate::real::{c, to_f64, wrap_pi, Real};
use nalgebra::{Matrix4, Vector4};

/// S⁻¹ of a symmetric positive definite 4×4 S, by its 2×2 blocks S = [[A, B], [Bᵀ, D]]:
/// with W = A⁻¹B and the Schur complement Z = D − BᵀW,
/// S⁻¹ = [[A⁻¹ + W Z⁻¹ Wᵀ, −W Z⁻¹], [−Z⁻¹Wᵀ, Z⁻¹]], the 2×2 inverses by their
/// determinants: two divisions deep, where a Cholesky solve chains four square roots
/// and eight divisions. S is positive definite iff A₀₀, det A, Z₀₀ and det Z are (its
/// Cholesky pivots are A₀₀, det A / A₀₀, Z₀₀, det Z / Z₀₀); `Err` with the first pivot
/// that is not positive (or not finite). Column arrays; exactly symmetric.
#[inline(always)]
pub(super) fn spd_inverse4<T: Real>(s: &[[T; 4]; 4]) -> core::result::Result<[[T; 4]; 4], T> {
    let inv2 = |a: T, b: T, d: T| {
        let det = a * d - b * b;
        let f = T::one() / det;
        (det, [[d * f, -b * f], [-b * f, a * f]])
    };
    let (det_a, ai) = inv2(s[0][0], s[1][0], s[1][1]);
    let b = [[s[2][0], s[2][1]], [s[3][0], s[3][1]]]; // B's columns
                                                      // W = A⁻¹B (columns), then Z = D − BᵀW
    let w_ = |i: usize, j: usize| ai[0][i] * b[j][0] + ai[1][i] * b[j][1];
    let w = [[w_(0, 0), w_(1, 0)], [w_(0, 1), w_(1, 1)]];
    let z = |i: usize, j: usize| s[2 + j][2 + i] - (b[i][0] * w[j][0] + b[i][1] * w[j][1]);
    let (z00, z01, z11) = (z(0, 0), z(0, 1), z(1, 1));
    let (det_z, zi) = inv2(z00, z01, z11);
    let positive = |v: T| v > T::zero() && v < c::<T>(f64::INFINITY);
    if !(positive(s[0][0]) && positive(det_a) && positive(z00) && positive(det_z)) {
        let pivots = [s[0][0], det_a / s[0][0], z00, det_z / z00];
        return Err(pivots.into_iter().find(|&v| !positive(v)).unwrap_or(det_z));
    }
    // V = W Z⁻¹; the top-left block A⁻¹ + V Wᵀ, its upper triangle mirrored
    let v_ = |i: usize, j: usize| w[0][i] * zi[j][0] + w[1][i] * zi[j][1];
    let v = [[v_(0, 0), v_(1, 0)], [v_(0, 1), v_(1, 1)]];
    let tl = |i: usize, j: usize| ai[j][i] + (v[0][i] * w[0][j] + v[1][i] * w[1][j]);
    let (t00, t01, t11) = (tl(0, 0), tl(0, 1), tl(1, 1));
    Ok([
        [t00, t01, -v[0][0], -v[1][0]],
        [t01, t11, -v[0][1], -v[1][1]],
        [-v[0][0], -v[0][1], zi[0][0], zi[0][1]],
        [-v[1][0], -v[1][1], zi[1][0], zi[1][1]],
    ])
}

/// K = P Hᵀ S⁻¹, S = H P Hᵀ + R (channels not `kept` inert), as 4 columns: column c is
/// Σ_d (P Hᵀ):,d (S⁻¹)_dc, all four at once ([`spd_inverse4`]).
#[inline(always)]
pub(super) fn gain<T: Real>(p: &Cols<T, 6>, r: &Matrix4<T>, kept: [bool; 4]) -> Result<Cols<T, 4>> {
    let r = &r.data.0;
    let mut s = [[T::zero(); 4]; 4];
    for (sj, (pj, rj)) in s.iter_mut().zip(p.iter().zip(r)) {
        for i in 0..4 {
            sj[i] = pj[i] + rj[i];
        }
    }
    let mut ph: Cols<T, 4> = [p[0], p[1], p[2], p[3]]; // P Hᵀ (P symmetric)
    if kept != [true; 4] {
        for i in (0..4).filter(|&i| !kept[i]) {
            for (j, sj) in s.iter_mut().enumerate() {
                sj[i] = if i == j { T::one() } else { T::zero() };
            }
            s[i] = [T::zero(); 4];
            s[i][i] = T::one();
            ph[i] = [T::zero(); 6];
        }
    }
    let si = spd_inverse4(&s).map_err(|pivot| {
        Error::singular(
            "estimator innovation covariance H P Hᵀ + R (not positive definite; the value is its failed Cholesky pivot)",
            to_f64(pivot),
        )
    })?;
    let mut k = [[T::zero(); 6]; 4];
    for (kc, sc) in k.iter_mut().zip(&si) {
        for i in 0..6 {
            kc[i] = (ph[0][i] * sc[0] + ph[1][i] * sc[1]) + (ph[2][i] * sc[2] + ph[3][i] * sc[3]);
        }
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
/// P − K P₀:₄,: and M (I − K H)ᵀ = M − M:,₀:₄ Kᵀ. Its two products by Kᵀ are taken as
/// one, M − (M:,₀:₄ − K R) Kᵀ: an identity for any K, not the optimal one only, so it is
/// still the Joseph form (P⁺'s error stays second order in K's), with a quarter fewer
/// operations.
#[inline(always)]
pub(super) fn joseph<T: Real>(
    p: &Cols<T, 6>,
    k: &Cols<T, 4>,
    r: &Matrix4<T>,
    r_diagonal: bool,
    out: &mut Cols<T, 6>,
) {
    if r_diagonal {
        joseph_in::<T, true>(p, k, r, out)
    } else {
        joseph_dense_r(p, k, r, out)
    }
}

/// [`joseph`] with an R that is not diagonal (hand-typed constants), out of line.
#[cold]
#[inline(never)]
fn joseph_dense_r<T: Real>(p: &Cols<T, 6>, k: &Cols<T, 4>, r: &Matrix4<T>, out: &mut Cols<T, 6>) {
    joseph_in::<T, false>(p, k, r, out)
}

/// [`joseph`], K R as K's columns times R_cc if `R_DIAGONAL`.
#[inline(always)]
fn joseph_in<T: Real, const R_DIAGONAL: bool>(
    p: &Cols<T, 6>,
    k: &Cols<T, 4>,
    r: &Matrix4<T>,
    dst: &mut Cols<T, 6>,
) {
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
            for (v, &kv) in krc.iter_mut().zip(&k[c]) {
                *v = kv * r[(c, c)];
            }
            continue;
        }
        for d in 0..4 {
            axpy(krc, &k[d], r[(d, c)]);
        }
    }
    // (I − K H) P (I − K H)ᵀ + K R Kᵀ = M − M:,₀:₄ Kᵀ + K R Kᵀ = M − (M:,₀:₄ − K R) Kᵀ
    let mut e = [[T::zero(); 6]; 4];
    for (c, ec) in e.iter_mut().enumerate() {
        for i in 0..6 {
            ec[i] = m[c][i] - kr[c][i];
        }
    }
    // column j, rows 0..=j (rows 0..4 for j < 4, all for j = 4, 5)
    #[inline(always)]
    fn column<T: Real, const N: usize>(
        m: &Cols<T, 6>,
        k: &Cols<T, 4>,
        e: &Cols<T, 4>,
        j: usize,
    ) -> [T; 6] {
        let top = |c: &[T; 6]| -> [T; N] { *c.first_chunk().unwrap() };
        let mut v = top(&m[j]);
        for c in 0..4 {
            axpy(&mut v, &top(&e[c]), -k[c][j]);
        }
        let mut col = m[j];
        *head::<T, N>(&mut col) = v;
        col
    }
    let mut out = [[T::zero(); 6]; 6];
    for (j, outj) in out.iter_mut().enumerate() {
        *outj = if j < 4 {
            column::<T, 4>(&m, k, &e, j)
        } else {
            column::<T, 6>(&m, k, &e, j)
        };
    }
    symmetric_from_upper(&out, dst)
}
