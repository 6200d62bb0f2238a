//! Conversions of Python values into core types: real numbers, integers, seeds,
//! per-surface pairs, 1-D arrays and plain dicts, each refusal naming the field; every
//! parameter set through one field walker over the core's names ([`Fields`]).
use fshv_core::batch::{self};
use fshv_core::fields::{FieldMut, FieldRef, Fields};
use fshv_core::model::{AILERON, RUDDER};
use numpy::ndarray::Array2;
use numpy::{PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// A float field, with a TypeError naming it when it is not a real number.
pub(crate) fn float_of(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<f64> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{field} must be a real number, got bool {obj}"
        )));
    }
    obj.extract::<f64>().map_err(|_| {
        // an int past ±1.8e308: a value out of range, not a wrong type (pyo3 raises a
        // bare OverflowError)
        if obj.is_instance_of::<pyo3::types::PyInt>() {
            return PyValueError::new_err(format!(
                "invalid {field} = {}: beyond the range of a float",
                short_repr(obj)
            ));
        }
        let ty = obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "?".into());
        PyTypeError::new_err(format!(
            "{field} must be a real number, got {ty} {}",
            short_repr(obj)
        ))
    })
}

pub(crate) fn short_repr(obj: &Bound<'_, PyAny>) -> String {
    let r = obj.repr().map(|r| r.to_string()).unwrap_or_default();
    // 60 characters, not bytes: a byte index can fall inside a multi-byte character
    match r.char_indices().nth(60) {
        Some((end, _)) => format!("{}...", &r[..end]),
        None => r,
    }
}

/// A per-surface pair: a sequence of two numbers, or one number for both.
pub(crate) fn pair_of(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<[f64; 2]> {
    match float_of(obj, field) {
        Ok(x) => return Ok([x, x]),
        // only "not a number" may be a pair; a number out of range is float_of's refusal
        Err(e) if !e.is_instance_of::<PyTypeError>(obj.py()) => return Err(e),
        Err(_) => {}
    }
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{field} must be a number or a pair (rudder, aileron), got str"
        )));
    }
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "{field} must be a number or a pair (rudder, aileron), got {}",
                short_repr(obj)
            ))
        })?
        .collect::<PyResult<_>>()?;
    if items.len() != 2 {
        return Err(PyValueError::new_err(format!(
            "{field} must have 2 entries (rudder, aileron), got {}: {}",
            items.len(),
            short_repr(obj)
        )));
    }
    Ok([
        float_of(&items[RUDDER], &format!("{field}[{RUDDER}]"))?,
        float_of(&items[AILERON], &format!("{field}[{AILERON}]"))?,
    ])
}

/// Refuses keys of `d` that are not in `known`.
pub(crate) fn no_unknown(d: &Bound<'_, PyDict>, what: &str, known: &[&str]) -> PyResult<()> {
    for k in d.keys() {
        let name: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("{what} keys must be str, got {}", short_repr(&k)))
        })?;
        if !known.contains(&name.as_str()) {
            return Err(PyValueError::new_err(format!(
                "unknown {what} field {name:?}; known: {}",
                known.join(", ")
            )));
        }
    }
    Ok(())
}

/// A parameter set from the dict `obj` called `what`: each key given replaces that
/// field of `base`, unknown keys are refused, errors name `what.field`.
pub(crate) fn struct_of<P: Fields>(obj: &Bound<'_, PyAny>, what: &str, mut base: P) -> PyResult<P> {
    let d = as_dict(obj, what)?;
    no_unknown(&d, what, P::NAMES)?;
    base.each_mut(|name, slot| {
        if let Some(v) = get(&d, name)? {
            let path = format!("{what}.{name}");
            match slot {
                FieldMut::Real(x) => *x = float_of(&v, &path)?,
                FieldMut::Pair(x) => *x = pair_of(&v, &path)?,
            }
        }
        Ok::<(), PyErr>(())
    })?;
    Ok(base)
}

/// A parameter set as a dict of floats and (rudder, aileron) tuples.
pub(crate) fn struct_dict<'py, P: Fields>(py: Python<'py>, p: &P) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    p.each(|name, v| match v {
        FieldRef::Real(x) => d.set_item(name, x),
        FieldRef::Pair(x) => d.set_item(name, PyTuple::new(py, x)?),
    })?;
    Ok(d)
}

