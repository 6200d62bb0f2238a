//! The realistic plant's parameter dicts ⇄ core types: the plant's flap limits (MODEL.md
//! §12) and the sensor model (§13), with their checks and typical presets.
use crate::convert::*;
use crate::error::*;
use fshv_core::plant::flap_limits::FlapLimits;
use fshv_core::plant::sensors::{SensorSpec, CHANNELS};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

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
    no_unknown(&d, "sensors", &["noise", "bias", "quantum", "delay"])?;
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
    Ok(s)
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
