//! The wave moments seen by the vessel (MODEL.md §8, the strip sums α_R, α_A and
//! τ_w = B [κ_R α_R, κ_A α_A]): per-component constants hoisted, blocks of four
//! components with the branch-free sine/cosine of [`trig`](super::trig), and the audited
//! AVX2 dispatch.
use super::trig::{self, TRIG_LIMIT};
use super::{Components, WaveGeometry};
use crate::error::Result;
use crate::model::{VesselModel, GRAVITY};
use nalgebra::Vector2;

/// components to a multiple of it).
const LANES: usize = 4;

/// Components per pass of the vectorised loops (a multiple of [`LANES`]; stack buffers).
/// 16 rather than 8: the cosine and sine polynomials of four AVX2 registers in flight
/// instead of two (their Horner chains are latency-bound); 24,000 moments of 50
/// components 5.2 → 4.8 ms of thread CPU time on the development machine. The chunk
/// decides only which components fall back to `std` beyond [`TRIG_LIMIT`], not the
/// order of any sum.
const CHUNK: usize = 16;

/// Components prepared for fast evaluation of the wave incidences at the vessel
/// (per-component constants hoisted out of the time loop, structure of arrays padded to
/// a multiple of the SIMD block width with inert components of zero gain).
#[derive(Debug, Clone, Default)]
pub struct WaveField {
    n: usize,
    k: Vec<f64>,
    omega: Vec<f64>,
    phase: Vec<f64>,
    cos_mu: Vec<f64>,
    sin_mu: Vec<f64>,
    gain_r: Vec<f64>, // κ_R a ω e^{−k d_s} / u0
    gain_a: Vec<f64>, // κ_A a ω e^{−k d_f} / u0
    ky: Vec<f64>,     // k y_f
    b: nalgebra::Matrix2<f64>,
    reference: bool,
    avx2: bool,
}

impl WaveField {
    /// For a (validated) plant and geometry.
    pub fn new(c: &Components, geo: &WaveGeometry, plant: &VesselModel<f64>) -> Result<Self> {
        geo.validate()?;
        c.validate()?;
        let u0 = plant.p.u0;
        let n = c.len();
        let mut f = WaveField {
            n,
            b: *plant.b(),
            avx2: crate::real::has_avx2(),
            ..Default::default()
        };
        for j in 0..n {
            let (w, a, mu) = (c.omega[j], c.amplitude[j], c.direction[j]);
            let k = w * w / GRAVITY;
            f.k.push(k);
            f.omega.push(w);
            f.phase.push(c.phase[j]);
            f.cos_mu.push(mu.cos());
            f.sin_mu.push(mu.sin());
            f.gain_r
                .push(geo.kappa_r * a * w * (-k * geo.d_s).exp() / u0);
            f.gain_a
                .push(geo.kappa_a * a * w * (-k * geo.d_f).exp() / u0);
            f.ky.push(k * geo.y_f);
        }
        let padded = n.div_ceil(LANES) * LANES;
        for v in [
            &mut f.k,
            &mut f.omega,
            &mut f.phase,
            &mut f.cos_mu,
            &mut f.sin_mu,
            &mut f.gain_r,
            &mut f.gain_a,
            &mut f.ky,
        ] {
            v.resize(padded, 0.0); // θ = 0, s = 0, zero gains: adds exactly 0
        }
        Ok(f)
    }

    /// The same field evaluated by [`WaveField::incidence_reference`] (std sin/cos, one
    /// component after the other): for tests and benchmarks of the fast path.
    pub fn with_reference_formula(mut self) -> Self {
        self.reference = true;
        self
    }

    /// [κ_R α_R, κ_A α_A] at time `t` (s), position (X, Y) (m) and heading ψ (rad).
    ///
    /// Blocks of four components with a branch-free sine/cosine that LLVM
    /// vectorises; within a few 1e-16 of [`WaveField::incidence_reference`] relative to
    /// Σ|terms| (a block whose phases exceed 1e6 rad uses `std`). On CPUs with AVX2 the
    /// same code runs compiled for AVX2 (4 lanes instead of SSE2's 2): the operations and
    /// their order are the same, so the results are bitwise those of the portable path.
    #[inline]
    pub fn incidence(&self, t: f64, x: f64, y: f64, psi: f64) -> Vector2<f64> {
        self.incidence_sc(t, x, y, psi.sin_cos())
    }

