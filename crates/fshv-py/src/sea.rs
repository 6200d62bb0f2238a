//! The sea from Python: equal-energy components, the spectrum density, elevations.
use crate::convert::*;
use crate::error::*;
use fshv_core::batch::SeaSpectrum;
use fshv_core::sea::spreading::Spreading;
use fshv_core::sea::{Components, Spectrum};
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

pub(crate) type Arrays4<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

pub(crate) fn components_to_py<'py>(py: Python<'py>, c: Components) -> Arrays4<'py> {
    (
        PyArray1::from_vec(py, c.omega),
        PyArray1::from_vec(py, c.amplitude),
        PyArray1::from_vec(py, c.phase),
        PyArray1::from_vec(py, c.direction),
    )
}

/// The spectrum named `name` (None: the default), with JONSWAP's `tp`/`gamma` where
/// given; `scope` is the parameter set in messages (`"sea"` in a batch spec).
pub(crate) fn sea_spectrum_of(
    name: Option<&Bound<'_, PyAny>>,
    tp: Option<f64>,
    gamma: Option<f64>,
    scope: Option<&'static str>,
) -> PyResult<SeaSpectrum> {
    let base = match name.filter(|s| !s.is_none()) {
        Some(name) => {
            let field = scope.map_or("spectrum".into(), |s| format!("{s}.spectrum"));
            named::<SeaSpectrum>(name, &field, &SeaSpectrum::NAMES)?
        }
        None => SeaSpectrum::DEFAULT,
    };
    base.with_parameters(tp, gamma)
        .map_err(|e| value_error(scope.map_or(e, |s| e.in_scope(s))))
}

/// The arguments `sea_components` and `spectrum_density` share: Hs (checked) and the
/// spectrum of that Hs.
fn spectrum_at(
    hs: &Bound<'_, PyAny>,
    spectrum: Option<&Bound<'_, PyAny>>,
    tp: Option<&Bound<'_, PyAny>>,
    gamma: Option<&Bound<'_, PyAny>>,
) -> PyResult<(f64, Spectrum)> {
    let hs = float_of(hs, "hs")?;
    fshv_core::sea::check_hs(hs).map_err(value_error)?;
    // taken as objects, not f64: pyo3's own conversion raises an OverflowError naming
    // nothing for an int past a float's range
    let tp = tp.map(|v| float_of(v, "tp")).transpose()?;
    let gamma = gamma.map(|v| float_of(v, "gamma")).transpose()?;
    Ok((hs, sea_spectrum_of(spectrum, tp, gamma, None)?.at(hs)))
}

/// A spreading given as None | "cos2" | ("cos2s", s): the name and, for `cos2s`, the
/// exponent object (not yet converted: a batch also takes a range there). `field` names
/// it in messages (`spreading`, `sea.spreading`).
pub(crate) fn spreading_parts<'py>(
    obj: Option<&Bound<'py, PyAny>>,
    field: &str,
) -> PyResult<Option<(String, Option<Bound<'py, PyAny>>)>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let shape = "None, \"cos2\" or (\"cos2s\", s)";
    let (name, arg) = if let Ok(name) = obj.extract::<String>() {
        (name, None)
    } else {
        let items: Vec<Bound<'py, PyAny>> = match obj.try_iter() {
            Ok(it) => it.collect::<PyResult<_>>()?,
            Err(_) => {
                return Err(PyTypeError::new_err(format!(
                    "{field} must be {shape}, got {}",
                    short_repr(obj)
                )))
            }
        };
        let name = items.first().and_then(|n| n.extract::<String>().ok());
        match (name, items.len()) {
            (Some(name), 2) => (name, Some(items[1].clone())),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "{field} must be {shape}, got {}",
                    short_repr(obj)
                )))
            }
        }
    };
    match (name.as_str(), &arg) {
        ("cos2", None) | ("cos2s", Some(_)) => Ok(Some((name, arg))),
        ("cos2", Some(a)) => Err(PyValueError::new_err(format!(
            "{field} = (\"cos2\", {}): cos2 has no exponent; use \"cos2\" or (\"cos2s\", s)",
            short_repr(a)
        ))),
        ("cos2s", None) => Err(PyValueError::new_err(format!(
            "{field} = \"cos2s\" needs its exponent: (\"cos2s\", s), s > 0"
        ))),
        (other, _) => Err(PyValueError::new_err(format!(
            "{field} = {other:?} is unknown: use {shape}"
        ))),
    }
}

/// A fixed spreading (None | "cos2" | ("cos2s", s)), validated; errors read
/// `<field>.s`.
pub(crate) fn spreading_of(
    obj: Option<&Bound<'_, PyAny>>,
    field: &'static str,
) -> PyResult<Option<Spreading>> {
    let sp = match spreading_parts(obj, field)? {
        None => return Ok(None),
        Some((_, None)) => Spreading::Cos2,
        Some((_, Some(s))) => Spreading::Cos2s(float_of(&s, &format!("{field}.s"))?),
    };
    sp.validate().map_err(|e| value_error(e.in_scope(field)))?;
    Ok(Some(sp))
}

