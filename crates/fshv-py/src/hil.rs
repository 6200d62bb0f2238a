//! The plant in the loop (docs/hil.md): `PlantServer` (the UDP server, serving on a Rust
//! thread: the GIL is never held while it serves), `hil_client` (the configured f64
//! controllers as firmware over the socket) and `Stepper` (the plant stepped in process,
//! for the FMU).
use crate::convert::*;
use crate::error::*;
use crate::params::*;
use crate::sea::*;
use crate::sim::{disturbance_of, initial_of};
use fshv_core::hil::client::{self, Client, Firmware};
use fshv_core::hil::frame::{FrameError, Sensors};
use fshv_core::hil::server::{HilError, PlantServer, Rate, Report, ServerOptions, Stepper};
use fshv_core::sea::Components;
use fshv_core::sim::{RunOptions, Simulator};
use numpy::PyArray1;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTimeoutError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

fn hil_error(e: HilError) -> PyErr {
    match e {
        HilError::Invalid(e) => value_error(e),
        HilError::Io(e) => PyOSError::new_err(format!("HIL socket: {e}")),
    }
}

// Extractors of the arguments with a default (`from_py_with` takes a function, not the
// argument's name): a value out of range is a ValueError naming it, where pyo3's own
// conversion raises a bare OverflowError.
fn command_timeout_of(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    float_of(obj, "command_timeout")
}

fn client_timeout_of(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    float_of(obj, "timeout")
}

fn rate_of(s: &str) -> PyResult<Rate> {
    s.parse().map_err(|()| {
        PyValueError::new_err(format!(
            "invalid rate = {s:?}: must be \"fast\" or \"slow\""
        ))
    })
}

/// The simulator, sea and run options of a session from the Python arguments.
fn session_of(
    config: &Bound<'_, PyAny>,
    duration: &Bound<'_, PyAny>,
    components: Option<&Bound<'_, PyAny>>,
    servo_disturbance: Option<&Bound<'_, PyAny>>,
    initial: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Simulator, Components, RunOptions)> {
    let sim =
        Simulator::new(config_of(&as_dict(config, "Simulator config")?)?).map_err(value_error)?;
    let sea = match components.filter(|c| !c.is_none()) {
        Some(c) => components_of(c)?,
        None => Components::default(),
    };
    let o = RunOptions {
        duration: float_of(duration, "duration")?,
        disturbance: disturbance_of(servo_disturbance)?,
        initial: initial_of(initial)?,
        decimate: 1,
        fast_log: false,
        // the sensors' noise seed, as `Simulator.run`'s `seed` (MODEL.md §13)
        noise_seed: match seed.filter(|s| !s.is_none()) {
            Some(s) => seed_of(s)?,
            None => 0,
        },
        ..Default::default()
    };
    sim.check_options(&o).map_err(value_error)?;
    Ok((sim, sea, o))
}

fn report_dict<'py>(py: Python<'py>, r: Report) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("steps", r.steps)?;
    d.set_item("client", r.client.map(|a| (a.ip().to_string(), a.port())))?;
    d.set_item("stopped", r.stopped)?;
    let k = &r.counters;
    let c = PyDict::new(py);
    for (name, v) in [
        ("frames_sent", k.frames_sent),
        ("applied", k.applied),
        ("held", k.held),
        ("late", k.late),
        ("lost", k.lost()),
        ("duplicate", k.duplicate),
        ("out_of_order", k.out_of_order),
        ("wrong_kind", k.wrong_kind),
        ("foreign", k.foreign),
        ("malformed", k.malformed_total()),
        ("fast_refused", k.fast_refused),
    ] {
        c.set_item(name, v)?;
    }
    let by = PyDict::new(py);
    for (e, n) in FrameError::ALL.iter().zip(k.malformed) {
        by.set_item(e.name(), n)?;
    }
    c.set_item("malformed_by_reason", by)?;
    d.set_item("counters", c)?;
    let t = &r.timing;
    let tm = PyDict::new(py);
    tm.set_item("period_s", t.period_s)?;
    tm.set_item("samples", t.samples)?;
    tm.set_item("p50_s", t.p50_s)?;
    tm.set_item("p99_s", t.p99_s)?;
    tm.set_item("max_s", t.max_s)?;
    tm.set_item("deadline_misses", t.deadline_misses)?;
    tm.set_item("elapsed_s", t.elapsed_s)?;
    d.set_item("timing", tm)?;
    match r.record {
        Some(rec) => {
            let rd = PyDict::new(py);
            let sensors = rows(py, rec.sensors);
            rd.set_item("sensors", &sensors)?;
            rd.set_item("commands", pairs(py, rec.commands))?;
            rd.set_item("held", PyArray1::from_vec(py, rec.held))?;
            // without a sensor model the frames are the states: the same array
            if rec.truth.is_empty() {
                rd.set_item("truth", sensors)?;
            } else {
                rd.set_item("truth", rows(py, rec.truth))?;
            }
            d.set_item("record", rd)?;
        }
        None => d.set_item("record", py.None())?,
    }
    Ok(d)
}