    /// [`incidence`](Self::incidence) with (sin ψ, cos ψ) given.
    #[inline]
    pub fn incidence_sc(&self, t: f64, x: f64, y: f64, sc_psi: (f64, f64)) -> Vector2<f64> {
        if self.reference {
            return self.reference_sc(t, x, y, sc_psi);
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only if the running CPU reports AVX2 (`has_avx2`).
            #[allow(unsafe_code)]
            return unsafe { self.incidence_avx2(t, x, y, sc_psi) };
        }
        self.incidence_portable(t, x, y, sc_psi)
    }

    /// [`incidence_sc`](Self::incidence_sc) compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn incidence_avx2(&self, t: f64, x: f64, y: f64, sc_psi: (f64, f64)) -> Vector2<f64> {
        self.incidence_portable(t, x, y, sc_psi)
    }

    /// The same field without the AVX2 path (for tests and benchmarks of the dispatch).
    pub fn without_avx2(mut self) -> Self {
        self.avx2 = false;
        self
    }

    /// The padded length and the eight columns cut to it (a multiple of LANES): one
    /// bounds check a chunk, not eight.
    #[inline(always)]
    fn columns(&self) -> (usize, [&[f64]; 8]) {
        let len = self.k.len();
        let cols = [
            &self.k[..len],
            &self.omega[..len],
            &self.phase[..len],
            &self.cos_mu[..len],
            &self.sin_mu[..len],
            &self.ky[..len],
            &self.gain_r[..len],
            &self.gain_a[..len],
        ];
        (len, cols)
    }

    #[inline(always)]
    fn incidence_portable(&self, t: f64, x: f64, y: f64, sc_psi: (f64, f64)) -> Vector2<f64> {
        let mut acc = ([0.0; LANES], [0.0; LANES]);
        let at = (t, x, y, sc_psi);
        // every column cut to the same length (a multiple of LANES): one bounds check a
        // chunk, not eight
        let (len, cols) = self.columns();
        let mut start = 0;
        while start + CHUNK <= len {
            chunk::<CHUNK>(&cols, start, at, &mut acc);
            start += CHUNK;
        }
        // the last, shorter chunk: its length a constant too, so that its loops unroll
        const _: () = assert!(LANES == 4 && CHUNK == 16);
        match len - start {
            4 => chunk::<4>(&cols, start, at, &mut acc),
            8 => chunk::<8>(&cols, start, at, &mut acc),
            12 => chunk::<12>(&cols, start, at, &mut acc),
            // `new` pads to a multiple of LANES: no component is ever left out
            rest => debug_assert_eq!(rest, 0, "unpadded wave field"),
        }
        let sum = |a: [f64; LANES]| (a[0] + a[2]) + (a[1] + a[3]);
        Vector2::new(sum(acc.0), sum(acc.1))
    }

    /// MODEL.md §8's sums as written, component by component with `std`'s sin/cos: the
    /// reference the fast [`WaveField::incidence`] is tested against.
    pub fn incidence_reference(&self, t: f64, x: f64, y: f64, psi: f64) -> Vector2<f64> {
        self.reference_sc(t, x, y, psi.sin_cos())
    }

    fn reference_sc(&self, t: f64, x: f64, y: f64, (sp, cp): (f64, f64)) -> Vector2<f64> {
        let (mut ar, mut aa) = (0.0, 0.0);
        for j in 0..self.n {
            let theta = self.k[j] * (x * self.cos_mu[j] + y * self.sin_mu[j]) - self.omega[j] * t
                + self.phase[j];
            let s = self.sin_mu[j] * cp - self.cos_mu[j] * sp;
            let ct = theta.cos();
            ar += self.gain_r[j] * ct * s;
            aa += self.gain_a[j] * ct * (self.ky[j] * s).sin();
        }
        Vector2::new(ar, aa)
    }

    /// Σ_j |terms| of the two sums at a state: the scale their rounding is relative to.
    pub fn incidence_scale(&self, psi: f64) -> Vector2<f64> {
        let (sp, cp) = psi.sin_cos();
        let (mut ar, mut aa) = (0.0, 0.0);
        for j in 0..self.n {
            let s = self.sin_mu[j] * cp - self.cos_mu[j] * sp;
            ar += (self.gain_r[j] * s).abs();
            aa += (self.gain_a[j] * (self.ky[j] * s).sin()).abs();
        }
        Vector2::new(ar, aa)
    }

    /// Wave moment τ_w = B [κ_R α_R, κ_A α_A] (roll, yaw), N·m.
    #[inline]
    pub fn moment(&self, t: f64, x: f64, y: f64, psi: f64) -> Vector2<f64> {
        self.moment_sc(t, x, y, psi.sin_cos())
    }

    /// [`moment`](Self::moment) with (sin ψ, cos ψ) given.
    #[inline]
    pub fn moment_sc(&self, t: f64, x: f64, y: f64, sc_psi: (f64, f64)) -> Vector2<f64> {
        if self.n == 0 {
            return Vector2::zeros();
        }
        self.b * self.incidence_sc(t, x, y, sc_psi)
    }

    /// [`moment_sc`](Self::moment_sc) begun, to be computed a chunk at a time by
    /// [`moment_advance`](Self::moment_advance) (interleaved with other work: the engine
    /// runs its latency-bound servo substeps between the chunks of the throughput-bound
    /// sums) and ended by [`moment_finish`](Self::moment_finish). The same chunks in the
    /// same order, so bitwise `moment_sc`.
    #[inline]
    pub(crate) fn moment_begin(&self, t: f64, x: f64, y: f64, sc_psi: (f64, f64)) -> PartialMoment {
        let mut p = PartialMoment {
            at: (t, x, y, sc_psi),
            start: 0,
            acc: ([0.0; LANES], [0.0; LANES]),
            done: None,
        };
        if self.n == 0 || self.reference {
            // one piece: nothing to interleave
            p.done = Some(self.moment_sc(t, x, y, sc_psi));
        }
        p
    }

    /// One chunk of `p`'s sums (none once they are all done); true when all are done.
    #[inline]
    pub(crate) fn moment_advance(&self, p: &mut PartialMoment) -> bool {
        if p.done.is_some() {
            return true;
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only if the running CPU reports AVX2 (`has_avx2`).
            #[allow(unsafe_code)]
            unsafe {
                self.advance_avx2(p)
            };
            return p.done.is_some();
        }
        self.advance_portable(p);
        p.done.is_some()
    }

    /// τ_w of `p`, its remaining chunks computed first.
    #[inline]
    pub(crate) fn moment_finish(&self, mut p: PartialMoment) -> Vector2<f64> {
        loop {
            if let Some(tau) = p.done {
                return tau;
            }
            self.moment_advance(&mut p);
        }
    }

    /// [`advance_portable`](Self::advance_portable) compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn advance_avx2(&self, p: &mut PartialMoment) {
        self.advance_portable(p)
    }

    /// The next chunk of `incidence_portable`'s loop, and its ending after the last.
    #[inline(always)]
    fn advance_portable(&self, p: &mut PartialMoment) {
        let (len, cols) = self.columns();
        let start = p.start;
        if start + CHUNK <= len {
            chunk::<CHUNK>(&cols, start, p.at, &mut p.acc);
            p.start += CHUNK;
            if p.start < len {
                return;
            }
        } else {
            match len - start {
                4 => chunk::<4>(&cols, start, p.at, &mut p.acc),
                8 => chunk::<8>(&cols, start, p.at, &mut p.acc),
                12 => chunk::<12>(&cols, start, p.at, &mut p.acc),
                _ => {}
            }
        }
        let sum = |a: [f64; LANES]| (a[0] + a[2]) + (a[1] + a[3]);
        p.done = Some(self.b * Vector2::new(sum(p.acc.0), sum(p.acc.1)));
    }

    /// The wave-moment work of one 60 s run alone (issue 13's floor): 24,000 moments
    /// (4 RK4 stages × 6,000 ticks) at states along a turn, so that nothing is
    /// loop-invariant; the sum of their roll moments. One definition for the criterion
    /// bench and `examples/profile_run`.
    pub fn floor_workload(&self) -> f64 {
        use core::hint::black_box;
        let mut acc = 0.0;
        for k in 0..24_000u32 {
            let t = k as f64 * 0.0025;
            acc += self.moment(black_box(t), 23.15 * t, 0.3 * t, 0.01 * t)[0];
        }
        black_box(acc)
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.n
    }

    /// No components (calm water).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

