//! The sensors' standard normals (MODEL.md §13), eight at a time in four SIMD lanes.
//!
//! Uniform bits: four xoshiro256++ generators (Blackman & Vigna 2021) side by side, one
//! per lane. Lane 0 starts at `rand_xoshiro`'s `Xoshiro256PlusPlus::seed_from_u64(key)`
//! (SplitMix64 of the key); lane i + 1 is lane i after `jump()` (2¹²⁸ steps), so the
//! lanes never overlap. A stream is keyed by the noise seed and its stream number s:
//! s `long_jump()`s (2¹⁹² steps each) from the seed's state, so streams never overlap
//! either. A step gives four 64-bit words, one per lane.
//!
//! Normals: Box–Muller with both branches. Each block of 8 normals takes two steps,
//! a = the first, b = the second; for lane i,
//!
//! ```text
//! u1 = 2 − 1.m(a_i)        ∈ (0, 1]    (1.m: 1 + the top 52 bits of the word · 2⁻⁵²)
//! u2 = 1.m(b_i) − 1        ∈ [0, 1)
//! R  = √(−2 ln u1),  θ = 2π u2
//! block[i] = R cos θ,  block[4 + i] = R sin θ
//! ```
//!
//! Both are exact in binary (no rounding in the uniforms). θ is reduced exactly:
//! n = round(4 u2), f = 4 u2 − n ∈ [−½, ½], x = f·π/2, and (cos θ, sin θ) is (cos x,
//! sin x) rotated by n quarter turns. ln is fdlibm's (a rational approximation in
//! s = f/(2 + f), < 1 ulp), sin x and cos x fdlibm's kernels on [−π/4, π/4] (< 1 ulp).
//! Every operation is an IEEE one (no fused multiply-add), so the AVX2 build used on
//! CPUs that have it gives the portable build's bits.
use crate::real::TOINT;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Lanes side by side.
const LANES: usize = 4;
/// Normals of one block (two steps of the four lanes).
const BLOCK: usize = 2 * LANES;
/// Normals buffered: refilled 8 blocks at a time (the fast channels take 80 a tick); a
/// power of 2.
pub(crate) const BUFFER: usize = 8 * BLOCK;

/// A stream of standard normals, drawn a buffer at a time (never allocates).
#[derive(Debug, Clone)]
pub(crate) struct Normals {
    /// The four lanes' states, word-major (`s[w][lane]`) so that a step is SIMD.
    s: [[u64; LANES]; 4],
    buf: [f64; BUFFER],
    /// Next unread normal in `buf` (BUFFER: empty).
    pos: usize,
    /// The lanes whose normals someone reads (the others' are drawn, not transformed).
    lanes: Lanes,
    avx2: bool,
}

/// Which lanes of a block are transformed: normal 8k + l and 8k + 4 + l of block k come
/// from lane l alone, and sample n of a group reads normals 4n … 4n + 3 in channel order,
/// so channel c's normals are always lane c's. A channel without noise leaves its lane's
/// words drawn (the stream advances as it would) and untransformed.
#[derive(Debug, Clone, Copy)]
struct Lanes {
    /// Number of used lanes.
    n: usize,
    /// Pair j (of 8n): its slot 8k + l (block k, lane l), used lanes only, in order. The
    /// slot indexes the buffer's words and normals alike: words 8k + l and 8k + 4 + l
    /// (steps 2k and 2k + 1 of lane l) give normals 8k + l and 8k + 4 + l.
    slot: [u8; BUFFER / 2],
}