/// The name `obj` (the field `field`) as a value of `T`, or a ValueError listing `names`.
pub(crate) fn named<T: std::str::FromStr>(
    obj: &Bound<'_, PyAny>,
    field: &str,
    names: &[&str],
) -> PyResult<T> {
    let name: String = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!("{field} must be a str, got {}", short_repr(obj)))
    })?;
    name.parse().map_err(|_| {
        let known: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
        PyValueError::new_err(format!(
            "{field} = {name:?} is unknown: use {}",
            known.join(" or ")
        ))
    })
}

pub(crate) fn get<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    Ok(d.get_item(key)?.filter(|v| !v.is_none()))
}

pub(crate) fn as_dict<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyDict>> {
    obj.cast::<PyDict>().cloned().map_err(|_| {
        PyTypeError::new_err(format!("{what} must be a dict, got {}", short_repr(obj)))
    })
}

/// An integer field in `range`, said as `bounds` in the refusal: a TypeError naming the
/// field for a bool, a float or a non-integer, a ValueError for one out of range however
/// large (pyo3's own conversion to a Rust integer raises an OverflowError naming nothing).
fn int_in(
    obj: &Bound<'_, PyAny>,
    field: &str,
    range: std::ops::RangeInclusive<i128>,
    bounds: &str,
) -> PyResult<i128> {
    if obj.is_instance_of::<pyo3::types::PyBool>() || obj.is_instance_of::<pyo3::types::PyFloat>() {
        return Err(PyTypeError::new_err(format!(
            "{field} must be an integer, got {}",
            short_repr(obj)
        )));
    }
    let index = obj.call_method0("__index__").map_err(|_| {
        PyTypeError::new_err(format!(
            "{field} must be an integer, got {}",
            short_repr(obj)
        ))
    })?;
    match index.extract::<i128>() {
        Ok(v) if range.contains(&v) => Ok(v),
        _ => Err(PyValueError::new_err(format!(
            "invalid {field} = {}: must be {bounds}",
            short_repr(&index)
        ))),
    }
}

pub(crate) fn int_of(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<usize> {
    int_in(obj, field, 0..=1i128 << 53, ">= 0 and <= 2**53").map(|v| v as usize)
}

/// A UDP port, `port` in the refusal: an integer in 0..=65535 (0: the OS picks one).
pub(crate) fn port_of(obj: &Bound<'_, PyAny>) -> PyResult<u16> {
    int_in(obj, "port", 0..=u16::MAX as i128, "an integer in 0..=65535").map(|v| v as u16)
}

/// A seed, `seed` in the refusal: an integer in [0, 2**64), however large the one given.
pub(crate) fn seed_of(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    int_in(
        obj,
        "seed",
        0..=u64::MAX as i128,
        "an integer in [0, 2**64)",
    )
    .map(|v| v as u64)
}

pub(crate) fn vec_of(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().to_vec());
    }
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("asarray", (obj, "float64")).map_err(|e| {
        if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) {
            // an int past ±1.8e308 is a value out of range, not a wrong type
            return PyValueError::new_err(format!(
                "invalid {field} = {}: an entry is beyond the range of a float",
                short_repr(obj)
            ));
        }
        PyTypeError::new_err(format!("{field} must be a 1-D array of numbers: {e}"))
    })?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if ndim != 1 {
        let shape = arr.getattr("shape")?;
        return Err(PyValueError::new_err(format!(
            "{field} must be 1-D, got shape {}",
            short_repr(&shape)
        )));
    }
    let a: PyReadonlyArray1<'_, f64> = arr.extract()?;
    Ok(a.as_array().to_vec())
}

pub(crate) fn pairs<'py>(py: Python<'py>, v: Vec<[f64; 2]>) -> Bound<'py, PyArray2<f64>> {
    rows(py, v)
}

/// Rows of N values as an (n, N) array.
pub(crate) fn rows<'py, const N: usize>(
    py: Python<'py>,
    v: Vec<[f64; N]>,
) -> Bound<'py, PyArray2<f64>> {
    let n = v.len();
    let flat: Vec<f64> = v.into_flattened();
    PyArray2::from_owned_array(py, Array2::from_shape_vec((n, N), flat).expect("n x N"))
}

/// A (low, high) range: a number (fixed) or a pair.
pub(crate) fn range_of(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<(f64, f64)> {
    let [lo, hi] = pair_of(obj, field)?;
    Ok((lo, hi))
}

pub(crate) fn index_of(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<u64> {
    let v = int_of(obj, field)? as u64;
    if v > batch::MAX_RUNS {
        return Err(PyValueError::new_err(format!(
            "invalid {field} = {v}: must be at most 2**40"
        )));
    }
    Ok(v)
}
