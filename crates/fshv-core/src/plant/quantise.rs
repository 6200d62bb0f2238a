//! The quantiser of MODEL.md §13, q · round(x / q) with round halves away from zero,
//! bit for bit without a division on the substep's path.
//!
//! The quotient feeds the servo's measured δ, which the DOB turns into the next u_c: a
//! chain of dependent operations that sets a substep's time, and a division is the
//! longest link of it (about 14 cycles). fl(x · fl(1/q)) takes its place wherever it
//! provably rounds to the same integer ([`quotient_rounded`]); elsewhere (ties, huge
//! quotients, NaN) the caller divides, out of line, so that the test stays a predicted
//! branch off that chain.

use crate::real::TOINT;

/// 2⁻⁵⁰ = 8u: [`quotient_rounded`]'s margin, relative to the quotient.
const MARGIN: f64 = f64::from_bits(0x3cd0_0000_0000_0000);

/// fl(1/q) where it is a normal float (its relative error is then at most u = 2⁻⁵³),
/// else NaN (then [`quotient_rounded`] is never sure).
pub(super) fn reciprocal(q: f64) -> f64 {
    let inv = 1.0 / q;
    if inv.is_normal() {
        inv
    } else {
        f64::NAN
    }
}

/// round(fl(v / q)) from `inv_q` = [`reciprocal`]`(q)` without the division,
/// and whether it is certainly that. fl(v · inv_q) is within (2u + u²)|v/q| of v/q (two
/// roundings) and fl(v/q) within u|v/q|; so when fl(v · inv_q) is farther than
/// 2⁻⁵⁰ = 8u times itself from every half-integer, both round to the same integer and
/// neither is a tie. A product that underflows is off by at most 2⁻¹⁰⁷⁵, but then both
/// round to ±0 (and the margin is ½). Otherwise (ties and their neighbours,
/// |v/q| ≥ 2⁴⁹, NaN, ±∞, no reciprocal) the flag is false and the value is not to be
/// used. The sign is v's, as the quotient's is (q > 0), ±0 included.
#[inline(always)]
pub(super) fn quotient_rounded(v: f64, inv_q: f64) -> (f64, bool) {
    const SIGN: u64 = 1 << 63;
    let y = v * inv_q;
    // to nearest, exact for |y| < 2^51; −0.4 gives +0
    let r = (y + TOINT) - TOINT;
    // y − r is exact where it matters (|y − r| ≤ 1/2)
    let margin = 0.5 - (y - r).abs();
    let sure = margin > y.abs() * MARGIN;
    // y's sign back on a zero (r has it otherwise): one operation on the substep's
    // chain, where copysign is two
    (f64::from_bits(r.to_bits() | (y.to_bits() & SIGN)), sure)
}

/// round(fl(v / q)), halves away from zero: the reference, out of line (a call, so that
/// LLVM cannot fold both paths into selects that would wait for the division).
#[cold]
#[inline(never)]
pub(super) fn quotient_rounded_exact(v: f64, q: f64) -> f64 {
    (v / q).round()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64: test draws without a dependency.
    fn xorshift(x: &mut u64) -> u64 {
        *x ^= *x << 13;
        *x ^= *x >> 7;
        *x ^= *x << 17;
        *x
    }

    #[test]
    fn quotient_rounded_is_the_division_wherever_it_is_sure() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let deg = core::f64::consts::PI / 180.0;
        let mut quanta = vec![
            0.05 * deg,
            0.01 * deg,
            0.1,
            1.0,
            3.0,
            1e-300,
            1e300,
            f64::MAX,
        ];
        // random quanta of every magnitude, 0 < q < ∞
        while quanta.len() < 48 {
            let q = f64::from_bits(xorshift(&mut x) >> 1);
            if q.is_finite() && q > 0.0 {
                quanta.push(q);
            }
        }
        let (mut sure, mut total, mut naive_wrong) = (0u64, 0u64, 0u64);
        for &q in &quanta {
            let inv = reciprocal(q);
            let mut check = |v: f64| {
                let (r, ok) = quotient_rounded(v, inv);
                let exact = (v / q).round();
                total += 1;
                if (v * (1.0 / q)).round().to_bits() != exact.to_bits() {
                    naive_wrong += 1; // the product alone would be wrong here
                }
                if ok {
                    sure += 1;
                    assert_eq!(r.to_bits(), exact.to_bits(), "v = {v:e}, q = {q:e}");
                }
            };
            for _ in 0..20_000 {
                // measurements of every scale, and the neighbours of ties k + 1/2
                let bits = xorshift(&mut x);
                check(f64::from_bits(bits));
                // k up to ±2000, and up to ±2^50 for one draw in four
                let span: u64 = if bits & 3 == 0 { 1 << 50 } else { 2_000 };
                let k = (bits >> 8) as f64 % (2.0 * span as f64 + 1.0) - span as f64;
                let tie = (k + 0.5) * q;
                let mut near = tie;
                for _ in 0..(bits >> 60) {
                    near = f64::from_bits(near.to_bits() + 1);
                }
                check(tie);
                check(near);
                check(-near);
                check(f64::from_bits(tie.to_bits().wrapping_sub(bits >> 62)));
            }
            for v in [
                0.0,
                -0.0,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
                5e-324,
                -1e-310,
            ] {
                check(v);
            }
        }
        assert!(naive_wrong > 0, "no draw where the guard matters");
        assert!(
            sure > total / 5,
            "the product was sure of {sure} draws of {total}"
        );
    }

    #[test]
    fn ordinary_measurements_take_the_product() {
        // δ within the stops at a 0.05° quantum: the exact path is the exception
        let q = 0.05 * core::f64::consts::PI / 180.0;
        let inv = reciprocal(q);
        let mut x = 7u64;
        let n = 100_000;
        let sure = (0..n)
            .filter(|_| {
                let u = (xorshift(&mut x) >> 11) as f64 / (1u64 << 53) as f64;
                quotient_rounded((u - 0.5) * 0.9, inv).1
            })
            .count();
        assert!(sure >= n - 10, "{sure} of {n}");
        assert!(reciprocal(1e-310).is_nan() && reciprocal(f64::MIN_POSITIVE / 4.0).is_nan());
    }
}
