//! One or more 60 s runs of the criterion bench `run_60s/50_components` (60° turn, ITTC
//! Hs 1.5 m, 50 components, RISE + DOB, metrics only), for instruction counts:
//!
//! ```text
//! cargo build --release -p fshv-core --example profile_run
//! valgrind --tool=callgrind target/release/examples/profile_run 1        # one run
//! valgrind --tool=callgrind target/release/examples/profile_run 1 calm   # without waves
//! ```
//!
//! The first argument is the number of runs (default 1); `calm` as a second argument runs
//! in calm water (what the scheme costs without the wave sums); `time` times that many
//! runs against as many floors (the 24,000 wave moments of `floor/24000_wave_moments`),
//! interleaved so that both see the same load, and prints the best and the median of
//! each and their ratios (`cargo run --release -p fshv-core --example profile_run 40
//! time`), then the floor's checksum (the sum of its roll moments, which
//! `benches/libmvec/run.sh` compares with the libmvec loop's). The same ratio ends `cargo
//! bench -p fshv-core --bench sim -- floor`.
//!
//! `realistic` runs issue 23's realistic configuration instead (the criterion bench's
//! `tick/realistic`, `realistic_settings()` of the Python package): typical flap limits,
//! sensors, estimator and turn limits, δ_max at the stops, u_max = 1, in the cos² sea of
//! the same Hs, direction, seed and 50 components, without swell. `realistic-time`
//! times that many realistic runs against as many ideal ones (the first mode's run),
//! interleaved, in thread CPU time (`clock_gettime`; wall clock off 64-bit Linux), and
//! prints the best and the median of each, their ratio, and each run's rms heading
//! error (to check that a run from Python is the same run): `benches/bench_python.py`
//! reads those lines for its Python / Rust ratio.
//!
//!
//! `cos2` runs the first mode's configuration in the realistic run's cos² sea (what
//! spreading costs the wave sums), and `plant` the realistic run less its sensors and
//! estimator (flap limits, the controllers' limits at the stops, turn limits, cos² sea:
//! what the realistic plant costs beside its measurements), `no-estimator` the realistic
//! run less its estimator (what the sensors add to `plant`); `cos2-time`, `plant-time` and
//! `no-estimator-time` time them against the ideal run as `realistic-time` does.
use fshv_core::control::TurnLimits;
use fshv_core::plant::{flap_limits::FlapLimits, sensors::SensorSpec};
use fshv_core::sea::spreading::Spreading;
use fshv_core::sea::{Components, Spectrum};
use fshv_core::sim::{EstimatorConfig, RunOptions, SimConfig, Simulator};

fn main() {
    let mut args = std::env::args().skip(1);
    let runs: usize = args
        .next()
        .map_or(1, |a| a.parse().expect("a number of runs"));
    let mode = args.next().unwrap_or_default();
    let sim = Simulator::new(SimConfig::default()).expect("the default configuration");
    let sea = if mode == "calm" {
        Components::default()
    } else {
        Components::equal_energy(Spectrum::Ittc, 1.5, 50, 30f64.to_radians(), 1, true)
            .expect("the bench's sea")
    };
    let o = RunOptions {
        course: 60f64.to_radians(),
        duration: 60.0,
        decimate: 0,
        ..Default::default()
    };
    if mode == "time" {
        time_against_floor(&sim, &sea, &o, runs.max(1));
        return;
    }
    if let Some(name) = mode.strip_suffix("-time") {
        let (other, other_sea) = configuration(name, &sim, &sea);
        time_against_ideal(&sim, &sea, (name, &other, &other_sea), &o, runs.max(1));
        return;
    }
    let (sim, sea) = configuration(&mode, &sim, &sea);
    let mut yaw_rms = 0.0;
    for _ in 0..runs {
        let log = sim.run(&o, &sea).expect("a valid run");
        yaw_rms = log.metrics.rms_heading_error_deg;
    }
    println!("{runs} run(s), rms heading error {yaw_rms} deg");
}

/// `runs` runs and floors in turns; prints best and median of each, ms.
fn time_against_floor(sim: &Simulator, sea: &Components, o: &RunOptions, runs: usize) {
    use std::hint::black_box;
    use std::time::Instant;
    let field = sim.wave_field(sea).expect("the bench's field");
    let floor = || field.floor_workload();
    let (mut t_run, mut t_floor) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let t0 = Instant::now();
        black_box(sim.run(o, sea).expect("a valid run").metrics);
        t_run.push(t0.elapsed().as_secs_f64() * 1e3);
        let t0 = Instant::now();
        floor();
        t_floor.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[0], v[v.len() / 2])
    };
    let ((rb, rm), (fb, fm)) = (stats(&mut t_run), stats(&mut t_floor));
    println!(
        "{runs} runs / floors: best {rb:.2} / {fb:.2} ms = {:.3}x, median {rm:.2} / {fm:.2} ms = {:.3}x",
        rb / fb,
        rm / fm
    );
    // what benches/libmvec/wave_sums.c's checksum is compared with
    println!("floor checksum (sum of the roll moments): {:.12e}", floor());
}