impl Normals {
    /// Stream `stream` of `key` (the noise seed), at its start; only the normals of the
    /// lanes (channels) `used` are computed, the others' are left at 0.
    pub(crate) fn new(key: u64, stream: u32, used: [bool; LANES]) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(key);
        for _ in 0..stream {
            rng.long_jump();
        }
        // lane l's words: its state's little-endian bytes, word w at 8w..8w + 8
        let lanes: [[u8; 32]; LANES] = core::array::from_fn(|_| {
            let state = rng.state();
            rng.jump();
            state
        });
        let word = |l: usize, w: usize| {
            u64::from_le_bytes(lanes[l][8 * w..8 * w + 8].try_into().expect("8 bytes"))
        };
        let s = core::array::from_fn(|w| core::array::from_fn(|l| word(l, w)));
        let mut lanes = Lanes {
            n: used.iter().filter(|u| **u).count(),
            slot: [0; BUFFER / 2],
        };
        let slots = (0..BUFFER / BLOCK)
            .flat_map(|k| (0..LANES).filter(|l| used[*l]).map(move |l| BLOCK * k + l));
        for (j, slot) in slots.enumerate() {
            lanes.slot[j] = slot as u8;
        }
        Self {
            s,
            buf: [0.0; BUFFER],
            pos: BUFFER,
            lanes,
            avx2: crate::real::has_avx2(),
        }
    }

    /// The next four normals of the stream.
    #[inline]
    pub(crate) fn next4(&mut self) -> [f64; 4] {
        if self.pos == BUFFER {
            self.refill();
        }
        let z = core::array::from_fn(|i| self.buf[self.pos + i]);
        self.pos += 4;
        z
    }

    #[inline(never)]
    fn refill(&mut self) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only if the running CPU reports AVX2 (`has_avx2`).
            #[allow(unsafe_code)]
            unsafe {
                refill_avx2(&mut self.s, &mut self.buf, &self.lanes)
            };
            self.pos = 0;
            return;
        }
        let words = core::array::from_fn(|_| step(&mut self.s));
        transform(&words, &mut self.buf, &self.lanes);
        self.pos = 0;
    }

    /// The same stream on the portable path (for the test that both give the same bits).
    #[cfg(test)]
    fn without_avx2(mut self) -> Self {
        self.avx2 = false;
        self
    }
}

/// Steps a buffer takes: two a block.
const STEPS: usize = 2 * BUFFER / BLOCK;

/// The refill's steps on AVX2, then [`transform`]: the same operations, the lanes'
/// steps written with AVX2's 64-bit shifts (LLVM would rotate each lane in a scalar
/// register).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
fn refill_avx2(s: &mut [[u64; LANES]; 4], buf: &mut [f64; BUFFER], lanes: &Lanes) {
    use core::arch::x86_64::{
        __m256i, _mm256_add_epi64, _mm256_slli_epi64, _mm256_srli_epi64, _mm256_xor_si256,
    };
    // SAFETY: [u64; 4] and __m256i are both 32 plain bytes; any bits are valid in either.
    let v = |w: [u64; LANES]| unsafe { core::mem::transmute::<[u64; LANES], __m256i>(w) };
    let w = |x: __m256i| unsafe { core::mem::transmute::<__m256i, [u64; LANES]>(x) };
    let [mut s0, mut s1, mut s2, mut s3] = s.map(v);
    let words: [[u64; LANES]; STEPS] = core::array::from_fn(|_| {
        let sum = _mm256_add_epi64(s0, s3);
        let rot = _mm256_xor_si256(_mm256_slli_epi64::<23>(sum), _mm256_srli_epi64::<41>(sum));
        let out = _mm256_add_epi64(rot, s0);
        let t = _mm256_slli_epi64::<17>(s1);
        s2 = _mm256_xor_si256(s2, s0);
        s3 = _mm256_xor_si256(s3, s1);
        s1 = _mm256_xor_si256(s1, s2);
        s0 = _mm256_xor_si256(s0, s3);
        s2 = _mm256_xor_si256(s2, t);
        s3 = _mm256_xor_si256(_mm256_slli_epi64::<45>(s3), _mm256_srli_epi64::<19>(s3));
        w(out)
    });
    *s = [s0, s1, s2, s3].map(w);
    transform(&words, buf, lanes);
}

/// Box–Muller on the buffer's words (block k: words 2k and 2k + 1), the used lanes only;
/// four pairs a call, gathered from whichever blocks and lanes they are in.
#[inline(always)]
fn transform(words: &[[u64; LANES]; STEPS], buf: &mut [f64; BUFFER], lanes: &Lanes) {
    if lanes.n == LANES {
        for (block, ab) in buf.chunks_exact_mut(BLOCK).zip(words.chunks_exact(2)) {
            let (c, d) = block.split_at_mut(LANES);
            box_muller(&ab[0], &ab[1], c.try_into().unwrap(), d.try_into().unwrap());
        }
        return;
    }
    let flat: &[u64; BUFFER] = words.as_flattened().try_into().expect("BUFFER words");
    let pairs = &lanes.slot[..BUFFER / BLOCK * lanes.n]; // 8n: a multiple of 4
    for four in pairs.chunks_exact(LANES) {
        // slots are below BUFFER (a power of 2) and have bit LANES clear: masked, the
        // indices need no bounds checks
        let at = |i: usize| four[i] as usize & (BUFFER - 1);
        let at_sin = |i: usize| (four[i] as usize | LANES) & (BUFFER - 1);
        let a = core::array::from_fn(|i| flat[at(i)]);
        let b = core::array::from_fn(|i| flat[at_sin(i)]);
        let (mut cos, mut sin) = ([0.0; LANES], [0.0; LANES]);
        box_muller(&a, &b, &mut cos, &mut sin);
        for i in 0..LANES {
            buf[at(i)] = cos[i];
            buf[at_sin(i)] = sin[i];
        }
    }
}

