//! The realistic plant's parameter dicts ⇄ core types: the plant's flap limits (MODEL.md
//! §12), the sensor model (§13) with its faults (§18), and the slow estimator's settings
//! (§17), with their checks and typical presets.
use crate::convert::*;
use crate::error::*;
use fshv_core::plant::faults::{Fault, FaultKind, FaultList};
use fshv_core::plant::flap_limits::FlapLimits;
use fshv_core::plant::sensors::{SensorSpec, CHANNELS, N_SLOW};
use fshv_core::sim::EstimatorConfig;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

/// `{"delta_max": pair | None, "rate_max": pair | None}` (rad, rad/s).
pub(crate) fn flap_limits_of(obj: &Bound<'_, PyAny>) -> PyResult<FlapLimits> {
    let d = as_dict(obj, "plant_limits")?;
    no_unknown(&d, "plant_limits", &["delta_max", "rate_max"])?;
    let pair = |k: &str, field: &str| -> PyResult<Option<[f64; 2]>> {
        get(&d, k)?.map(|v| pair_of(&v, field)).transpose()
    };
    Ok(FlapLimits {
        delta_max: pair("delta_max", "plant_limits.delta_max")?,
        rate_max: pair("rate_max", "plant_limits.rate_max")?,
    })
}

pub(crate) fn flap_limits_dict<'py>(
    py: Python<'py>,
    l: &FlapLimits,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let pair = |p: Option<[f64; 2]>| p.map(|p| PyTuple::new(py, p)).transpose();
    d.set_item("delta_max", pair(l.delta_max)?)?;
    d.set_item("rate_max", pair(l.rate_max)?)?;
    Ok(d)
}

/// One of a sensor spec's per-channel dicts, `{channel: value}`.
fn channels_of<'py>(
    d: &Bound<'py, PyDict>,
    kind: &str,
) -> PyResult<Vec<(usize, String, Bound<'py, PyAny>)>> {
    let Some(v) = get(d, kind)? else {
        return Ok(Vec::new());
    };
    let what = format!("sensors.{kind}");
    let m = as_dict(&v, &what)?;
    no_unknown(&m, &what, &CHANNELS)?;
    let mut out = Vec::new();
    for (i, name) in CHANNELS.iter().enumerate() {
        if let Some(x) = get(&m, name)? {
            out.push((i, format!("{what}.{name}"), x));
        }
    }
    Ok(out)
}

/// `{"noise": {channel: σ}, "bias": {..}, "quantum": {..}, "delay": {channel: int}}`.
pub(crate) fn sensors_of(obj: &Bound<'_, PyAny>) -> PyResult<SensorSpec> {
    let d = as_dict(obj, "sensors")?;
    no_unknown(
        &d,
        "sensors",
        &["noise", "bias", "quantum", "delay", "faults"],
    )?;
    let mut s = SensorSpec::NONE;
    for (kind, slot) in [
        ("noise", &mut s.noise),
        ("bias", &mut s.bias),
        ("quantum", &mut s.quantum),
    ] {
        for (i, field, v) in channels_of(&d, kind)? {
            slot[i] = Some(float_of(&v, &field)?);
        }
    }
    for (i, field, v) in channels_of(&d, "delay")? {
        s.delay[i] = Some(int_of(&v, &field)?);
    }
    s.faults = faults_of(&d)?;
    Ok(s)
}

/// `{channel: [(kind, t0, t1) | ("spike", t0, t1, offset), ...]}` on the slow channels
/// (MODEL.md §18); the core checks the windows' times.
fn faults_of(d: &Bound<'_, PyDict>) -> PyResult<FaultList> {
    let mut out = Vec::new();
    let Some(v) = get(d, "faults")? else {
        return Ok(FaultList::NONE);
    };
    let m = as_dict(&v, "sensors.faults")?;
    for (key, list) in m.iter() {
        let name: String = key.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "sensors.faults keys must be str, got {}",
                short_repr(&key)
            ))
        })?;
        let channel = CHANNELS[..N_SLOW]
            .iter()
            .position(|c| *c == name)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "unknown sensors.faults channel {name:?}: faults are on the slow channels {}",
                    CHANNELS[..N_SLOW].join(", ")
                ))
            })?;
        let what = format!("sensors.faults.{name}");
        let items = list
            .cast::<PyList>()
            .map(|l| l.iter().collect::<Vec<_>>())
            .or_else(|_| list.cast::<PyTuple>().map(|t| t.iter().collect::<Vec<_>>()));
        let items = items.map_err(|_| {
            PyTypeError::new_err(format!(
                "{what} must be a list of fault tuples, got {}",
                short_repr(&list)
            ))
        })?;
        for (i, item) in items.iter().enumerate() {
            let at = format!("{what}[{i}]");
            let t = item.cast::<PyTuple>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{at} must be a tuple (kind, t0, t1) or (\"spike\", t0, t1, offset), got {}",
                    short_repr(item)
                ))
            })?;
            let kind_name: String = t.get_item(0).and_then(|k| k.extract()).map_err(|_| {
                PyTypeError::new_err(format!(
                    "{at}[0] must be the fault kind, a str: one of {}",
                    FaultKind::NAMES.join(", ")
                ))
            })?;
            let n = t.len();
            let kind = match (kind_name.as_str(), n) {
                ("dropout", 3) => FaultKind::Dropout,
                ("stuck", 3) => FaultKind::Stuck,
                ("spike", 4) => FaultKind::Spike(float_of(&t.get_item(3)?, &format!("{at}.offset"))?),
                ("spike", _) => {
                    return Err(PyValueError::new_err(format!(
                        "{at}: a spike is (\"spike\", t0, t1, offset) with its offset in SI units, got {n} items"
                    )))
                }
                ("dropout" | "stuck", _) => {
                    return Err(PyValueError::new_err(format!(
                        "{at}: a {kind_name} is ({kind_name:?}, t0, t1), got {n} items"
                    )))
                }
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "unknown fault kind {kind_name:?} in {at}: one of {}",
                        FaultKind::NAMES.join(", ")
                    )))
                }
            };
            out.push(Fault {
                channel,
                kind,
                t0: float_of(&t.get_item(1)?, &format!("{at}.t0"))?,
                t1: float_of(&t.get_item(2)?, &format!("{at}.t1"))?,
            });
        }
    }
    FaultList::new(&out).map_err(|e| value_error(e.in_scope("sensors")))
}