enum State {
    Ready(Box<PlantServer>),
    Serving(JoinHandle<Result<Report, HilError>>),
    Finished(Result<Box<Report>, String>),
    Taken,
}

/// One session's plant server; serves on its own thread from `start()`.
#[pyclass(module = "fshv._core", name = "PlantServer")]
pub(crate) struct PyPlantServer {
    address: (String, u16),
    stop: Arc<AtomicBool>,
    state: Mutex<State>,
}

impl PyPlantServer {
    /// The state, locked; only ever held with the GIL and never across a wait for it.
    fn state(&self) -> PyResult<MutexGuard<'_, State>> {
        locked(&self.state, "PlantServer")
    }

    /// Joins the serving thread (without the GIL) and keeps its outcome. The lock is not
    /// held while joining: another thread's `running` (GIL held, waiting for the lock)
    /// would otherwise keep this one from taking the GIL back.
    fn join(&self, py: Python<'_>) -> PyResult<()> {
        let h = {
            let mut st = self.state()?;
            match std::mem::replace(&mut *st, State::Taken) {
                State::Serving(h) => h,
                other => {
                    *st = other;
                    return Ok(());
                }
            }
        };
        let out = py.detach(|| h.join());
        *self.state()? = State::Finished(match out {
            Ok(r) => r.map(Box::new).map_err(|e| e.to_string()),
            Err(_) => Err("the server thread panicked".into()),
        });
        Ok(())
    }

    fn outcome<'py>(&self, py: Python<'py>, st: &mut State) -> PyResult<Bound<'py, PyDict>> {
        match std::mem::replace(st, State::Taken) {
            State::Finished(Ok(r)) => report_dict(py, *r),
            State::Finished(Err(e)) => Err(PyOSError::new_err(e)),
            State::Ready(s) => {
                *st = State::Ready(s);
                Err(PyRuntimeError::new_err("the server was not started"))
            }
            _ => Err(PyRuntimeError::new_err("the report was already taken")),
        }
    }
}