/// A spreading as Python writes it: None, "cos2" or ("cos2s", s).
pub(crate) fn spreading_to_py<'py>(
    py: Python<'py>,
    sp: Option<Spreading>,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(match sp {
        None => py.None().into_bound(py),
        Some(Spreading::Cos2) => "cos2".into_pyobject(py)?.into_any(),
        Some(Spreading::Cos2s(s)) => PyTuple::new(
            py,
            [
                ("cos2s").into_pyobject(py)?.into_any(),
                s.into_pyobject(py)?.into_any(),
            ],
        )?
        .into_any(),
    })
}

/// Equal-energy components of a spectrum: (omega, amplitude, phase, direction), spread
/// about `direction` when `spreading` is given (MODEL.md §14).
#[pyfunction]
#[pyo3(signature = (hs, direction, n_components, seed, spectrum = None, tp = None, gamma = None, scale_to_hs = fshv_core::sea::DEFAULT_SCALE_TO_HS, spreading = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sea_components<'py>(
    py: Python<'py>,
    hs: &Bound<'py, PyAny>,
    direction: &Bound<'py, PyAny>,
    n_components: &Bound<'py, PyAny>,
    seed: &Bound<'py, PyAny>,
    spectrum: Option<&Bound<'py, PyAny>>,
    tp: Option<&Bound<'py, PyAny>>,
    gamma: Option<&Bound<'py, PyAny>>,
    scale_to_hs: bool,
    spreading: Option<&Bound<'py, PyAny>>,
) -> PyResult<Arrays4<'py>> {
    let (hs, sp) = spectrum_at(hs, spectrum, tp, gamma)?;
    let direction = float_of(direction, "direction")?;
    let n = int_of(n_components, "n_components")?;
    let seed = seed_of(seed)?;
    let spreading = spreading_of(spreading, "spreading")?;
    let c = Components::equal_energy_spread(sp, hs, n, direction, seed, scale_to_hs, spreading)
        .map_err(value_error)?;
    Ok(components_to_py(py, c))
}

/// The spectrum S(ω) (m²·s) the components of `sea_components` are drawn from.
#[pyfunction]
#[pyo3(signature = (hs, omega, spectrum = None, tp = None, gamma = None, scale_to_hs = fshv_core::sea::DEFAULT_SCALE_TO_HS))]
pub(crate) fn spectrum_density<'py>(
    py: Python<'py>,
    hs: &Bound<'py, PyAny>,
    omega: &Bound<'py, PyAny>,
    spectrum: Option<&Bound<'py, PyAny>>,
    tp: Option<&Bound<'py, PyAny>>,
    gamma: Option<&Bound<'py, PyAny>>,
    scale_to_hs: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (hs, sp) = spectrum_at(hs, spectrum, tp, gamma)?;
    let w = vec_of(omega, "omega")?;
    let density = py
        .detach(|| sp.scaled_density(hs, &w, scale_to_hs))
        .map_err(value_error)?;
    Ok(PyArray1::from_vec(py, density))
}

pub(crate) fn components_of(obj: &Bound<'_, PyAny>) -> PyResult<Components> {
    let t = obj.cast::<PyTuple>().map_err(|_| {
        PyTypeError::new_err("components must be a tuple (omega, amplitude, phase, direction)")
    })?;
    if t.len() != 4 {
        return Err(PyValueError::new_err(format!(
            "components must have 4 arrays, got {}",
            t.len()
        )));
    }
    let f = |i: usize, name: &str| vec_of(&t.get_item(i)?, name);
    Components::new(
        f(0, "omega")?,
        f(1, "amplitude")?,
        f(2, "phase")?,
        f(3, "direction")?,
    )
    .map_err(value_error)
}

/// Validates components and returns them as float64 arrays.
#[pyfunction]
pub(crate) fn check_components<'py>(
    py: Python<'py>,
    components: &Bound<'py, PyAny>,
) -> PyResult<Arrays4<'py>> {
    Ok(components_to_py(py, components_of(components)?))
}

/// Elevation ζ(t) = Σ a_j cos θ_j at (north, east), for an array of times.
#[pyfunction]
#[pyo3(signature = (components, t, north = 0.0, east = 0.0))]
pub(crate) fn sea_elevation<'py>(
    py: Python<'py>,
    components: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    north: f64,
    east: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let c = components_of(components)?;
    let t = vec_of(t, "t")?;
    let out = py.detach(|| {
        t.iter()
            .map(|&ti| c.elevation(ti, north, east))
            .collect::<fshv_core::error::Result<Vec<_>>>()
    });
    Ok(PyArray1::from_vec(py, out.map_err(value_error)?))
}

/// Significant height 4·√(Σ a²/2) (m) of components of amplitudes `amplitude` (m).
#[pyfunction]
pub(crate) fn hs_from_amplitudes(amplitude: &Bound<'_, PyAny>) -> PyResult<f64> {
    Ok(fshv_core::sea::hs_from_amplitudes(&vec_of(
        amplitude,
        "amplitude",
    )?))
}
