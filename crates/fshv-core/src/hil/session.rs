//! The plant of a session stepped by commands: [`PlantLoop`] (what the server runs),
//! [`replay`] of a recorded session in process, the [`Record`] a session keeps, and the
//! threaded [`Stepper`] of the FMU. Re-exported from [`server`](super::server).

use super::frame::Sensors;
use super::options::Rate;
use crate::control::CommandHold;
use crate::control::StepFast;
use crate::error::{check, Result};
use crate::plant::sensors::Sensors as SensorModel;
use crate::sea::{Components, WaveField};
use crate::sim::{measure_fast, ticks, Fast, Plant, RunOptions, Simulator};
use nalgebra::Vector2;

/// The plant of one session stepped by commands: one [`apply`](Self::apply) is one step
/// of its [`Rate`]. Shared by the server, [`replay`] and [`Stepper`].
///
/// With a sensor model (MODEL.md §13) its frames carry what the instruments measure, made
/// by the model and noise streams of `Simulator::run` keyed by the same
/// [`RunOptions::noise_seed`]: the slow channels y at each tick, held over the tick (§9),
/// the fast channels z at each substep; the server's own fast loop (slow rate) measures z
/// at the substeps in between. The δ_cmd of a slow-rate client reaches that fast loop
/// through the configured [`CommandHold`] (MODEL.md §15), as in the engine.
pub struct PlantLoop<'a> {
    plant: Plant<'a>,
    fast: Option<Fast<f64>>,
    rate: Rate,
    m: u64,
    n_steps: u64,
    seq: u64,
    last_u: Vector2<f64>,
    fast_refused: u64,
    stopped: Option<String>,
    /// The sensor model (None: the frames carry the states exactly).
    model: Option<SensorModel>,
    /// The frame of the current step: the measurements made when it became current.
    frame: Sensors,
    /// Slow rate: δ_cmd of each substep (MODEL.md §15).
    hold: CommandHold<f64>,
}

impl<'a> PlantLoop<'a> {
    /// The plant of `sim` in `field` with the options `o` (its duration fixes the number
    /// of steps, its noise seed the sensors' noise), stepped at `rate`.
    pub fn new(
        sim: &'a Simulator,
        field: &'a WaveField,
        o: &RunOptions,
        rate: Rate,
    ) -> Result<Self> {
        let cfg = sim.config();
        let plant = Plant::new(sim, field, o)?;
        let m = cfg.fast_substeps as u64;
        let n = ticks(o.duration, cfg.slow_dt) as u64;
        let (fast, n_steps) = match rate {
            Rate::Fast => (None, n * m),
            Rate::Slow => (Some(sim.controllers::<f64>()?.1), n),
        };
        let mut lp = Self {
            plant,
            fast,
            rate,
            m,
            n_steps,
            seq: 0,
            last_u: Vector2::zeros(),
            fast_refused: 0,
            stopped: None,
            model: sim.sensors(o)?,
            frame: Sensors::default(),
            hold: CommandHold::new(cfg.command_hold, cfg.fast_substeps),
        };
        lp.measure();
        Ok(lp)
    }

    /// Makes the current step's frame: y sampled at a tick (kept over it), z now.
    fn measure(&mut self) {
        let x = self.truth();
        let mut f = Sensors {
            t: x.t,
            ..self.frame
        };
        if self.rate == Rate::Slow || self.seq % self.m == 0 {
            let y = [x.roll, x.yaw, x.roll_rate, x.yaw_rate];
            let y = self.model.as_mut().map_or(y, |s| s.slow(y));
            [f.roll, f.yaw, f.roll_rate, f.yaw_rate] = y;
        }
        let (z1, z2) = (x.delta.into(), x.delta_rate.into());
        let (z1, z2) = match self.model.as_mut() {
            Some(s) => measure_fast(s, z1, z2),
            None => (z1, z2),
        };
        f.delta = [z1[0], z1[1]];
        f.delta_rate = [z2[0], z2[1]];
        self.frame = f;
    }

    /// The step whose sensors are current (0 ..= [`steps`](Self::steps)).
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// Steps in the session.
    pub fn steps(&self) -> u64 {
        self.n_steps
    }

    /// True once every step is taken, or the plant stopped (see [`stopped`](Self::stopped)).
    pub fn done(&self) -> bool {
        self.seq >= self.n_steps || self.stopped.is_some()
    }

    /// Why the plant stopped early: non-finite, or rolled past 90°.
    pub fn stopped(&self) -> Option<&str> {
        self.stopped.as_deref()
    }

    /// Slow rate only: fast-loop samples the server's controller refused (u_c held).
    pub fn fast_refused(&self) -> u64 {
        self.fast_refused
    }

    /// What the sensors read now: the frame of the current step (the measured values
    /// with a sensor model, else the states; the vessel's as of the current tick).
    pub fn sensors(&self) -> Sensors {
        self.frame
    }

    /// Whether the plant has a sensor model (MODEL.md §13): its frames are then
    /// measurements, not [`truth`](Self::truth).
    pub fn has_sensor_model(&self) -> bool {
        self.model.is_some()
    }

    /// The true states now, in the frame's layout (the vessel's at the current tick):
    /// what the sensors measure.
    pub fn truth(&self) -> Sensors {
        let p = &self.plant;
        let y = p.sensors();
        let (z1, z2) = p.flaps();
        Sensors {
            t: p.time(),
            roll: y.roll,
            yaw: y.yaw,
            roll_rate: y.roll_rate,
            yaw_rate: y.yaw_rate,
            delta: [z1[0], z1[1]],
            delta_rate: [z2[0], z2[1]],
        }
    }