#[pymethods]
impl PyPlantServer {
    #[new]
    #[pyo3(signature = (config, duration, host = "127.0.0.1", port = 0, components = None, servo_disturbance = None, initial = None, rate = "fast", pace = "lockstep", hello_timeout = None, command_timeout = 1.0, record = true, seed = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        config: &Bound<'_, PyAny>,
        duration: &Bound<'_, PyAny>,
        host: &str,
        #[pyo3(from_py_with = port_of)] port: u16,
        components: Option<&Bound<'_, PyAny>>,
        servo_disturbance: Option<&Bound<'_, PyAny>>,
        initial: Option<&Bound<'_, PyAny>>,
        rate: &str,
        pace: &str,
        hello_timeout: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = command_timeout_of)] command_timeout: f64,
        record: bool,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (sim, sea, o) = session_of(
            config,
            duration,
            components,
            servo_disturbance,
            initial,
            seed,
        )?;
        let cfg = ServerOptions {
            rate: rate_of(rate)?,
            pace: pace.parse().map_err(|()| {
                PyValueError::new_err(format!(
                    "invalid pace = {pace:?}: must be \"lockstep\", \"realtime\" or \"free\""
                ))
            })?,
            hello_timeout_s: match hello_timeout {
                Some(t) => float_of(t, "hello_timeout")?,
                None => f64::INFINITY,
            },
            command_timeout_s: command_timeout,
            record,
        };
        let server = PlantServer::bind((host, port), sim, &sea, o, cfg).map_err(hil_error)?;
        let a = server
            .local_addr()
            .map_err(|e| PyOSError::new_err(e.to_string()))?;
        Ok(Self {
            address: (a.ip().to_string(), a.port()),
            stop: Arc::new(AtomicBool::new(false)),
            state: Mutex::new(State::Ready(Box::new(server))),
        })
    }

    /// (host, port) the server is bound to.
    #[getter]
    fn address(&self) -> (String, u16) {
        self.address.clone()
    }

    /// True while the session is being served.
    #[getter]
    fn running(&self) -> PyResult<bool> {
        Ok(matches!(&*self.state()?, State::Serving(h) if !h.is_finished()))
    }

    /// Starts serving on a thread of its own.
    fn start(&self) -> PyResult<()> {
        let mut st = self.state()?;
        match std::mem::replace(&mut *st, State::Taken) {
            State::Ready(server) => {
                let stop = self.stop.clone();
                *st = State::Serving(std::thread::spawn(move || server.serve(&stop)));
                Ok(())
            }
            other => {
                *st = other;
                Err(PyRuntimeError::new_err("the server was already started"))
            }
        }
    }

    /// Waits for the session to end, at most `timeout` s (None: until it ends), running
    /// Python's signal handlers every 20 ms: a KeyboardInterrupt stops the server first.
    /// The report, or None if still serving at the timeout.
    #[pyo3(signature = (timeout = None))]
    fn wait<'py>(
        &self,
        py: Python<'py>,
        timeout: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let timeout = timeout.map(|t| float_of(t, "timeout")).transpose()?;
        if let Some(t) = timeout.filter(|t| t.is_nan() || *t < 0.0) {
            // NaN would never time out, and a negative wait has no meaning
            return Err(PyValueError::new_err(format!(
                "invalid timeout = {t}: must be >= 0 (s), or None to wait until the end"
            )));
        }
        let t0 = Instant::now();
        loop {
            let finished = match &*self.state()? {
                State::Serving(h) => h.is_finished(),
                _ => true,
            };
            if finished {
                self.join(py)?;
                return self.outcome(py, &mut *self.state()?).map(Some);
            }
            if timeout.is_some_and(|t| t0.elapsed().as_secs_f64() >= t) {
                return Ok(None);
            }
            py.detach(|| std::thread::sleep(Duration::from_millis(20)));
            if let Err(e) = py.check_signals() {
                self.stop.store(true, Ordering::Relaxed);
                self.join(py)?;
                return Err(e);
            }
        }
    }

    /// Stops the session (the server sends its end frame) and returns the report.
    fn stop<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.stop.store(true, Ordering::Relaxed);
        {
            let mut st = self.state()?;
            if let State::Ready(_) = &*st {
                *st = State::Finished(Ok(Box::new(Report {
                    stopped: Some("stopped before it was started".into()),
                    ..Default::default()
                })));
            }
        }
        self.join(py)?;
        self.outcome(py, &mut *self.state()?)
    }
}

impl Drop for PyPlantServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Ok(st) = self.state.get_mut() {
            if let State::Serving(h) = std::mem::replace(st, State::Taken) {
                let _ = h.join(); // within one receive poll (20 ms)
            }
        }
    }
}

/// Runs the configured controllers (f64) as firmware against the server at
/// (host, port) until its end frame; what the client saw.
#[pyfunction]
#[pyo3(signature = (host, port, config, course, rate = "fast", timeout = 10.0))]
pub(crate) fn hil_client<'py>(
    py: Python<'py>,
    host: &str,
    #[pyo3(from_py_with = port_of)] port: u16,
    config: &Bound<'py, PyAny>,
    course: &Bound<'py, PyAny>,
    rate: &str,
    #[pyo3(from_py_with = client_timeout_of)] timeout: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let course = float_of(course, "course")?;
    let sim =
        Simulator::new(config_of(&as_dict(config, "Simulator config")?)?).map_err(value_error)?;
    let rate = rate_of(rate)?;
    if !(timeout > 0.0 && timeout <= 86_400.0) {
        return Err(PyValueError::new_err(format!(
            "invalid timeout = {timeout:?}: must be > 0 and <= 86400 (s)"
        )));
    }
    let mut fw = Firmware::new(&sim, course, rate).map_err(value_error)?;
    let host = host.to_string();
    let rep = py
        .detach(|| {
            let mut c = Client::connect((host.as_str(), port), Duration::from_secs_f64(timeout))?;
            client::run(&mut c, &mut fw)
        })
        .map_err(|e| match e.kind() {
            // Client::recv's read timeout
            std::io::ErrorKind::TimedOut => PyTimeoutError::new_err(format!(
                "HIL client: no frame from the server within timeout = {timeout} s"
            )),
            _ => PyOSError::new_err(format!("HIL client: {e}")),
        })?;
    let d = PyDict::new(py);
    d.set_item("answered", rep.answered)?;
    d.set_item("repeated", rep.repeated)?;
    d.set_item("refused", rep.refused)?;
    d.set_item("malformed", rep.malformed)?;
    d.set_item("end_seq", rep.end.map(|e| e.0))?;
    d.set_item("end_sensors", rep.end.map(|e| e.1.to_array().to_vec()))?;
    Ok(d)
}