/// A [`WaveField::moment_sc`] in progress: where, the next chunk's first component, the
/// per-lane sums so far, and τ_w once every chunk is done.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PartialMoment {
    at: (f64, f64, f64, (f64, f64)),
    start: usize,
    acc: ([f64; LANES], [f64; LANES]),
    done: Option<Vector2<f64>>,
}

/// Components `start..start + M` of `WaveField::incidence_portable`'s sums (M a
/// multiple of [`LANES`], at most [`CHUNK`]; `cols` its columns k, ω, phase, cos μ,
/// sin μ, k y_f, gain_R, gain_A): the phases and sin(μ − ψ), their cosines and sines
/// (branch-free unless one is beyond [`TRIG_LIMIT`]: then `std` for the chunk), added
/// per lane to the accumulators in component order. M is a constant so that every loop
/// is unrolled and vectorised without bounds checks or remainders: the same arithmetic
/// in the same order as one loop over a run-time length, less the overhead.
#[inline(always)]
fn chunk<const M: usize>(
    cols: &[&[f64]; 8],
    start: usize,
    (t, x, y, (sp, cp)): (f64, f64, f64, (f64, f64)),
    (ar, aa): &mut ([f64; LANES], [f64; LANES]),
) {
    fn part<const M: usize>(v: &[f64], start: usize) -> Option<&[f64; M]> {
        v.get(start..).and_then(|v| v.first_chunk::<M>())
    }
    let (Some(k), Some(w), Some(ph), Some(cm), Some(sm), Some(ky), Some(gr), Some(ga)) = (
        part::<M>(cols[0], start),
        part::<M>(cols[1], start),
        part::<M>(cols[2], start),
        part::<M>(cols[3], start),
        part::<M>(cols[4], start),
        part::<M>(cols[5], start),
        part::<M>(cols[6], start),
        part::<M>(cols[7], start),
    ) else {
        // not reached: the callers keep start + M within the padded length
        debug_assert!(
            false,
            "wave chunk {start}..{} out of the columns",
            start + M
        );
        return;
    };
    let mut theta = [0.0; M];
    let mut s = [0.0; M];
    let mut arg = [0.0; M];
    for j in 0..M {
        theta[j] = k[j] * (x * cm[j] + y * sm[j]) - w[j] * t + ph[j];
        // sin(μ − ψ) = sin μ cos ψ − cos μ sin ψ
        s[j] = sm[j] * cp - cm[j] * sp;
        arg[j] = ky[j] * s[j];
    }
    let mut outside = 0u64;
    // A NaN must count as outside, hence the negated comparisons; θ and the sine's
    // argument in loops of their own (one compare a register, no shuffles; a chained
    // iterator is not vectorised at all).
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    for v in &theta {
        outside |= u64::from(!(v.abs() <= TRIG_LIMIT));
    }
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    for v in &arg {
        outside |= u64::from(!(v.abs() <= TRIG_LIMIT));
    }
    // the sine's argument within ±NO_REDUCTION (long waves: k y_f |s| < π/2) in every
    // lane: its reduction is the identity and is skipped, bitwise the same sine
    let mut reduce = 0u64;
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    for v in &arg {
        reduce |= u64::from(!(v.abs() <= trig::NO_REDUCTION));
    }
    let (mut ct, mut sn) = ([0.0; M], [0.0; M]);
    if outside == 0 && reduce == 0 {
        for j in 0..M {
            ct[j] = trig::cos(theta[j]);
            sn[j] = trig::sin_small(arg[j]);
        }
    } else if outside == 0 {
        for j in 0..M {
            ct[j] = trig::cos(theta[j]);
            sn[j] = trig::sin(arg[j]);
        }
    } else {
        for j in 0..M {
            ct[j] = theta[j].cos();
            sn[j] = arg[j].sin();
        }
    }
    // one sum after the other (each lane still in component order): in one loop LLVM
    // pairs the lanes of α_R and α_A and shuffles them
    for j in (0..M).step_by(LANES) {
        for l in 0..LANES {
            ar[l] += gr[j + l] * ct[j + l] * s[j + l];
        }
    }
    for j in (0..M).step_by(LANES) {
        for l in 0..LANES {
            aa[l] += ga[j + l] * ct[j + l] * sn[j + l];
        }
    }
}

#[cfg(test)]
mod tests;
