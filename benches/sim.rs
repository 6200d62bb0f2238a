//! Criterion benchmarks of the engine (`cargo bench -p fshv-core --bench sim`):
//!
//! - `wave_moment/50`: one evaluation of τ_w with 50 components (four per slow tick),
//!   and `wave_moment/50_reference`, the same by MODEL.md §8's formula with std sin/cos
//!   (the code before the vectorised path: its before/after);
//! - `tick/50_components`: one slow tick of MODEL.md §9 (controllers, 20 servo substeps,
//!   vessel RK4 with the waves at every stage), RISE + DOB, Hs = 1.5 m;
//! - `tick/calm`: the same tick without waves;
//! - `tick/50_components_cos2`: the 50-component tick in a short-crested sea (MODEL.md
//!   §14, `cos2` spreading: each component its own direction), against
//!   `tick/50_components`;
//! - `run_60s/50_components`: a whole 60 s, 60° course change in that sea, metrics only;
//! - `floor/24000_wave_moments`: the wave-moment work of that run alone, 24,000
//!   evaluations of MODEL.md §8 with 50 components (4 RK4 stages × 6,000 ticks) along a
//!   turn, in the form the run uses (the field's AVX2 kernel): the run's floor;
//! - `monte_carlo/16x60s_{1,2}_workers`: 16 Monte Carlo runs of 60 s (Hs 0.5–2.5 m, any
//!   direction, 50 components, 20 % vessel and 10 % servo uncertainty) on one and two
//!   threads: runs/s per core and the 2-worker scaling.
//! - `tick_realistic/*`: the 50-component tick with one addition each (MODEL.md §12 flap
//!   limits, §13 typical or slow-only sensors, §16 turn limits): their cost per slow tick.
//! - `tick/{ideal,limits,sensors,sensors+estimator,realistic}`: issue 23's ladder, on the
//!   50-component tick: the ideal plant; + typical flap limits; + typical sensors (no
//!   limits); + the typical slow estimator on those sensors (MODEL.md §17); realistic:
//!   all of these with the typical turn limits, the controllers' limits at the stops
//!   (`realistic_settings()`: δ_max = the stops, u_max = 1) and the cos² sea;
//! - `run_60s/sensors_typical` and `run_60s/sensors_typical+estimator`: the 60 s run
//!   with the typical sensors, without and with the typical estimator (issue 21: the
//!   estimator may add at most 15 %); the ratio is printed, best of 20 interleaved.
//! - `sensors/84_normals`: the 84 standard normals of a slow tick (issue 23: at most 300
//!   ns in all), through the sensor model with σ = 1 on all eight channels and nothing
//!   else, so that every normal is drawn, transformed and used: `slow` once and `fast`
//!   20 times on fixed inputs;
//! - `sensors/typical_tick`: the sensor model's whole cost per slow tick with the typical
//!   sensors (the slow delay lines, the encoders' quantisation, the noise; the two
//!   channels without noise draw their words and skip the transform).
use criterion::{criterion_group, criterion_main, Criterion};
use fshv_core::batch::{run_range, BatchSpec, SeaDistribution, Uncertainty};
use fshv_core::control::TurnLimits;
use fshv_core::model::VesselModel;
use fshv_core::plant::{
    flap_limits::FlapLimits,
    sensors::{SensorSpec, Sensors},
};
use fshv_core::sea::spreading::Spreading;
use fshv_core::sea::{Components, Spectrum, WaveField};
use fshv_core::sim::{Engine, EstimatorConfig, RunOptions, SimConfig, Simulator};
use std::hint::black_box;

fn sea() -> Components {
    Components::equal_energy(Spectrum::Ittc, 1.5, 50, 30f64.to_radians(), 1, true).unwrap()
}

fn options(duration: f64) -> RunOptions {
    RunOptions {
        course: 60f64.to_radians(),
        duration,
        decimate: 0,
        ..Default::default()
    }
}

