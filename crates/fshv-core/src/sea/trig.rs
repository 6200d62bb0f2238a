//! sin and cos without `std`'s branches, so that LLVM vectorises the loops over
//! components: Cody–Waite reduction by π in three parts (fdlibm's 33+33+53-bit split of
//! π/2, doubled; n·P1 and n·P2 are exact for |n| < 2^20), so r ∈ [−π/2, π/2] and
//! sin x = (−1)^n sin r, cos x = (−1)^n cos r, the sign set by a bit operation; then
//! near-minimax polynomials on [−π/2, π/2] (one polynomial per call, no quadrant
//! selection). Within 4e-16 of `std` for |x| ≤ [`TRIG_LIMIT`].
use crate::real::TOINT;

/// Largest |argument| of the polynomial sine/cosine; beyond it (or for NaN) a block
/// falls back to `std` (≈ 19 h of a straight run at 23 m/s for k ≈ 1.2 rad/m).
pub(super) const TRIG_LIMIT: f64 = 1.0e6;

const INV_PI: f64 = f64::from_bits(0x3FD4_5F30_6DC9_C883); // 1/π
const P1: f64 = f64::from_bits(0x4009_21FB_5440_0000); // first 33 bits of π
const P2: f64 = f64::from_bits(0x3DE0_B461_1A60_0000); // next 33 bits
const P3: f64 = f64::from_bits(0x3BB3_198A_2E03_7073); // π − P1 − P2
/// sin r = r + r·z·S(z), z = r²: a Chebyshev fit of (sin r / r − 1)/z on
/// [0, (π/2)²] in 40-digit arithmetic (tools: mpmath.chebyfit), degree 17 in r; its
/// own error is 1e-18, below the rounding of the evaluation (≤ 1 ulp).
const S: [f64; 8] = [
    -0.16666666666666666,
    0.008333333333333316,
    -0.00019841269841254974,
    2.7557319219163234e-06,
    -2.5052107616996182e-08,
    1.6058977312464087e-10,
    -7.643970296798572e-13,
    2.7314447669863995e-15,
];
/// cos r = 1 + z·C(z): the same fit of (cos r − 1)/z, degree 16 in r, error 2e-17.
const C: [f64; 8] = [
    -0.5,
    0.04166666666666634,
    -0.0013888888888860709,
    2.4801587292446213e-05,
    -2.755731776732053e-07,
    2.0876630867422994e-09,
    -1.1464689885720029e-11,
    4.6276759850181716e-14,
];

/// (r, sign bit of (−1)^n) with x = r + nπ, |r| ≤ π/2 (for |x| ≤ TRIG_LIMIT).
#[inline(always)]
fn reduce(x: f64) -> (f64, u64) {
    let t = x * INV_PI + TOINT;
    let n = t - TOINT;
    let r = ((x - n * P1) - n * P2) - n * P3;
    (r, t.to_bits() << 63) // lowest mantissa bit of t: n mod 2
}

/// sin x for |x| ≤ TRIG_LIMIT.
#[inline(always)]
pub(super) fn sin(x: f64) -> f64 {
    let (r, sign) = reduce(x);
    let z = r * r;
    let p = S[0]
        + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * (S[5] + z * (S[6] + z * S[7]))))));
    f64::from_bits((r + r * z * p).to_bits() ^ sign)
}

/// Largest |argument| for which the reduction is the identity: x/π rounds to n = 0, so
/// r = x − 0·P1 − 0·P2 − 0·P3 = x bit for bit (−0 included) and the sign bit is 0.
pub(super) const NO_REDUCTION: f64 = 1.5; // < π/2, with room for the rounding of x/π

/// [`sin`] for |x| ≤ [`NO_REDUCTION`], without the reduction it does not need there:
/// bitwise `sin(x)` (tested). Most of a sea's sin(k_j y_f s_j) are such (k_j y_f < π/2:
/// waves longer than 4 y_f), and the reduction is a seventh of a component's work.
#[inline(always)]
pub(super) fn sin_small(x: f64) -> f64 {
    let z = x * x;
    let p = S[0]
        + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * (S[5] + z * (S[6] + z * S[7]))))));
    x + x * z * p
}

/// cos x for |x| ≤ TRIG_LIMIT.
#[inline(always)]
pub(super) fn cos(x: f64) -> f64 {
    let (r, sign) = reduce(x);
    let z = r * r;
    let p = C[0]
        + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * (C[5] + z * (C[6] + z * C[7]))))));
    f64::from_bits((1.0 + z * p).to_bits() ^ sign)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn polynomial_sin_cos_match_std() {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let mut worst: f64 = 0.0;
        for i in 0..400_000 {
            // |x| from 1e-6 up to the limit, both signs, plus the quadrant boundaries
            let mag = 10f64.powf(rng.random::<f64>() * 12.0 - 6.0).min(TRIG_LIMIT);
            let x = if i % 2 == 0 { mag } else { -mag };
            let x = if i % 7 == 0 {
                (x * 2.0 / core::f64::consts::PI).round() * core::f64::consts::FRAC_PI_2
            } else {
                x
            };
            for (fast, exact) in [(sin(x), x.sin()), (cos(x), x.cos())] {
                worst = worst.max((fast - exact).abs());
            }
        }
        assert!(worst <= 4e-16, "worst absolute deviation {worst:e}");
        // below NO_REDUCTION the reduction is the identity: sin_small is sin bit for bit
        let edges = [
            0.0,
            -0.0,
            5e-324,
            -5e-324,
            1e-300,
            NO_REDUCTION,
            -NO_REDUCTION,
        ];
        let draws = (0..200_000).map(|_| (rng.random::<f64>() * 2.0 - 1.0) * NO_REDUCTION);
        for x in edges.into_iter().chain(draws) {
            assert_eq!(sin_small(x).to_bits(), sin(x).to_bits(), "sin_small({x:e})");
        }
        assert_eq!(sin(0.0), 0.0);
        assert_eq!(cos(0.0), 1.0);
    }
}