/// The plant stepped in process (the FMU's): one `step` is T_f with u_c (rate "fast")
/// or T_s with δ_cmd, the configured fast loop running inside (rate "slow").
#[pyclass(module = "fshv._core", name = "Stepper")]
pub(crate) struct PyStepper {
    inner: Mutex<Stepper>,
}

fn tuple9(s: Sensors) -> [f64; 9] {
    s.to_array()
}

#[pymethods]
impl PyStepper {
    #[new]
    #[pyo3(signature = (config, duration, components = None, servo_disturbance = None, initial = None, rate = "slow", seed = None))]
    fn new(
        config: &Bound<'_, PyAny>,
        duration: &Bound<'_, PyAny>,
        components: Option<&Bound<'_, PyAny>>,
        servo_disturbance: Option<&Bound<'_, PyAny>>,
        initial: Option<&Bound<'_, PyAny>>,
        rate: &str,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (sim, sea, o) = session_of(
            config,
            duration,
            components,
            servo_disturbance,
            initial,
            seed,
        )?;
        let rate = rate_of(rate)?;
        Ok(Self {
            inner: Mutex::new(Stepper::start(sim, sea, o, rate).map_err(value_error)?),
        })
    }

    /// The sensors now: (t, roll, yaw, roll_rate, yaw_rate, delta_r, delta_a,
    /// delta_rate_r, delta_rate_a).
    fn sensors(&self) -> PyResult<[f64; 9]> {
        Ok(tuple9(self.stepper()?.sensors()))
    }

    /// True once the duration is simulated (or the plant stopped).
    #[getter]
    fn done(&self) -> PyResult<bool> {
        Ok(self.stepper()?.done())
    }

    /// One step with the command (u_c or δ_cmd, by rate); the sensors after it. With
    /// the GIL held: a step is microseconds, and releasing the GIL while holding the
    /// lock deadlocked another thread's `sensors()` (it waits for the lock, holding the
    /// GIL the step needs to return).
    fn step(&self, command: &Bound<'_, PyAny>) -> PyResult<[f64; 9]> {
        let (r, a): (Bound<'_, PyAny>, Bound<'_, PyAny>) = command.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "command must be a tuple (rudder, aileron), got {}",
                short_repr(command)
            ))
        })?;
        let command = (float_of(&r, "command[0]")?, float_of(&a, "command[1]")?);
        for (i, v) in [command.0, command.1].into_iter().enumerate() {
            if !v.is_finite() {
                // as the wire decoder refuses them: the plant would carry on with NaN
                return Err(PyValueError::new_err(format!(
                    "invalid command[{i}] = {v}: must be finite"
                )));
            }
        }
        self.stepper()?
            .step([command.0, command.1])
            .map(tuple9)
            .map_err(value_error)
    }
}

impl PyStepper {
    /// The stepper, locked (only ever with the GIL held, so no two threads can wait on
    /// each other); an error, not a panic, if a step panicked while holding it.
    fn stepper(&self) -> PyResult<MutexGuard<'_, Stepper>> {
        locked(&self.inner, "Stepper")
    }
}

/// `m` locked, or a RuntimeError naming `what` if a call panicked while holding it.
fn locked<'a, T>(m: &'a Mutex<T>, what: &str) -> PyResult<MutexGuard<'a, T>> {
    m.lock()
        .map_err(|_| PyRuntimeError::new_err(format!("the {what} is unusable: a call panicked")))
}
