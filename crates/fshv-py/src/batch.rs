//! Monte Carlo batches: the batch-spec dict in, per-run metrics, draws and
//! trajectories out as numpy arrays.
use crate::convert::*;
use crate::error::*;
use crate::interrupt::*;
use crate::params::*;
use crate::sea::*;
use crate::sim::*;
use fshv_core::batch::{
    self, BatchSpec, Distribution, RunOutcome, SeaDistribution, SeaSpreading, SwellDistribution,
    Uncertainty,
};
use fshv_core::metrics::METRIC_NAMES;
use fshv_core::model::Vessel;
use fshv_core::sea::spreading::Spreading;
use fshv_core::sim::SimConfig;
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

pub(crate) fn sea_distribution_of(obj: &Bound<'_, PyAny>) -> PyResult<SeaDistribution> {
    let d = as_dict(obj, "sea")?;
    no_unknown(&d, "sea", &SeaDistribution::KEYS)?;
    let need =
        |k: &str| get(&d, k)?.ok_or_else(|| PyValueError::new_err(format!("sea.{k} is missing")));
    let mut s = SeaDistribution::new(
        range_of(&need("hs")?, "sea.hs")?,
        range_of(&need("direction_deg")?, "sea.direction_deg")?,
    );
    let tp = get(&d, "tp")?.map(|v| float_of(&v, "sea.tp")).transpose()?;
    let gamma = get(&d, "gamma")?
        .map(|v| float_of(&v, "sea.gamma"))
        .transpose()?;
    s.spectrum = sea_spectrum_of(get(&d, "spectrum")?.as_ref(), tp, gamma, Some("sea"))?;
    if let Some(v) = get(&d, "n_components")? {
        s.n_components = int_of(&v, "sea.n_components")?;
    }
    if let Some(v) = get(&d, "scale_to_hs")? {
        s.scale_to_hs = v
            .extract::<bool>()
            .map_err(|_| PyTypeError::new_err("sea.scale_to_hs must be a bool"))?;
    }
    s.spreading = sea_spreading_of(get(&d, "spreading")?.as_ref())?;
    s.swell = get(&d, "swell")?.map(|v| swell_of(&v)).transpose()?;
    Ok(s)
}

/// A batch's wind-sea spreading: None | "cos2" | ("cos2s", s) | ("cos2s", (lo, hi)).
fn sea_spreading_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<SeaSpreading>> {
    const FIELD: &str = "sea.spreading";
    Ok(match spreading_parts(obj, FIELD)? {
        None => None,
        Some((_, None)) => Some(SeaSpreading::Fixed(Spreading::Cos2)),
        Some((_, Some(s))) => match float_of(&s, "sea.spreading.s") {
            Ok(v) => Some(SeaSpreading::Fixed(Spreading::Cos2s(v))),
            Err(_) if !s.is_instance_of::<pyo3::types::PyString>() && s.try_iter().is_ok() => {
                Some(SeaSpreading::Cos2sRange {
                    s: range_of(&s, "sea.spreading.s")?,
                })
            }
            Err(_) => {
                return Err(PyTypeError::new_err(format!(
                    "sea.spreading.s must be a real number or a (low, high) pair, got {}",
                    short_repr(&s)
                )))
            }
        },
    })
}

/// The swell keys of a sea distribution's `swell` dict.
pub(crate) const SWELL_KEYS: [&str; 7] = [
    "hs",
    "tp",
    "gamma",
    "direction_deg",
    "relative",
    "n_components",
    "spreading",
];

/// A swell from its dict; `hs` and `tp` are required, the rest default in the core
/// ([`SwellDistribution::new`]).
fn swell_of(obj: &Bound<'_, PyAny>) -> PyResult<SwellDistribution> {
    let d = as_dict(obj, "sea.swell")?;
    no_unknown(&d, "sea.swell", &SWELL_KEYS)?;
    let need = |k: &str| {
        get(&d, k)?.ok_or_else(|| PyValueError::new_err(format!("sea.swell.{k} is missing")))
    };
    let mut sw = SwellDistribution::new(
        range_of(&need("hs")?, "sea.swell.hs")?,
        range_of(&need("tp")?, "sea.swell.tp")?,
    );
    if let Some(v) = get(&d, "gamma")? {
        sw.gamma = float_of(&v, "sea.swell.gamma")?;
    }
    if let Some(v) = get(&d, "direction_deg")? {
        sw.direction_deg = range_of(&v, "sea.swell.direction_deg")?;
    }
    if let Some(v) = get(&d, "relative")? {
        sw.relative = v
            .extract::<bool>()
            .map_err(|_| PyTypeError::new_err("sea.swell.relative must be a bool"))?;
    }
    if let Some(v) = get(&d, "n_components")? {
        sw.n_components = int_of(&v, "sea.swell.n_components")?;
    }
    sw.spreading = spreading_of(get(&d, "spreading")?.as_ref(), "sea.swell.spreading")?;
    Ok(sw)
}

