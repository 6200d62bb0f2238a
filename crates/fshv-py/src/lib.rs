//! `fshv._core`: the thin PyO3 layer over `fshv-core`. Conversion, GIL release and error
//! mapping only: every default, check and computation lives in the Rust core.
//! Parameter sets cross as plain dicts (so the Python objects stay picklable) and
//! results come back as numpy arrays built here, without per-sample Python work.
use pyo3::prelude::*;
use pyo3::types::PyTuple;

mod batch;
mod convert;
mod error;
mod hil;
mod interrupt;
mod params;
mod realistic;
mod sea;
mod sim;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(params::defaults, m)?)?;
    m.add_function(wrap_pyfunction!(params::check_vessel, m)?)?;
    m.add_function(wrap_pyfunction!(params::check_servo, m)?)?;
    m.add_function(wrap_pyfunction!(params::check_gains, m)?)?;
    m.add_function(wrap_pyfunction!(params::check_wave_geometry, m)?)?;
    m.add_function(wrap_pyfunction!(sea::check_components, m)?)?;
    m.add_function(wrap_pyfunction!(sea::sea_components, m)?)?;
    m.add_function(wrap_pyfunction!(sea::sea_elevation, m)?)?;
    m.add_function(wrap_pyfunction!(sea::spectrum_density, m)?)?;
    m.add_function(wrap_pyfunction!(sim::slow_jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(batch::check_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::batch_draw, m)?)?;
    m.add(
        "SERVO_FIELDS",
        PyTuple::new(m.py(), fshv_core::batch::SERVO_FIELDS)?,
    )?;
    m.add(
        "BIAS_FIELDS",
        PyTuple::new(m.py(), fshv_core::batch::BIAS_FIELDS)?,
    )?;
    m.add_function(wrap_pyfunction!(batch::check_sea_distribution, m)?)?;
    m.add_function(wrap_pyfunction!(batch::check_uncertainty, m)?)?;
    m.add_function(wrap_pyfunction!(sim::ticks, m)?)?;
    m.add_function(wrap_pyfunction!(sea::hs_from_amplitudes, m)?)?;
    m.add(
        "LOG_COLUMNS",
        PyTuple::new(m.py(), fshv_core::sim::LOG_COLUMNS)?,
    )?;
    m.add(
        "FAST_LOG_COLUMNS",
        PyTuple::new(m.py(), fshv_core::sim::FAST_LOG_COLUMNS)?,
    )?;
    m.add(
        "CONFIG_KEYS",
        PyTuple::new(m.py(), fshv_core::sim::SimConfig::KEYS)?,
    )?;
    m.add("BYTES_PER_SAMPLE", fshv_core::sim::BYTES_PER_SAMPLE)?;
    m.add("STEADY_WINDOW", fshv_core::metrics::STEADY_WINDOW)?;
    m.add("SETTLING_BAND_DEG", fshv_core::metrics::SETTLING_BAND_DEG)?;
    m.add("MAX_COURSE_STEPS", fshv_core::control::MAX_COURSE_STEPS)?;
    m.add_function(wrap_pyfunction!(realistic::check_flap_limits, m)?)?;
    m.add_function(wrap_pyfunction!(realistic::check_sensors, m)?)?;
    m.add_function(wrap_pyfunction!(realistic::check_estimator, m)?)?;
    m.add(
        "SENSOR_CHANNELS",
        PyTuple::new(m.py(), fshv_core::plant::sensors::CHANNELS)?,
    )?;
    m.add("N_SLOW_SENSORS", fshv_core::plant::sensors::N_SLOW)?;
    m.add_class::<sim::PySimulator>()?;
    m.add_class::<hil::PyPlantServer>()?;
    m.add_class::<hil::PyStepper>()?;
    m.add_function(wrap_pyfunction!(hil::hil_client, m)?)?;
    Ok(())
}