/// The faults as the dict [`faults_of`] reads (channels with none left out).
fn faults_dict<'py>(py: Python<'py>, f: &FaultList) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (c, name) in CHANNELS[..N_SLOW].iter().enumerate() {
        let items = PyList::empty(py);
        for x in f.as_slice().iter().filter(|x| x.channel == c) {
            let t = match x.kind {
                FaultKind::Spike(o) => PyTuple::new(
                    py,
                    [
                        x.kind.name().into_pyobject(py)?.into_any(),
                        x.t0.into_pyobject(py)?.into_any(),
                        x.t1.into_pyobject(py)?.into_any(),
                        o.into_pyobject(py)?.into_any(),
                    ],
                )?,
                _ => PyTuple::new(
                    py,
                    [
                        x.kind.name().into_pyobject(py)?.into_any(),
                        x.t0.into_pyobject(py)?.into_any(),
                        x.t1.into_pyobject(py)?.into_any(),
                    ],
                )?,
            };
            items.append(t)?;
        }
        if !items.is_empty() {
            d.set_item(name, items)?;
        }
    }
    Ok(d)
}

/// `{"tau_b": s, "sigma_b": (rad/s², rad/s²), "gate": χ²}` (MODEL.md §17–18).
pub(crate) fn estimator_of(obj: &Bound<'_, PyAny>) -> PyResult<EstimatorConfig> {
    struct_of(obj, "estimator", EstimatorConfig::TYPICAL)
}

pub(crate) fn sensors_dict<'py>(py: Python<'py>, s: &SensorSpec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (kind, values) in [("noise", s.noise), ("bias", s.bias), ("quantum", s.quantum)] {
        let m = PyDict::new(py);
        for (name, v) in CHANNELS.iter().zip(values) {
            if let Some(v) = v {
                m.set_item(name, v)?;
            }
        }
        d.set_item(kind, m)?;
    }
    let m = PyDict::new(py);
    for (name, v) in CHANNELS.iter().zip(s.delay) {
        if let Some(v) = v {
            m.set_item(name, v)?;
        }
    }
    d.set_item("delay", m)?;
    d.set_item("faults", faults_dict(py, &s.faults)?)?;
    Ok(d)
}

/// Validates a plant-limits dict (errors name `plant_limits.…`).
#[pyfunction]
pub(crate) fn check_flap_limits(params: &Bound<'_, PyAny>) -> PyResult<()> {
    flap_limits_of(params)?
        .validate()
        .map_err(|e| value_error(e.in_scope("plant_limits")))
}

/// Validates a sensors dict (errors name `sensors.…`).
#[pyfunction]
pub(crate) fn check_sensors(params: &Bound<'_, PyAny>) -> PyResult<()> {
    sensors_of(params)?
        .validate()
        .map_err(|e| value_error(e.in_scope("sensors")))
}

/// Validates an estimator dict (errors name `estimator.…`): τ_b > 0, σ_b > 0, the gate
/// > 0 (∞: no gating).
#[pyfunction]
pub(crate) fn check_estimator(params: &Bound<'_, PyAny>) -> PyResult<()> {
    let e = estimator_of(params)?;
    fshv_core::control::EstimatorParams {
        tau_b: e.tau_b,
        sigma_b: e.sigma_b,
        gate: e.gate,
        ..fshv_core::control::EstimatorParams::TYPICAL
    }
    .validate()
    .map_err(value_error)
}