/// One slow tick; the engine restarts every 60 s so that states and times stay typical.
fn bench_tick(c: &mut Criterion, name: &str, sim: &Simulator, field: &WaveField, o: &RunOptions) {
    let mut eng = Engine::<f64>::new(sim, field, o).unwrap();
    let mut n = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            if n == 6000 {
                eng = Engine::<f64>::new(sim, field, o).unwrap();
                n = 0;
            }
            n += 1;
            black_box(eng.tick(false, None).is_ok())
        })
    });
}

fn benches(c: &mut Criterion) {
    let cfg = SimConfig::default();
    let sim = Simulator::new(cfg).unwrap();
    let sea = sea();
    let plant = VesselModel::new(cfg.plant_vessel).unwrap();
    let field = WaveField::new(&sea, &cfg.wave_geometry, &plant).unwrap();

    let reference = field.clone().with_reference_formula();
    for (name, f) in [
        ("wave_moment/50", &field),
        ("wave_moment/50_reference", &reference),
    ] {
        let mut k = 0u64;
        c.bench_function(name, |b| {
            b.iter(|| {
                // a state along a turn, so nothing is loop-invariant
                k += 1;
                let t = (k % 6000) as f64 * 0.01;
                black_box(f.moment(black_box(t), 23.15 * t, 0.3 * t, 0.01 * t))
            })
        });
    }

    // The sensor model's tick: 4 slow + 20 × 4 fast normals.
    let unit = SensorSpec {
        noise: [Some(1.0); 8],
        ..SensorSpec::NONE
    };
    for (name, spec) in [
        ("sensors/84_normals", unit),
        ("sensors/typical_tick", SensorSpec::TYPICAL),
    ] {
        let mut sensors = Sensors::new(&spec, 1, 0.01).unwrap();
        let (y, z) = ([0.01, 0.5, -0.02, 0.003], [0.02, -0.01, 0.1, -0.05]);
        c.bench_function(name, |b| {
            b.iter(|| {
                let mut acc = sensors.slow(black_box(y));
                for _ in 0..20 {
                    let m = sensors.fast(black_box(z));
                    for (a, v) in acc.iter_mut().zip(m) {
                        *a += v;
                    }
                }
                black_box(acc)
            })
        });
    }

    // One tick, and the same tick in calm water (what the rest of the scheme costs).
    let o = options(60.0);
    bench_tick(c, "tick/50_components", &sim, &field, &o);
    let calm = WaveField::new(&Components::default(), &cfg.wave_geometry, &plant).unwrap();
    bench_tick(c, "tick/calm", &sim, &calm, &o);
    let short = Components::equal_energy_spread(
        Spectrum::Ittc,
        1.5,
        50,
        30f64.to_radians(),
        1,
        true,
        Some(Spreading::Cos2),
    )
    .unwrap();
    let short = WaveField::new(&short, &cfg.wave_geometry, &plant).unwrap();
    bench_tick(c, "tick/50_components_cos2", &sim, &short, &o);

    // The realistic plant's additions, one at a time, on the same tick.
    let mut slow_only = SensorSpec::TYPICAL;
    for ch in 4..8 {
        (slow_only.noise[ch], slow_only.quantum[ch]) = (None, None);
    }
    let realistic = [
        (
            "tick_realistic/flap_limits",
            SimConfig {
                plant_limits: FlapLimits::TYPICAL,
                ..cfg
            },
        ),
        (
            "tick_realistic/sensors_typical",
            SimConfig {
                sensors: SensorSpec::TYPICAL,
                ..cfg
            },
        ),
        (
            "tick_realistic/sensors_slow_only",
            SimConfig {
                sensors: slow_only,
                ..cfg
            },
        ),
        (
            "tick_realistic/turn_limits",
            SimConfig {
                reference_r_max: TurnLimits::TYPICAL.r_max,
                reference_a_max: TurnLimits::TYPICAL.a_max,
                ..cfg
            },
        ),
    ];
    for (name, cfg) in realistic {
        bench_tick(c, name, &Simulator::new(cfg).unwrap(), &field, &o);
    }

    // Issue 23's ladder of per-tick costs, ideal to realistic.
    let sensors = SimConfig {
        sensors: SensorSpec::TYPICAL,
        ..cfg
    };
    let estimated = SimConfig {
        estimator: Some(EstimatorConfig::TYPICAL),
        ..sensors
    };
    let stops = FlapLimits::TYPICAL.delta_max;
    let realistic = SimConfig {
        plant_limits: FlapLimits::TYPICAL,
        delta_max: stops,
        u_max: Some([1.0; 2]),
        reference_r_max: TurnLimits::TYPICAL.r_max,
        reference_a_max: TurnLimits::TYPICAL.a_max,
        ..estimated
    };
    let ladder = [
        ("tick/ideal", cfg, &field),
        (
            "tick/limits",
            SimConfig {
                plant_limits: FlapLimits::TYPICAL,
                ..cfg
            },
            &field,
        ),
        ("tick/sensors", sensors, &field),
        ("tick/sensors+estimator", estimated, &field),
        ("tick/realistic", realistic, &short),
    ];
    for (name, cfg, field) in ladder {
        bench_tick(c, name, &Simulator::new(cfg).unwrap(), field, &o);
    }

    let mut g = c.benchmark_group("run_60s");
    g.sample_size(20);
    g.bench_function("50_components", |b| {
        b.iter(|| black_box(sim.run(&o, black_box(&sea)).unwrap().metrics))
    });
    let (sim_sensors, sim_estimated) = (
        Simulator::new(sensors).unwrap(),
        Simulator::new(estimated).unwrap(),
    );
    for (name, s) in [
        ("sensors_typical", &sim_sensors),
        ("sensors_typical+estimator", &sim_estimated),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(s.run(&o, black_box(&sea)).unwrap().metrics))
        });
    }
    g.finish();
    // Issue 21's must-hold, best of 20 each, interleaved so that both see the same load.
    let (mut t_plain, mut t_est) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..20 {
        for (s, best) in [(&sim_sensors, &mut t_plain), (&sim_estimated, &mut t_est)] {
            let t0 = std::time::Instant::now();
            black_box(s.run(&o, &sea).unwrap().metrics);
            *best = best.min(t0.elapsed().as_secs_f64());
        }
    }
    println!(
        "run_60s typical sensors: {:.2} ms, + estimator {:.2} ms: +{:.1} % (best of 20 each; at most 15 %)",
        t_plain * 1e3,
        t_est * 1e3,
        100.0 * (t_est / t_plain - 1.0)
    );

    let floor = || field.floor_workload();
    let mut g = c.benchmark_group("floor");
    g.sample_size(20);
    g.bench_function("24000_wave_moments", |b| b.iter(floor));
    g.finish();
    // The ratio itself, best of 20 each, interleaved so that both see the same load.
    let (mut t_run, mut t_floor) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..20 {
        let t0 = std::time::Instant::now();
        black_box(sim.run(&o, &sea).unwrap().metrics);
        t_run = t_run.min(t0.elapsed().as_secs_f64());
        let t0 = std::time::Instant::now();
        floor();
        t_floor = t_floor.min(t0.elapsed().as_secs_f64());
    }
    println!(
        "run_60s / floor: {:.2} ms / {:.2} ms = {:.2}x (best of 20 each)",
        t_run * 1e3,
        t_floor * 1e3,
        t_run / t_floor
    );

    let u = Uncertainty {
        vessel: [0.2; 20],
        servo: [0.1; 4],
        ..Default::default()
    };
    let spec = BatchSpec {
        config: cfg,
        sea: Some(SeaDistribution {
            n_components: 50,
            ..SeaDistribution::new((0.5, 2.5), (0.0, 360.0))
        }),
        uncertainty: u,
        course: 60f64.to_radians(),
        course_steps: Default::default(),
        duration: 60.0,
        disturbance: Default::default(),
        seed: 1,
        decimate: 0,
    };
    let mut g = c.benchmark_group("monte_carlo");
    g.sample_size(10);
    for workers in [1, 2] {
        g.bench_function(format!("16x60s_{workers}_workers"), |b| {
            b.iter(|| black_box(run_range(&spec, 0..16, workers).unwrap().len()))
        });
    }
    g.finish();
}

criterion_group!(sim, benches);
criterion_main!(sim);
