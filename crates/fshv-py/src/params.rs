//! Parameter dicts ⇄ core parameter types (vessel, servo, gains, wave geometry, the
//! simulator configuration) and `defaults()`, every default read from the core.
use crate::convert::*;
use crate::error::*;
use fshv_core::batch::{self, SeaSpectrum, Uncertainty};
use fshv_core::control::{Gains, HoldKind};
use fshv_core::metrics::METRIC_NAMES;
use fshv_core::model::{Servo, Vessel};
use fshv_core::sea::WaveGeometry;
use fshv_core::sim::{ControllerKind, RunOptions, SimConfig};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

pub(crate) fn vessel_of(obj: &Bound<'_, PyAny>, prefix: &str) -> PyResult<Vessel> {
    struct_of(obj, prefix, Vessel::TABLE1)
}

pub(crate) fn servo_of(obj: &Bound<'_, PyAny>, prefix: &str) -> PyResult<Servo> {
    struct_of(obj, prefix, Servo::TABLE1)
}

pub(crate) fn gains_of(obj: &Bound<'_, PyAny>) -> PyResult<Gains> {
    struct_of(obj, "gains", Gains::DEFAULT)
}

pub(crate) fn geometry_of(obj: &Bound<'_, PyAny>) -> PyResult<WaveGeometry> {
    struct_of(obj, "wave_geometry", WaveGeometry::DEFAULT)
}

/// SimConfig from a dict of its parts (missing parts: defaults; plant: the nominal one).
/// A scalar given as None is refused (it has no "not given" meaning); a parameter set or
/// limit given as None is its default (none).
pub(crate) fn config_of(d: &Bound<'_, PyDict>) -> PyResult<SimConfig> {
    no_unknown(d, "Simulator", &SimConfig::KEYS)?;
    let mut c = SimConfig::default();
    if let Some(v) = get(d, "vessel")? {
        c.vessel = vessel_of(&v, "vessel")?;
    }
    if let Some(v) = get(d, "servo")? {
        c.servo = servo_of(&v, "servo")?;
    }
    c.plant_vessel = match get(d, "plant_vessel")? {
        Some(v) => vessel_of(&v, "plant_vessel")?,
        None => c.vessel,
    };
    c.plant_servo = match get(d, "plant_servo")? {
        Some(v) => servo_of(&v, "plant_servo")?,
        None => c.servo,
    };
    if let Some(v) = get(d, "gains")? {
        c.gains = gains_of(&v)?;
    }
    if let Some(v) = get(d, "wave_geometry")? {
        c.wave_geometry = geometry_of(&v)?;
    }
    if let Some(v) = d.get_item("controller")? {
        c.controller = named(&v, "controller", &ControllerKind::NAMES)?;
    }
    if let Some(v) = d.get_item("slow_dt")? {
        c.slow_dt = float_of(&v, "slow_dt")?;
    }
    if let Some(v) = d.get_item("fast_substeps")? {
        c.fast_substeps = int_of(&v, "fast_substeps")?;
    }
    if let Some(v) = d.get_item("reference_wn")? {
        c.reference_wn = float_of(&v, "reference_wn")?;
    }
    if let Some(v) = d.get_item("reference_zeta")? {
        c.reference_zeta = float_of(&v, "reference_zeta")?;
    }
    if let Some(v) = get(d, "delta_max")? {
        c.delta_max = Some(pair_of(&v, "delta_max")?);
    }
    if let Some(v) = get(d, "u_max")? {
        c.u_max = Some(pair_of(&v, "u_max")?);
    }
    if let Some(v) = get(d, "reference_r_max")? {
        c.reference_r_max = Some(float_of(&v, "reference_r_max")?);
    }
    if let Some(v) = get(d, "reference_a_max")? {
        c.reference_a_max = Some(float_of(&v, "reference_a_max")?);
    }
    if let Some(v) = get(d, "plant_limits")? {
        c.plant_limits = crate::realistic::flap_limits_of(&v)?;
    }
    if let Some(v) = get(d, "sensors")? {
        c.sensors = crate::realistic::sensors_of(&v)?;
    }
    if let Some(v) = d.get_item("command_hold")? {
        c.command_hold = named(&v, "command_hold", &HoldKind::NAMES)?;
    }
    if let Some(v) = get(d, "estimator")? {
        c.estimator = Some(crate::realistic::estimator_of(&v)?);
    }
    Ok(c)
}