/// Per-field relative uncertainties from a dict {field: rel} over `names`: a field
/// absent is 0, a field given must be a number (None is refused, not read as 0).
pub(crate) fn widths_of<const N: usize>(
    obj: Option<Bound<'_, PyAny>>,
    what: &str,
    names: &[&str; N],
) -> PyResult<[f64; N]> {
    let mut out = [0.0; N];
    let Some(obj) = obj else { return Ok(out) };
    let d = as_dict(&obj, what)?;
    no_unknown(&d, what, names)?;
    for (i, name) in names.iter().enumerate() {
        if let Some(v) = d.get_item(name)? {
            out[i] = float_of(&v, &format!("uncertainty.{name}"))?;
        }
    }
    Ok(out)
}

pub(crate) fn uncertainty_of(obj: Option<Bound<'_, PyAny>>) -> PyResult<Uncertainty> {
    let mut u = Uncertainty::default();
    let Some(obj) = obj else { return Ok(u) };
    let d = as_dict(&obj, "uncertainty")?;
    no_unknown(&d, "uncertainty", &Uncertainty::KEYS)?;
    if let Some(v) = get(&d, "distribution")? {
        u.distribution = named(&v, "uncertainty.distribution", &Distribution::NAMES)?;
    }
    u.vessel = widths_of(
        get(&d, "vessel")?,
        "uncertainty.vessel",
        &Vessel::<f64>::NAMES,
    )?;
    u.servo = widths_of(get(&d, "servo")?, "uncertainty.servo", &batch::SERVO_FIELDS)?;
    if let Some(v) = get(&d, "servo_disturbance")? {
        u.bias = pair_of(&v, "uncertainty.servo_disturbance")?;
    }
    Ok(u)
}

/// A BatchSpec from its plain dict (converted, not yet validated: the caller validates
/// it once, `run_batch` inside `run_range_with`).
pub(crate) fn batch_spec_of(obj: &Bound<'_, PyAny>) -> PyResult<BatchSpec> {
    let d = as_dict(obj, "batch spec")?;
    no_unknown(&d, "batch spec", &BatchSpec::KEYS)?;
    let need = |k: &str| {
        get(&d, k)?.ok_or_else(|| PyValueError::new_err(format!("batch spec: {k} is missing")))
    };
    let config = match get(&d, "config")? {
        Some(c) => config_of(&as_dict(&c, "config")?)?,
        None => SimConfig::default(),
    };
    let course = float_of(&need("course")?, "course")?;
    let duration = float_of(&need("duration")?, "duration")?;
    let mut spec = BatchSpec::new(config, course, duration);
    spec.course_steps = course_steps_of(get(&d, "course_steps")?.as_ref())?;
    spec.sea = get(&d, "sea")?
        .map(|s| sea_distribution_of(&s))
        .transpose()?;
    spec.uncertainty = uncertainty_of(get(&d, "uncertainty")?)?;
    spec.disturbance = disturbance_of(get(&d, "servo_disturbance")?.as_ref())?;
    if let Some(v) = get(&d, "seed")? {
        spec.seed = seed_of(&v)?;
    }
    if let Some(v) = get(&d, "decimate")? {
        spec.decimate = int_of(&v, "decimate")?;
    }
    Ok(spec)
}

/// Validates a batch spec dict (ValueError/TypeError naming the field).
#[pyfunction]
pub(crate) fn check_batch(spec: &Bound<'_, PyAny>) -> PyResult<()> {
    batch_spec_of(spec)?.validate().map_err(value_error)
}

