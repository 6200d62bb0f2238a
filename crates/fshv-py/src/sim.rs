//! The `Simulator` class: a run's options in, its log out as numpy arrays.
use crate::convert::*;
use crate::error::*;
use crate::interrupt::*;
use crate::params::*;
use crate::sea::*;
use fshv_core::control::CourseSteps;
use fshv_core::metrics::METRIC_NAMES;
use fshv_core::sea::Components;
use fshv_core::sim::{Column, Initial, Log, RunOptions, ServoDisturbance, Simulator};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// d2 from a dict of its parts, or a (rudder, aileron) bias alone (None: no disturbance).
pub(crate) fn disturbance_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<ServoDisturbance> {
    let base = ServoDisturbance::default();
    match obj.filter(|o| !o.is_none()) {
        None => Ok(base),
        Some(o) if o.is_instance_of::<PyDict>() => struct_of(o, "servo_disturbance", base),
        Some(o) => Ok(ServoDisturbance {
            bias: pair_of(o, "servo_disturbance")?,
            ..base
        }),
    }
}

/// Course steps from a sequence of `(t_s, course)` pairs (s, rad; None: none); the core
/// checks their values, naming the step (`course_steps[1].t_s`).
pub(crate) fn course_steps_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<CourseSteps> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(CourseSteps::NONE);
    };
    let not_pairs = || {
        PyTypeError::new_err(format!(
            "course_steps must be a sequence of (t_s, course) pairs, got {}",
            short_repr(obj)
        ))
    };
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyDict>() {
        return Err(not_pairs());
    }
    let mut steps = Vec::new();
    for (i, item) in obj.try_iter().map_err(|_| not_pairs())?.enumerate() {
        let item = item?;
        // a str iterates too, but is no pair
        let pair = if item.is_instance_of::<PyString>() {
            None
        } else {
            item.try_iter()
                .ok()
                .map(|it| it.collect::<PyResult<Vec<_>>>())
                .transpose()?
        };
        let Some([t, course]) = pair.as_deref() else {
            return Err(PyTypeError::new_err(format!(
                "course_steps[{i}] must be a (t_s, course) pair, got {}",
                short_repr(&item)
            )));
        };
        steps.push((
            float_of(t, &format!("course_steps[{i}].t_s"))?,
            float_of(course, &format!("course_steps[{i}].course"))?,
        ));
    }
    CourseSteps::new(&steps).map_err(value_error)
}

pub(crate) fn initial_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Initial> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(Initial::default()),
        Some(o) => struct_of(o, "initial", Initial::default()),
    }
}

/// A log column as a numpy array: shape (n,) or (n, 2).
fn column<'py>(py: Python<'py>, c: Column) -> Bound<'py, PyAny> {
    match c {
        Column::One(v) => PyArray1::from_vec(py, v).into_any(),
        Column::Two(v) => pairs(py, v).into_any(),
    }
}

pub(crate) fn log_to_dict<'py>(py: Python<'py>, mut log: Log) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let metrics = PyDict::new(py);
    for (name, v) in METRIC_NAMES.iter().zip(log.metrics.to_array()) {
        metrics.set_item(name, v)?;
    }
    d.set_item("metrics", metrics)?;
    d.set_item("diverged_at", log.diverged_at)?;
    d.set_item("diverged_reason", log.diverged_reason.take())?;
    for (name, col) in log.take_columns() {
        d.set_item(name, column(py, col))?;
    }
    match log.fast.take() {
        Some(f) => {
            let fd = PyDict::new(py);
            for (name, col) in f.into_columns() {
                fd.set_item(name, column(py, col))?;
            }
            d.set_item("fast", fd)?;
        }
        None => d.set_item("fast", py.None())?,
    }
    match log.estimated.take() {
        Some(e) => {
            let ed = PyDict::new(py);
            for (i, name) in ["roll", "yaw", "roll_rate", "yaw_rate", "b_p", "b_r"]
                .iter()
                .enumerate()
            {
                ed.set_item(name, PyArray1::from_iter(py, e.x.iter().map(|x| x[i])))?;
            }
            let n = e.rejected.len();
            let rejected = Array2::from_shape_fn((n, 4), |(k, c)| e.rejected[k][c]);
            ed.set_item("rejected", PyArray2::from_owned_array(py, rejected))?;
            d.set_item("estimated", ed)?;
        }
        None => d.set_item("estimated", py.None())?,
    }
    Ok(d)
}

/// A matrix as a numpy array of its shape.
fn matrix<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, R, C>,
) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(py, Array2::from_shape_fn((R, C), |(i, j)| m[(i, j)]))
}

/// The validated closed loop. Immutable and thread-safe: runs release the GIL.
#[pyclass(frozen, module = "fshv._core", name = "Simulator")]
pub(crate) struct PySimulator {
    sim: Simulator,
}

#[pymethods]
impl PySimulator {
    #[new]
    fn new(config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let d = as_dict(config, "Simulator config")?;
        let cfg = config_of(&d)?;
        Ok(Self {
            sim: Simulator::new(cfg).map_err(value_error)?,
        })
    }

