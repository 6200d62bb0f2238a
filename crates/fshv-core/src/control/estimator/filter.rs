//! The correction of MODEL.md §17 with §18's gate, on fixed-size matrices.
//!
//! A channel left out of 𝒦 is made inert instead of removed: its row and column of
//! S = H P⁻ Hᵀ + R become those of the identity and its row of H P⁻ and its innovation
//! become zero. Up to a permutation S is then block-diagonal, diag(S_𝒦, I), so solving
//! S Kᵀ = H P⁻ gives the kept-subset gain P⁻H_𝒦ᵀ S_𝒦⁻¹ in the kept columns and exact
//! zeros in the others; with those zeros K H = K_𝒦 H_𝒦 and K R Kᵀ = K_𝒦 R_𝒦 K_𝒦ᵀ, so
//! the Joseph update is the subset formula as well. No heap, no branch on |𝒦|.
use crate::error::{Error, Result};
use crate::real::{to_f64, wrap_pi, Real};
use nalgebra::{Matrix4, Matrix4x6, Matrix6, Matrix6x4, SVector};

/// Lower Cholesky factor of a symmetric 4×4 matrix; `Err` with the first pivot that is
/// not positive (or not finite).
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

/// Solves L Lᵀ X = B by forward and back substitution (the four pivots inverted once:
/// 48 divisions would otherwise sit on the dependent chain of the six columns).
fn cholesky_solve<T: Real>(l: &Matrix4<T>, b: &Matrix4x6<T>) -> Matrix4x6<T> {
    let inv: [T; 4] = core::array::from_fn(|i| T::one() / l[(i, i)]);
    let mut x = *b;
    for c in 0..6 {
        for i in 0..4 {
            let mut v = x[(i, c)];
            for k in 0..i {
                v -= l[(i, k)] * x[(k, c)];
            }
            x[(i, c)] = v * inv[i];
        }
        for i in (0..4).rev() {
            let mut v = x[(i, c)];
            for k in i + 1..4 {
                v -= l[(k, i)] * x[(k, c)];
            }
            x[(i, c)] = v * inv[i];
        }
    }
    x
}

/// K = P H_𝒦ᵀ (H_𝒦 P H_𝒦ᵀ + R_𝒦)⁻¹ in the kept columns, zero in the others.
pub(super) fn gain<T: Real>(
    p: &Matrix6<T>,
    r: &Matrix4<T>,
    kept: [bool; 4],
) -> Result<Matrix6x4<T>> {
    let mut s = p.fixed_view::<4, 4>(0, 0) + r;
    let mut hp: Matrix4x6<T> = p.fixed_rows::<4>(0).into_owned();
    for i in 0..4 {
        if !kept[i] {
            s.fill_row(i, T::zero());
            s.fill_column(i, T::zero());
            s[(i, i)] = T::one();
            hp.fill_row(i, T::zero());
        }
    }
    match cholesky4(&s) {
        Ok(l) => Ok(cholesky_solve(&l, &hp).transpose()),
        Err(pivot) => Err(Error::singular(
            "estimator innovation covariance H P Hᵀ + R (not positive definite; the value is its failed Cholesky pivot)",
            to_f64(pivot),
        )),
    }
}

/// §18's gate of one tick: the innovations ν = y − H x (heading wrapped) of the channels
/// kept (a sample not finite is left out first, then one with ν_i² / (P_ii + R_ii) >
/// gate), zero for the others.
pub(super) fn innovations<T: Real>(
    x: &SVector<T, 6>,
    p: &Matrix6<T>,
    r: &Matrix4<T>,
    y: &[T; 4],
    gate: T,
) -> (nalgebra::Vector4<T>, [bool; 4]) {
    let mut nu = nalgebra::Vector4::zeros();
    let mut kept = [false; 4];
    for i in 0..4 {
        if !y[i].is_finite() {
            continue;
        }
        let v = if i == 1 {
            wrap_pi(y[i] - x[i])
        } else {
            y[i] - x[i]
        };
        // Never NaN (P_ii + R_ii > 0): an innovation that overflowed to ∞ is kept only
        // with the gate off (∞ ≤ ∞), and then refused as an overflowed state.
        if v * v / (p[(i, i)] + r[(i, i)]) <= gate {
            kept[i] = true;
            nu[i] = v;
        }
    }
    (nu, kept)
}

/// The gain of `kept` and the Joseph-form P⁺ = (I − K H) P (I − K H)ᵀ + K R Kᵀ.
///
/// H = [I₄ 0] picks rows, so the congruence needs no 6×6 product: (I − K H) P =
/// P − K P₀:₄ and M (I − K H)ᵀ = M − M:,₀:₄ Kᵀ, half the multiplications of the dense
/// form; the two terms are still summed as Joseph's (a congruence plus K R Kᵀ).
pub(super) fn joseph<T: Real>(
    p: &Matrix6<T>,
    r: &Matrix4<T>,
    kept: [bool; 4],
) -> Result<(Matrix6x4<T>, Matrix6<T>)> {
    let k = gain(p, r, kept)?;
    let m = p - k * p.fixed_rows::<4>(0);
    let congruence = m - m.fixed_columns::<4>(0) * k.transpose();
    Ok((k, congruence + k * r * k.transpose()))
}

/// The first non-finite entry, if any, as a `NonFinite` error.
pub(super) fn finite_state<T: Real>(field: &'static str, v: &[T]) -> Result<()> {
    for &x in v {
        crate::error::finite(field, x)?;
    }
    Ok(())
}