/// One step of the four lanes (xoshiro256++'s `next`, lane-wise on the word-major state).
#[inline(always)]
fn step(s: &mut [[u64; LANES]; 4]) -> [u64; LANES] {
    let [mut s0, mut s1, mut s2, mut s3] = *s;
    let mut out = [0; LANES];
    for (l, out) in out.iter_mut().enumerate() {
        *out = rotl(s0[l].wrapping_add(s3[l]), 23).wrapping_add(s0[l]);
        let t = s1[l] << 17;
        s2[l] ^= s0[l];
        s3[l] ^= s1[l];
        s1[l] ^= s2[l];
        s0[l] ^= s3[l];
        s2[l] ^= t;
        s3[l] = rotl(s3[l], 45);
    }
    *s = [s0, s1, s2, s3];
    out
}

/// x rotated left by k (0 < k < 64), written with shifts and a xor: AVX2 has no 64-bit
/// rotate, and LLVM, seeing one, would rotate each lane in a scalar register.
#[inline(always)]
fn rotl(x: u64, k: u32) -> u64 {
    (x << k) ^ (x >> (64 - k))
}

/// 1.m: the float in [1, 2) whose mantissa is the word's top 52 bits.
#[inline(always)]
fn one_m(x: u64) -> f64 {
    f64::from_bits((x >> 12) | 0x3ff0_0000_0000_0000)
}

#[inline(always)]
fn box_muller(a: &[u64; LANES], b: &[u64; LANES], cos: &mut [f64; LANES], sin: &mut [f64; LANES]) {
    for l in 0..LANES {
        let r = (-2.0 * ln(2.0 - one_m(a[l]))).sqrt();
        let (c, s) = sincos_turn(one_m(b[l]) - 1.0);
        cos[l] = r * c;
        sin[l] = r * s;
    }
}

// fdlibm's e_log.c constants, by their bits: ln 2 in two parts, and Lg1 … Lg7
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
const LG: [f64; 7] = [
    f64::from_bits(0x3fe5_5555_5555_5593),
    f64::from_bits(0x3fd9_9999_9997_fa04),
    f64::from_bits(0x3fd2_4924_9422_9359),
    f64::from_bits(0x3fcc_71c5_1d8e_78af),
    f64::from_bits(0x3fc7_4664_96cb_03de),
    f64::from_bits(0x3fc3_9a09_d078_c69f),
    f64::from_bits(0x3fc2_f112_df3e_5244),
];

/// ln x for a positive normal x (fdlibm's e_log.c without its branches: the k = 0 case
/// is the general formula's with k = 0).
#[inline(always)]
pub(crate) fn ln(x: f64) -> f64 {
    let bits = x.to_bits();
    // k = the unbiased exponent, as a float without an integer conversion
    let biased = f64::from_bits((bits >> 52) | 0x4330_0000_0000_0000) - 4_503_599_627_371_519.0;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    // m in [√2/2, √2): ln x = k ln 2 + ln m
    let big = m > core::f64::consts::SQRT_2;
    let m = if big { 0.5 * m } else { m };
    let k = if big { biased + 1.0 } else { biased };
    let f = m - 1.0;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG[1] + w * (LG[3] + w * LG[5]));
    let t2 = z * (LG[0] + w * (LG[2] + w * (LG[4] + w * LG[6])));
    let hfsq = 0.5 * f * f;
    k * LN2_HI - ((hfsq - (s * (hfsq + (t1 + t2)) + k * LN2_LO)) - f)
}

/// fdlibm's __kernel_sin (S1 … S6) and __kernel_cos (C1 … C6) coefficients (|x| ≤ π/4).
const S: [f64; 6] = [
    f64::from_bits(0xbfc5_5555_5555_5549),
    f64::from_bits(0x3f81_1111_1110_f8a6),
    f64::from_bits(0xbf2a_01a0_19c1_61d5),
    f64::from_bits(0x3ec7_1de3_57b1_fe7d),
    f64::from_bits(0xbe5a_e5e6_8a2b_9ceb),
    f64::from_bits(0x3de5_d93a_5acf_d57c),
];
const C: [f64; 6] = [
    f64::from_bits(0x3fa5_5555_5555_554c),
    f64::from_bits(0xbf56_c16c_16c1_5177),
    f64::from_bits(0x3efa_01a0_19cb_1590),
    f64::from_bits(0xbe92_7e4f_809c_52ad),
    f64::from_bits(0x3e21_ee9e_bdb4_b1c4),
    f64::from_bits(0xbda8_fae9_be88_38d4),
];