    /// One step with the command `cmd` (u_c for [`Rate::Fast`], δ_cmd for [`Rate::Slow`]).
    pub fn apply(&mut self, cmd: [f64; 2]) -> Result<()> {
        check(
            "plant step",
            self.seq as f64,
            !self.done(),
            "a step of a session still running",
        )?;
        let cmd = Vector2::new(cmd[0], cmd[1]);
        match self.fast.as_mut() {
            None => self.plant.servo_substep(&cmd)?,
            Some(fast) => {
                self.hold.set(cmd);
                for j in 0..self.m as usize {
                    // substep 0 measured as its frame went out, the others now
                    let (z1, z2) = match (j, self.model.as_mut()) {
                        (0, _) => (self.frame.delta.into(), self.frame.delta_rate.into()),
                        (_, Some(s)) => {
                            let (z1, z2) = self.plant.flaps();
                            measure_fast(s, z1, z2)
                        }
                        (_, None) => self.plant.flaps(),
                    };
                    match fast.step_fast(&self.hold.at(j), &z1, &z2) {
                        Ok(out) => self.last_u = out.u_c,
                        Err(_) => self.fast_refused += 1,
                    }
                    self.plant.servo_substep(&self.last_u)?;
                }
            }
        }
        self.seq += 1;
        if self.rate == Rate::Slow || self.seq % self.m == 0 {
            self.plant.vessel_step()?;
            let (x, (z1, z2)) = (self.plant.state(), self.plant.flaps());
            if !x
                .iter()
                .chain(z1.iter())
                .chain(z2.iter())
                .all(|v| v.is_finite())
            {
                self.stopped = Some("the state became non-finite".into());
            } else if x[0].abs() > core::f64::consts::FRAC_PI_2 {
                self.stopped = Some(format!(
                    "rolled past 90 deg (roll = {:.1} deg)",
                    x[0].to_degrees()
                ));
            }
        }
        self.measure();
        Ok(())
    }
}

/// Runs the recorded `commands` through a fresh in-process plant: the sensor frames it
/// gives (one more than commands: the last is the end state). A lock-stepped session's
/// [`Record::sensors`](super::server::Record::sensors) equals this bit for bit.
pub fn replay(
    sim: &Simulator,
    sea: &Components,
    o: &RunOptions,
    rate: Rate,
    commands: &[[f64; 2]],
) -> Result<Vec<[f64; 9]>> {
    let field = sim.wave_field(sea)?;
    let mut lp = PlantLoop::new(sim, &field, o, rate)?;
    let mut out = Vec::with_capacity(commands.len() + 1);
    out.push(lp.sensors().to_array());
    for c in commands {
        if lp.done() {
            break;
        }
        lp.apply(*c)?;
        out.push(lp.sensors().to_array());
    }
    Ok(out)
}

/// The plant stepped in process on a thread of its own, which owns the simulator and
/// the wave field (a [`Plant`] borrows them): the stepping plant of the FMU.
pub struct Stepper {
    cmd: Option<std::sync::mpsc::SyncSender<[f64; 2]>>,
    out: std::sync::mpsc::Receiver<core::result::Result<(Sensors, bool), crate::Error>>,
    thread: Option<std::thread::JoinHandle<()>>,
    sensors: Sensors,
    done: bool,
}

impl Stepper {
    /// The plant of `sim` in the sea `sea` with the options `o`, stepped at `rate`.
    pub fn start(sim: Simulator, sea: Components, o: RunOptions, rate: Rate) -> Result<Self> {
        use std::sync::mpsc::sync_channel;
        let (cmd_tx, cmd_rx) = sync_channel::<[f64; 2]>(1);
        let (out_tx, out_rx) = sync_channel(1);
        let thread = std::thread::spawn(move || {
            let field = match sim.wave_field(&sea) {
                Ok(f) => f,
                Err(e) => {
                    let _ = out_tx.send(Err(e));
                    return;
                }
            };
            let mut lp = match PlantLoop::new(&sim, &field, &o, rate) {
                Ok(lp) => lp,
                Err(e) => {
                    let _ = out_tx.send(Err(e));
                    return;
                }
            };
            let _ = out_tx.send(Ok((lp.sensors(), lp.done())));
            for c in cmd_rx {
                let r = lp.apply(c).map(|()| (lp.sensors(), lp.done()));
                if out_tx.send(r).is_err() {
                    return;
                }
            }
        });
        let first = out_rx.recv().map_err(|_| crate::Error::Cancelled)?;
        let (sensors, done) = match first {
            Ok(v) => v,
            Err(e) => {
                let _ = thread.join();
                return Err(e);
            }
        };
        Ok(Self {
            cmd: Some(cmd_tx),
            out: out_rx,
            thread: Some(thread),
            sensors,
            done,
        })
    }

    /// What the sensors read now.
    pub fn sensors(&self) -> Sensors {
        self.sensors
    }

    /// True once the duration is simulated (or the plant stopped).
    pub fn done(&self) -> bool {
        self.done
    }

    /// One step with `cmd` (u_c or δ_cmd, by rate); the sensors after it.
    pub fn step(&mut self, cmd: [f64; 2]) -> Result<Sensors> {
        let sent = self.cmd.as_ref().map(|tx| tx.send(cmd).is_ok());
        if sent != Some(true) {
            return Err(crate::Error::Cancelled);
        }
        let (s, done) = self.out.recv().map_err(|_| crate::Error::Cancelled)??;
        self.sensors = s;
        self.done = done;
        Ok(s)
    }
}

impl Drop for Stepper {
    fn drop(&mut self) {
        self.cmd = None; // ends the thread's loop
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