/// Every default of the product, from the one place they live (the Rust core).
#[pyfunction]
pub(crate) fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("vessel", struct_dict(py, &Vessel::TABLE1)?)?;
    d.set_item("servo", struct_dict(py, &Servo::TABLE1)?)?;
    d.set_item("wave_geometry", struct_dict(py, &WaveGeometry::DEFAULT)?)?;
    d.set_item("gains", struct_dict(py, &Gains::DEFAULT)?)?;
    d.set_item("gains_paper", struct_dict(py, &Gains::PAPER)?)?;
    let c = SimConfig::default();
    let sim = PyDict::new(py);
    sim.set_item("controller", c.controller.name())?;
    sim.set_item("slow_dt", c.slow_dt)?;
    sim.set_item("fast_substeps", c.fast_substeps)?;
    sim.set_item("reference_wn", c.reference_wn)?;
    sim.set_item("reference_zeta", c.reference_zeta)?;
    sim.set_item("command_hold", c.command_hold.name())?;
    sim.set_item("decimate", RunOptions::default().decimate)?;
    d.set_item("simulator", sim)?;
    let sea = PyDict::new(py);
    sea.set_item("direction_deg", fshv_core::sea::DEFAULT_DIRECTION_DEG)?;
    sea.set_item("n_components", fshv_core::sea::DEFAULT_N_COMPONENTS)?;
    sea.set_item("seed", fshv_core::sea::DEFAULT_SEED)?;
    sea.set_item("spectrum", SeaSpectrum::DEFAULT.name())?;
    sea.set_item("jonswap_gamma", fshv_core::sea::JONSWAP_GAMMA)?;
    sea.set_item("scale_to_hs", fshv_core::sea::DEFAULT_SCALE_TO_HS)?;
    d.set_item("sea", sea)?;
    // what a swell takes when only its Hs and peak period are given
    let sw = fshv_core::batch::SwellDistribution::new((0.0, 0.0), (1.0, 1.0));
    let swell = PyDict::new(py);
    swell.set_item("gamma", sw.gamma)?;
    swell.set_item("direction_deg", sw.direction_deg.0)?;
    swell.set_item("relative", sw.relative)?;
    swell.set_item("n_components", sw.n_components)?;
    d.set_item("swell", swell)?;
    let b = PyDict::new(py);
    b.set_item("seed", batch::DEFAULT_SEED)?;
    b.set_item("workers", batch::DEFAULT_WORKERS)?;
    b.set_item("trajectory_decimate", batch::DEFAULT_TRAJECTORY_DECIMATE)?;
    b.set_item("distribution", Uncertainty::default().distribution.name())?;
    d.set_item("batch", b)?;
    let lim = PyDict::new(py);
    lim.set_item("max_components", fshv_core::sea::MAX_COMPONENTS)?;
    lim.set_item("max_hs", fshv_core::sea::MAX_HS)?;
    lim.set_item("max_amplitude", fshv_core::sea::MAX_AMPLITUDE)?;
    lim.set_item("max_omega", fshv_core::sea::MAX_OMEGA)?;
    lim.set_item("max_ticks", fshv_core::sim::MAX_TICKS)?;
    lim.set_item("max_logged", fshv_core::sim::MAX_LOGGED)?;
    lim.set_item("max_fast_logged", fshv_core::sim::MAX_FAST_LOGGED)?;
    d.set_item("limits", lim)?;
    d.set_item("metric_names", PyList::new(py, METRIC_NAMES)?)?;
    use crate::realistic::{flap_limits_dict, sensors_dict};
    d.set_item(
        "flap_limits_typical",
        flap_limits_dict(py, &fshv_core::plant::flap_limits::FlapLimits::TYPICAL)?,
    )?;
    d.set_item(
        "sensors_typical",
        sensors_dict(py, &fshv_core::plant::sensors::SensorSpec::TYPICAL)?,
    )?;
    d.set_item(
        "estimator_typical",
        struct_dict(py, &fshv_core::sim::EstimatorConfig::TYPICAL)?,
    )?;
    let turn = fshv_core::control::TurnLimits::TYPICAL;
    let t = PyDict::new(py);
    t.set_item("reference_r_max", turn.r_max)?;
    t.set_item("reference_a_max", turn.a_max)?;
    d.set_item("turn_limits_typical", t)?;
    Ok(d)
}

/// `prefix` as the static name of a configuration field among `allowed` (the scope of
/// the core's errors).
fn config_scope(prefix: &str, allowed: &[&str]) -> PyResult<&'static str> {
    SimConfig::KEYS
        .into_iter()
        .find(|k| *k == prefix && allowed.contains(k))
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "prefix = {prefix:?} is unknown: use one of {}",
                allowed.join(", ")
            ))
        })
}

/// Validates a vessel dict (ValueError/TypeError naming the field).
#[pyfunction]
#[pyo3(signature = (params, prefix = "vessel"))]
pub(crate) fn check_vessel(params: &Bound<'_, PyAny>, prefix: &str) -> PyResult<()> {
    let scope = config_scope(prefix, &["vessel", "plant_vessel"])?;
    let v = vessel_of(params, scope)?;
    fshv_core::model::VesselModel::new_in(v, scope)
        .map(|_| ())
        .map_err(value_error)
}

/// Validates a servo dict.
#[pyfunction]
#[pyo3(signature = (params, prefix = "servo"))]
pub(crate) fn check_servo(params: &Bound<'_, PyAny>, prefix: &str) -> PyResult<()> {
    let scope = config_scope(prefix, &["servo", "plant_servo"])?;
    servo_of(params, scope)?
        .validate_in(scope)
        .map_err(value_error)
}

/// Validates a gains dict.
#[pyfunction]
pub(crate) fn check_gains(params: &Bound<'_, PyAny>) -> PyResult<()> {
    gains_of(params)?.validate().map_err(value_error)
}

/// Validates a wave-geometry dict.
#[pyfunction]
pub(crate) fn check_wave_geometry(params: &Bound<'_, PyAny>) -> PyResult<()> {
    geometry_of(params)?.validate().map_err(value_error)
}