/// (cos 2πu, sin 2πu) for u in [0, 1).
#[inline(always)]
pub(crate) fn sincos_turn(u: f64) -> (f64, f64) {
    let t = 4.0 * u;
    let tn = t + TOINT;
    let f = t - (tn - TOINT);
    let q = tn.to_bits(); // n mod 4 in its lowest bits
    let x = f * core::f64::consts::FRAC_PI_2;
    let z = x * x;
    let sin = x + z * x * (S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])))));
    let r = z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos = w + (((1.0 - w) - hz) + z * r);
    // n quarter turns: (cos, sin) → (−sin, cos) each
    let (c, s) = if q & 1 == 0 { (cos, sin) } else { (sin, cos) };
    let c_neg = ((q + 1) >> 1) & 1; // n mod 4 is 1 or 2
    let s_neg = (q >> 1) & 1; // n mod 4 is 2 or 3
    (
        f64::from_bits(c.to_bits() ^ (c_neg << 63)),
        f64::from_bits(s.to_bits() ^ (s_neg << 63)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn lanes_and_streams_are_rand_xoshiros_generators() {
        for (key, stream) in [(0u64, 0u32), (1, 0), (2017, 1), (u64::MAX, 1), (5, 3)] {
            let mut reference = Xoshiro256PlusPlus::seed_from_u64(key);
            for _ in 0..stream {
                reference.long_jump();
            }
            let mut n = Normals::new(key, stream, [true; LANES]);
            let mut lanes: Vec<_> = (0..LANES)
                .map(|_| {
                    let lane = reference.clone();
                    reference.jump();
                    lane
                })
                .collect();
            for _ in 0..100 {
                let words = step(&mut n.s);
                for (w, lane) in words.iter().zip(&mut lanes) {
                    assert_eq!(*w, lane.next_u64(), "key {key}, stream {stream}");
                }
            }
        }
    }

    #[test]
    fn ln_and_sincos_match_std() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let (mut worst_ln, mut worst_trig) = (0f64, 0f64);
        let edge = [
            1.0,
            f64::EPSILON,
            2f64.powi(-52),
            0.5,
            core::f64::consts::FRAC_1_SQRT_2,
        ];
        let draws = (0..300_000).map(|_| 2.0 - one_m(rng.next_u64()));
        for u in edge.into_iter().chain(draws) {
            let ulp = |v: f64| f64::EPSILON * v.abs().max(f64::MIN_POSITIVE);
            worst_ln = worst_ln.max((ln(u) - u.ln()).abs() / ulp(u.ln()).max(1e-300));
            let (c, s) = sincos_turn(u.fract());
            let th = 2.0 * core::f64::consts::PI * u.fract();
            worst_trig = worst_trig
                .max((c - th.cos()).abs())
                .max((s - th.sin()).abs());
        }
        assert_eq!(ln(1.0), 0.0);
        assert!(worst_ln <= 1.0, "ln: {worst_ln} ulp");
        // 2π u rounds once in std's argument, ≈ 4.4e-16 at θ ≈ 2π
        assert!(worst_trig <= 1e-15, "sincos: {worst_trig:e}");
        // the quarter turns exactly (a zero's sign is the rotation's)
        for (u, c, s) in [
            (0.0, 1.0, 0.0),
            (0.25, 0.0, 1.0),
            (0.5, -1.0, 0.0),
            (0.75, 0.0, -1.0),
        ] {
            let (cc, ss): (f64, f64) = sincos_turn(u);
            assert_eq!((cc + 0.0, ss + 0.0), (c, s), "u = {u}");
        }
    }

    #[test]
    fn the_avx2_path_gives_the_portable_bits() {
        for used in [
            [true; LANES],
            [false, false, true, true],
            [true, false, true, true],
        ] {
            let mut simd = Normals::new(3, 0, used);
            let mut plain = Normals::new(3, 0, used).without_avx2();
            for _ in 0..10 * BUFFER {
                let (a, b) = (simd.next4(), plain.next4());
                assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
            }
        }
    }

    #[test]
    fn unused_lanes_leave_the_used_ones_bit_for_bit() {
        for used in [
            [false, false, true, true],
            [true, false, false, false],
            [false; LANES],
        ] {
            let (mut all, mut some) = (Normals::new(8, 1, [true; LANES]), Normals::new(8, 1, used));
            for _ in 0..10 * BUFFER {
                let (a, b) = (all.next4(), some.next4());
                for l in 0..LANES {
                    let want = if used[l] { a[l] } else { 0.0 };
                    assert_eq!(b[l].to_bits(), want.to_bits(), "lanes {used:?}");
                }
            }
        }
    }
}
