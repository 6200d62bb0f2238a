//! Zero heap allocations over 10,000 steps of each controller, in `f32` and `f64`: a
//! counting global allocator counts every `alloc`/`realloc` made by this test's thread
//! while counting is on (other threads, e.g. the harness's or a parallel test's, are
//! not counted).
mod common;

use common::{controllers, Rng};
use core::cell::Cell;
use fshv_core::control::{Reference, VesselMeasurement};
use fshv_core::real::c;
use fshv_core::Real;
use nalgebra::Vector2;
use std::alloc::{GlobalAlloc, Layout, System};

struct Counting;

thread_local! {
    // const-initialised, no destructor: using them never allocates. Both per thread, so
    // tests running in parallel do not count each other's allocations.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn counted() {
    if COUNTING.with(|c| c.get()) {
        ALLOCS.with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        counted();
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        counted();
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        counted();
        unsafe { System.realloc(p, l, n) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    let start = ALLOCS.with(|n| n.get());
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCS.with(|n| n.get()) - start
}

const N: usize = 10_000;

/// Every controller stepped N times on a slowly varying, plausible input, with every
/// 10th sample hostile (NaN, ∞, extremes) so the error path is counted too. Returns the
/// allocations of each and checks that both paths ran.
fn steps<T: Real>(limits: bool) -> [(&'static str, usize); 5] {
    let mut ctl = controllers::<T>(limits);
    let mut rng = Rng(7);
    // Inputs are drawn beforehand: only the steps run while counting.
    let draws: Vec<[T; 6]> = (0..N)
        .map(|k| {
            let mut v = [0.0; 6];
            for x in v.iter_mut() {
                *x = if k % 10 == 9 {
                    rng.hostile()
                } else {
                    0.1 * (2.0 * rng.unit() - 1.0)
                };
            }
            v.map(c::<T>)
        })
        .collect();
    let (mut ok, mut err) = (0usize, 0usize);
    let mut tally = |r: bool| if r { ok += 1 } else { err += 1 };
    let mut out = [
        ("Rise", 0),
        ("StateFeedback", 0),
        ("Dob", 0),
        ("ServoFeedback", 0),
        ("ReferenceModel", 0),
    ];
    out[0].1 = allocations(|| {
        for d in &draws {
            let y = VesselMeasurement {
                roll: d[0],
                yaw: d[1],
                roll_rate: d[2],
                yaw_rate: d[3],
            };
            tally(
                ctl.rise
                    .step(
                        &y,
                        &Reference {
                            yaw: d[4],
                            yaw_rate: d[5],
                            yaw_accel: d[0],
                        },
                    )
                    .is_ok(),
            );
        }
        ctl.rise.reset();
    });
    out[1].1 = allocations(|| {
        for d in &draws {
            let y = VesselMeasurement {
                roll: d[0],
                yaw: d[1],
                roll_rate: d[2],
                yaw_rate: d[3],
            };
            tally(
                ctl.sf
                    .step(
                        &y,
                        &Reference {
                            yaw: d[4],
                            yaw_rate: d[5],
                            yaw_accel: d[0],
                        },
                    )
                    .is_ok(),
            );
        }
        ctl.sf.reset();
    });
    out[2].1 = allocations(|| {
        for d in &draws {
            let (a, b, e) = (
                Vector2::new(d[0], d[1]),
                Vector2::new(d[2], d[3]),
                Vector2::new(d[4], d[5]),
            );
            tally(ctl.dob.step(&a, &b, &e).is_ok());
        }
        ctl.dob.reset();
    });
    out[3].1 = allocations(|| {
        for d in &draws {
            let (a, b, e) = (
                Vector2::new(d[0], d[1]),
                Vector2::new(d[2], d[3]),
                Vector2::new(d[4], d[5]),
            );
            tally(ctl.fb.step(&a, &b, &e).is_ok());
        }
        ctl.fb.reset();
    });
    out[4].1 = allocations(|| {
        for d in &draws {
            tally(ctl.refm.step(d[0]).is_ok());
        }
        ctl.refm.reset(T::zero()).unwrap();
    });
    assert!(
        ok > 4 * N && err > N / 10,
        "ok {ok}, err {err}: both paths must run"
    );
    out
}

#[test]
fn the_counter_sees_an_allocation() {
    // Without this the zero below could come from a counter that never counts.
    let n = allocations(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert_eq!(n, 1);
}

#[test]
fn no_controller_allocates() {
    for (name, n) in steps::<f32>(false)
        .into_iter()
        .chain(steps::<f32>(true))
        .chain(steps::<f64>(false))
        .chain(steps::<f64>(true))
    {
        assert_eq!(n, 0, "{name} allocated {n} times in {N} steps");
    }
}

/// The slow estimator (MODEL.md §17–18) over N ticks, every 10th measurement hostile
/// and followed by refused calls (a second correction, a NaN δ̂), so that the error
/// path is counted too.
/// (δ̂ stays plausible: a finite but absurd one is accepted and sends the estimate
/// where every later prediction overflows, which tests nothing about allocation.)
fn estimator_steps<T: Real>() -> usize {
    use fshv_core::control::{EstimatorMatrices, EstimatorParams, SlowEstimator};
    let mut est = SlowEstimator::<T>::from_matrices(
        &EstimatorParams::TYPICAL.cast(),
        fshv_core::model::Vessel::TABLE1.cast(),
        &EstimatorMatrices::TYPICAL.cast(),
    )
    .unwrap();
    let mut rng = Rng(11);
    let draws: Vec<[T; 6]> = (0..N)
        .map(|k| {
            let v: [f64; 6] = core::array::from_fn(|i| {
                if k % 10 == 9 && i < 4 {
                    rng.hostile()
                } else {
                    0.01 * (2.0 * rng.unit() - 1.0)
                }
            });
            v.map(c::<T>)
        })
        .collect();
    let (mut ok, mut err) = (0usize, 0usize);
    let mut tally = |r: bool| if r { ok += 1 } else { err += 1 };
    let n = allocations(|| {
        for (k, d) in draws.iter().enumerate() {
            let y = VesselMeasurement {
                roll: d[0],
                yaw: d[1],
                roll_rate: d[2],
                yaw_rate: d[3],
            };
            tally(est.correct_and_predict(&y).is_ok());
            if k % 10 == 9 {
                tally(est.correct_and_predict(&y).is_ok());
                tally(est.advance(&Vector2::new(c::<T>(f64::NAN), d[5])).is_ok());
            }
            tally(est.advance(&Vector2::new(d[4], d[5])).is_ok());
        }
        est.reset();
    });
    assert!(
        ok > N && err >= N / 5,
        "ok {ok}, err {err}: both paths must run"
    );
    n
}

#[test]
fn the_estimator_does_not_allocate() {
    assert_eq!(estimator_steps::<f32>(), 0);
    assert_eq!(estimator_steps::<f64>(), 0);
}