    /// One run; returns a dict of numpy arrays, metrics and the divergence outcome.
    /// `course_steps`: `(t_s, course)` pairs (s, rad), the later commands.
    #[pyo3(signature = (course, duration, components = None, servo_disturbance = None, initial = None, decimate = None, fast_log = false, seed = None, course_steps = None))]
    #[allow(clippy::too_many_arguments)]
    fn run<'py>(
        &self,
        py: Python<'py>,
        course: &Bound<'py, PyAny>,
        duration: &Bound<'py, PyAny>,
        components: Option<&Bound<'py, PyAny>>,
        servo_disturbance: Option<&Bound<'py, PyAny>>,
        initial: Option<&Bound<'py, PyAny>>,
        decimate: Option<&Bound<'py, PyAny>>,
        fast_log: bool,
        seed: Option<&Bound<'py, PyAny>>,
        course_steps: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let sea = match components.filter(|c| !c.is_none()) {
            Some(c) => components_of(c)?,
            None => Components::default(),
        };
        let o = RunOptions {
            course: float_of(course, "course")?,
            course_steps: course_steps_of(course_steps)?,
            duration: float_of(duration, "duration")?,
            disturbance: disturbance_of(servo_disturbance)?,
            initial: initial_of(initial)?,
            decimate: match decimate.filter(|d| !d.is_none()) {
                Some(d) => int_of(d, "decimate")?,
                None => RunOptions::default().decimate,
            },
            fast_log,
            noise_seed: match seed.filter(|s| !s.is_none()) {
                Some(s) => seed_of(s)?,
                None => 0,
            },
        };
        let log = detach_polling(py, |cancel| self.sim.run_with::<f64>(&o, &sea, cancel))?;
        log_to_dict(py, log)
    }

    /// The controller name.
    #[getter]
    fn controller(&self) -> &'static str {
        self.sim.config().controller.name()
    }

    /// The slow estimator's design (MODEL.md §17) as the core computed it: `a_d`, `q_d`
    /// (6×6), `r` (4×4), `p_inf` (the prior DARE solution, 6×6) and `l_inf`, the
    /// steady-state gain P∞Hᵀ(HP∞Hᵀ + R)⁻¹ (6×4); None without an estimator.
    fn estimator_design<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some((par, m)) = self.sim.estimator() else {
            return Ok(None);
        };
        let est =
            fshv_core::control::SlowEstimator::from_matrices(par, self.sim.config().vessel, m)
                .map_err(value_error)?;
        let d = PyDict::new(py);
        d.set_item("a_d", matrix(py, &m.a_d))?;
        d.set_item("q_d", matrix(py, &m.q_d))?;
        d.set_item("r", matrix(py, &m.r))?;
        d.set_item("p_inf", matrix(py, &m.p_inf))?;
        d.set_item(
            "l_inf",
            matrix(py, &est.steady_gain().map_err(value_error)?),
        )?;
        d.set_item("delay", par.delay)?;
        Ok(Some(d))
    }
}

/// The controller model about one state: F̄(x1, x2), its Jacobians ∂F̄/∂x1, ∂F̄/∂x2
/// (`VesselModel::slow_jacobian`) and B̄(x1), at roll `roll` (rad) and x2 = [p, r cos φ]
/// (rad/s).
#[pyfunction]
#[pyo3(signature = (vessel, roll = 0.0, x2 = (0.0, 0.0)))]
pub(crate) fn slow_jacobian<'py>(
    py: Python<'py>,
    vessel: &Bound<'py, PyAny>,
    roll: f64,
    x2: (f64, f64),
) -> PyResult<Bound<'py, PyDict>> {
    use fshv_core::model::VesselModel;
    use nalgebra::{Matrix2, Vector2};
    let m = VesselModel::new(vessel_of(vessel, "vessel")?).map_err(value_error)?;
    let (f, f_x1, f_x2) = m
        .slow_jacobian(roll, &Vector2::new(x2.0, x2.1))
        .map_err(value_error)?;
    let mat = |a: &Matrix2<f64>| {
        PyArray2::from_owned_array(py, Array2::from_shape_fn((2, 2), |(i, j)| a[(i, j)]))
    };
    let d = PyDict::new(py);
    d.set_item("f_bar", PyArray1::from_vec(py, vec![f[0], f[1]]))?;
    d.set_item("f_x1", mat(&f_x1))?;
    d.set_item("f_x2", mat(&f_x2))?;
    d.set_item("b_bar", mat(&m.b_bar(roll)))?;
    Ok(d)
}

/// Number of slow ticks of a run of `duration` s at `slow_dt` s (the core's rounding).
#[pyfunction]
pub(crate) fn ticks(duration: f64, slow_dt: f64) -> PyResult<usize> {
    if !(duration.is_finite() && duration >= 0.0 && slow_dt.is_finite() && slow_dt > 0.0) {
        return Err(PyValueError::new_err(format!(
            "invalid duration = {duration}, slow_dt = {slow_dt}: must be finite, >= 0 and > 0 (s)"
        )));
    }
    Ok(fshv_core::sim::ticks(duration, slow_dt))
}