pub(crate) fn outcomes_to_dict<'py>(
    py: Python<'py>,
    spec: &BatchSpec,
    out: Vec<RunOutcome>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let metrics = PyDict::new(py);
    for (j, name) in METRIC_NAMES.iter().enumerate() {
        metrics.set_item(
            name,
            PyArray1::from_iter(py, out.iter().map(|o| o.metrics.to_array()[j])),
        )?;
    }
    metrics.set_item(
        "diverged",
        PyArray1::from_iter(
            py,
            out.iter()
                .map(|o| if o.diverged_at.is_some() { 1.0 } else { 0.0 }),
        ),
    )?;
    d.set_item("metrics", metrics)?;
    d.set_item(
        "diverged_at",
        PyArray1::from_iter(py, out.iter().map(|o| o.diverged_at.unwrap_or(f64::NAN))),
    )?;
    d.set_item(
        "diverged_reason",
        PyList::new(py, out.iter().map(|o| o.reason.clone()))?,
    )?;
    let params = PyDict::new(py);
    for name in spec.reported_fields() {
        let value = |o: &RunOutcome| o.draw.value(name).unwrap_or(f64::NAN);
        params.set_item(name, PyArray1::from_iter(py, out.iter().map(value)))?;
    }
    params.set_item(
        "phase_seed",
        PyArray1::from_iter(py, out.iter().map(|o| o.draw.phase_seed)),
    )?;
    if spec.sea.is_some_and(|s| s.swell.is_some()) {
        params.set_item(
            "swell_phase_seed",
            PyArray1::from_iter(
                py,
                out.iter().map(|o| o.draw.swell.map_or(0, |s| s.phase_seed)),
            ),
        )?;
    }
    if !spec.config.sensors.is_identity() {
        // only with sensors, so that batches without keep their columns (MODEL.md §13)
        params.set_item(
            "noise_seed",
            PyArray1::from_iter(py, out.iter().map(|o| o.draw.noise_seed)),
        )?;
    }
    d.set_item("params", params)?;
    d.set_item(
        "index",
        PyArray1::from_iter(py, out.iter().map(|o| o.index)),
    )?;
    if spec.decimate > 0 {
        let logs = PyList::empty(py);
        for o in out {
            logs.append(log_to_dict(py, o.log.unwrap_or_default())?)?;
        }
        d.set_item("trajectories", logs)?;
    } else {
        d.set_item("trajectories", py.None())?;
    }
    Ok(d)
}

/// Runs `start..stop` of a batch on `workers` threads with the GIL released; returns
/// numpy arrays: per-run metrics (plus `diverged`), drawn parameters, divergence times and
/// reasons, and the decimated trajectories when the spec keeps them.
#[pyfunction]
#[pyo3(signature = (spec, start, stop, workers = None))]
pub(crate) fn run_batch<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    start: &Bound<'py, PyAny>,
    stop: &Bound<'py, PyAny>,
    workers: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = batch_spec_of(spec)?;
    let (start, stop) = (index_of(start, "start")?, index_of(stop, "stop")?);
    if start > stop {
        return Err(PyValueError::new_err(format!(
            "invalid start = {start}: must be <= stop = {stop}"
        )));
    }
    let workers = match workers.filter(|w| !w.is_none()) {
        Some(w) => int_of(w, "workers")?,
        None => batch::DEFAULT_WORKERS,
    };
    let out = detach_interruptible(py, |cancel| {
        batch::run_range_with(&spec, start..stop, workers, cancel)
    })?;
    outcomes_to_dict(py, &spec, out)
}

/// The draws of run `index` of a batch, as the arguments of a plain run: Hs, direction,
/// phase seed, plant vessel and servo dicts, servo disturbance dict, noise seed.
#[pyfunction]
pub(crate) fn batch_draw<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    index: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = batch_spec_of(spec)?;
    spec.validate().map_err(value_error)?;
    let draw = spec.draw(index_of(index, "index")?);
    let d = PyDict::new(py);
    d.set_item("hs", draw.hs)?;
    d.set_item("direction_deg", draw.direction_deg)?;
    d.set_item("phase_seed", draw.phase_seed)?;
    d.set_item("noise_seed", draw.noise_seed)?;
    d.set_item("plant_vessel", struct_dict(py, &draw.vessel)?)?;
    d.set_item("plant_servo", struct_dict(py, &draw.servo)?)?;
    d.set_item("servo_disturbance", struct_dict(py, &draw.disturbance)?)?;
    // the spreading as fshv.Sea takes it, and the swell's draws (None without them)
    d.set_item("spreading", spreading_to_py(py, draw.spreading)?)?;
    match draw.swell {
        Some(sw) => {
            let s = PyDict::new(py);
            s.set_item("hs", sw.hs)?;
            s.set_item("tp", sw.tp)?;
            s.set_item("direction_deg", sw.direction_deg)?;
            s.set_item("phase_seed", sw.phase_seed)?;
            d.set_item("swell", s)?;
        }
        None => d.set_item("swell", py.None())?,
    }
    Ok(d)
}

/// Validates a sea-distribution dict on its own (a batch spec's `sea`).
#[pyfunction]
pub(crate) fn check_sea_distribution(sea: &Bound<'_, PyAny>) -> PyResult<()> {
    sea_distribution_of(sea)?.validate().map_err(value_error)
}

/// Validates an uncertainty dict on its own (a batch spec's `uncertainty`).
#[pyfunction]
pub(crate) fn check_uncertainty(uncertainty: &Bound<'_, PyAny>) -> PyResult<()> {
    uncertainty_of(Some(uncertainty.clone()))?
        .validate()
        .map_err(value_error)
}
