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
//! time`). The same ratio ends `cargo bench -p fshv-core --bench sim -- floor`.
use fshv_core::sea::{Components, Spectrum};
use fshv_core::sim::{RunOptions, SimConfig, Simulator};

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
}