/// Issue 23's realistic configuration (as `tick/realistic` in `benches/sim.rs`) and its
/// cos² sea (the bench's sea, spread).
fn realistic() -> (Simulator, Components) {
    let stops = FlapLimits::TYPICAL.delta_max;
    let cfg = SimConfig {
        plant_limits: FlapLimits::TYPICAL,
        sensors: SensorSpec::TYPICAL,
        estimator: Some(EstimatorConfig::TYPICAL),
        delta_max: stops,
        u_max: Some([1.0; 2]),
        reference_r_max: TurnLimits::TYPICAL.r_max,
        reference_a_max: TurnLimits::TYPICAL.a_max,
        ..SimConfig::default()
    };
    let sea = Components::equal_energy_spread(
        Spectrum::Ittc,
        1.5,
        50,
        30f64.to_radians(),
        1,
        true,
        Some(Spreading::Cos2),
    )
    .expect("the realistic sea");
    (
        Simulator::new(cfg).expect("the realistic configuration"),
        sea,
    )
}

/// The simulator and sea of a mode (`realistic`, `cos2`, `plant`: realistic less the
/// sensors and estimator, `no-estimator`: realistic less the estimator; else the ideal
/// run's).
fn configuration(mode: &str, ideal: &Simulator, sea: &Components) -> (Simulator, Components) {
    match mode {
        "realistic" => realistic(),
        "cos2" => (ideal.clone(), realistic().1),
        "plant" => {
            let (real, short) = realistic();
            let cfg = SimConfig {
                sensors: SensorSpec::NONE,
                estimator: None,
                ..*real.config()
            };
            (Simulator::new(cfg).expect("the realistic plant"), short)
        }
        "no-estimator" => {
            let (real, short) = realistic();
            let cfg = SimConfig {
                estimator: None,
                ..*real.config()
            };
            (Simulator::new(cfg).expect("the realistic plant"), short)
        }
        _ => (ideal.clone(), sea.clone()),
    }
}

/// This thread's CPU time, s (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`, what Python's
/// `time.process_time` reads for the process), or None off 64-bit Linux.
fn thread_cpu() -> Option<f64> {
    #[cfg(all(target_os = "linux", target_pointer_width = "64"))]
    {
        #[repr(C)]
        struct Timespec {
            tv_sec: i64,
            tv_nsec: i64,
        }
        extern "C" {
            fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
        }
        const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
        let mut ts = Timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: glibc's clock_gettime writes one timespec (two 64-bit fields on 64-bit
        // Linux) through a valid pointer.
        let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
    }
    #[cfg(not(all(target_os = "linux", target_pointer_width = "64")))]
    None
}

/// `runs` ideal runs and as many of `name`'s in turns; prints best and median of each, ms.
fn time_against_ideal(
    ideal: &Simulator,
    sea: &Components,
    (name, real, short): (&str, &Simulator, &Components),
    o: &RunOptions,
    runs: usize,
) {
    use std::hint::black_box;
    use std::time::Instant;
    let cpu = thread_cpu().is_some();
    let clock = || {
        if cpu {
            thread_cpu().unwrap_or(f64::NAN)
        } else {
            static T0: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
            T0.get_or_init(Instant::now).elapsed().as_secs_f64()
        }
    };
    let (mut t_ideal, mut t_real) = (Vec::new(), Vec::new());
    let (mut rms_ideal, mut rms_real) = (f64::NAN, f64::NAN);
    for _ in 0..runs {
        let t0 = clock();
        rms_ideal =
            black_box(ideal.run(o, sea).expect("a valid run").metrics).rms_heading_error_deg;
        t_ideal.push((clock() - t0) * 1e3);
        let t0 = clock();
        rms_real =
            black_box(real.run(o, short).expect("a valid run").metrics).rms_heading_error_deg;
        t_real.push((clock() - t0) * 1e3);
    }
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[0], v[v.len() / 2])
    };
    let ((ib, im), (rb, rm)) = (stats(&mut t_ideal), stats(&mut t_real));
    println!(
        "{runs} ideal / {name} runs ({}): best {ib:.3} / {rb:.3} ms = {:.3}x, median {im:.3} / {rm:.3} ms = {:.3}x",
        if cpu { "thread CPU time" } else { "wall clock" },
        rb / ib,
        rm / im
    );
    println!("rms heading error: ideal {rms_ideal:?} deg, {name} {rms_real:?} deg");
}
