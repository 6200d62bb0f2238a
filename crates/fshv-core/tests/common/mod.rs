#![allow(dead_code)]
//! The five controllers built from the presets in any scalar type, and a deterministic
//! input generator, shared by the integration tests.
use fshv_core::control::{
    Dob, FastParams, Gains, ReferenceModel, Rise, RiseParams, ServoFeedback, StateFeedback,
    TurnLimits,
};
use fshv_core::model::{Servo, Vessel};
use fshv_core::Real;

/// Rates of the firmware example: 100 Hz slow, 2 kHz fast.
pub const TS: f64 = 0.01;
/// Fast substeps per slow tick.
pub const M: usize = 20;

/// Every controller of the crate, from the default presets, with deflection limits on
/// the slow loops, command limits on the fast ones and the typical turn limits on the
/// reference model when `limits`.
pub struct Controllers<T: Real> {
    pub rise: Rise<T>,
    pub dob: Dob<T>,
    pub sf: StateFeedback<T>,
    pub fb: ServoFeedback<T>,
    pub refm: ReferenceModel<T>,
}

pub fn controllers<T: Real>(limits: bool) -> Controllers<T> {
    let g: Gains<T> = Gains::DEFAULT.cast();
    let c = fshv_core::real::c::<T>;
    let delta_max = if limits { Some([c(0.3), c(0.3)]) } else { None };
    let mut rp = RiseParams::from_gains(&g, c(TS));
    rp.delta_max = delta_max;
    let mut fp = FastParams::from_gains(&g, Servo::TABLE1.cast(), c(TS / M as f64));
    let turn = if limits {
        fp.u_max = Some([c(5.0), c(5.0)]);
        TurnLimits::TYPICAL
    } else {
        TurnLimits::NONE
    };
    Controllers {
        rise: Rise::new(rp, Vessel::TABLE1.cast()).unwrap(),
        dob: Dob::new(&fp).unwrap(),
        sf: StateFeedback::new(g.kp_sf, g.kd_sf, Vessel::TABLE1.cast(), delta_max).unwrap(),
        fb: ServoFeedback::new(&fp).unwrap(),
        refm: ReferenceModel::new(c(0.35), c(1.0), c(TS))
            .unwrap()
            .with_limits(turn.cast())
            .unwrap(),
    }
}

/// xorshift64*: reproducible without a dependency.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform on [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A hostile value: special values (NaN, ±∞, ±0, extremes, subnormals, ±π/2), any
    /// magnitude from 1e-300 to 1e300 of either sign, or a plausible sensor value.
    pub fn hostile(&mut self) -> f64 {
        const SPECIAL: [f64; 12] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            core::f64::consts::FRAC_PI_2,
            -core::f64::consts::FRAC_PI_2,
            core::f64::consts::PI,
        ];
        match self.next_u64() % 4 {
            0 => SPECIAL[(self.next_u64() % SPECIAL.len() as u64) as usize],
            1 => {
                let mag = 10f64.powf(600.0 * self.unit() - 300.0);
                if self.next_u64() % 2 == 0 {
                    mag
                } else {
                    -mag
                }
            }
            _ => 2.0 * self.unit() - 1.0,
        }
    }
}

/// Pearson's correlation of two series over the length of the shorter (a lag is a
/// series against its own tail).
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ma, mb) = (
        a.iter().sum::<f64>() / n as f64,
        b.iter().sum::<f64>() / n as f64,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    sab / (saa * sbb).sqrt()
}
