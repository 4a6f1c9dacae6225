//! Conversions at the edge: JSON values to Python objects, Python values to planner
//! parameters, paths and occupancy grids to and from numpy arrays (one copy each way).

use numpy::ndarray::{Array2, ShapeBuilder};
use numpy::prelude::*;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PySequence, PyString};
use serde_json::Value;
use skyroute_core::geom::P3;
use skyroute_core::grid::Grid;
use skyroute_core::params::{ParamValue, Params};
use skyroute_core::Error;

/// A JSON value as plain Python objects (dict, list, float, int, str, bool, None).
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a.iter().map(|x| json_to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Any serialisable core value as Python objects.
pub fn serde_to_py<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(v).map_err(|e| PyTypeError::new_err(e.to_string()))?;
    json_to_py(py, &value)
}

/// One planner parameter from Python (bool, int, float or str).
pub fn param_value(name: &str, v: &Bound<'_, PyAny>) -> skyroute_core::Result<ParamValue> {
    if v.is_instance_of::<PyBool>() {
        return Ok(ParamValue::Bool(v.extract().unwrap_or(false)));
    }
    if v.is_instance_of::<PyInt>() {
        return v
            .extract::<i64>()
            .map(ParamValue::Int)
            .map_err(|_| Error::param(name, v.to_string(), "integer out of range"));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(ParamValue::Float(x));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(ParamValue::Str(s));
    }
    Err(Error::param(name, v.to_string(), "must be a bool, int, float or str"))
}

/// A `{name: value}` dict of planner parameters.
pub fn params_from(d: &Bound<'_, PyDict>) -> skyroute_core::Result<Params> {
    let mut out = Params::new();
    for (k, v) in d.iter() {
        let name: String = k.extract().map_err(|_| Error::param(k.to_string(), "", "parameter names must be str"))?;
        let value = param_value(&name, &v)?;
        out.insert(name, value);
    }
    Ok(out)
}

/// The first `dim` coordinates of each point as an `(N, dim)` float64 array.
pub fn path_array<'py>(py: Python<'py>, points: &[P3], dim: usize) -> Bound<'py, PyAny> {
    let dim = dim.clamp(2, 3);
    let flat: Vec<f64> = points.iter().flat_map(|p| p[..dim].iter().copied()).collect();
    let arr = Array2::from_shape_vec((points.len(), dim), flat).expect("length is N * dim");
    arr.into_pyarray(py).into_any()
}

/// A grid's occupancy as a boolean array indexed `[x, y]` or `[x, y, z]` (True = blocked).
/// Takes the grid's cells (no copy).
pub fn occupancy_array(py: Python<'_>, mut g: Grid) -> PyResult<Bound<'_, PyAny>> {
    // The flat index is x + nx * (y + ny * z): Fortran order of the shape (nx, ny[, nz]).
    let shape: Vec<usize> = g.size[..g.dim].to_vec();
    let cells = std::mem::take(&mut g.blocked);
    let arr = numpy::ndarray::ArrayD::from_shape_vec(shape.f(), cells)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(arr.into_pyarray(py).into_any())
}

/// A short `repr` of a Python object for a message (at most 80 bytes).
fn short_repr(obj: &Bound<'_, PyAny>) -> String {
    let r = obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    if r.len() > 80 {
        format!("{}...", skyroute_core::error::truncate(&r, 80))
    } else {
        r
    }
}

/// A count argument (a budget): `None`, or a Python int `>= 0` (one above `u64::MAX`
/// is as good as unlimited and saturates). Another type is a `TypeError` naming `field`;
/// a negative count an [`Error::InvalidValue`].
pub fn count_arg(py: Python<'_>, field: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    let Some(v) = v.filter(|v| !v.is_none()) else { return Ok(None) };
    if v.is_instance_of::<PyBool>() || !v.hasattr("__index__")? {
        return Err(PyTypeError::new_err(format!("{field} must be an integer or None, got {}", short_repr(v))));
    }
    let i = v.call_method0("__index__")?;
    if let Ok(u) = i.extract::<u64>() {
        return Ok(Some(u));
    }
    if i.lt(0)? {
        let e = Error::InvalidValue { field: field.into(), value: i.to_string(), reason: "must be >= 0".into() };
        return Err(crate::errors::to_py(py, e));
    }
    Ok(Some(u64::MAX))
}

/// A count argument (a seed) that must not be negative.
pub fn count(field: &str, v: Option<i64>) -> skyroute_core::Result<Option<u64>> {
    v.map(|x| u64::try_from(x).map_err(|_| Error::invalid(field, x, "must be >= 0"))).transpose()
}

/// A cell index argument (`start`, `goal`) of a grid of `shape`, checked before the
/// grid is converted: not a sequence (`None`, a number) or an element that is not an
/// integer is a `TypeError` naming the argument; the wrong number of indices (a string
/// included) an [`Error::Shape`]; a negative index, or one outside `shape` (`2**70`
/// too), an [`Error::BadEndpoint`].
pub fn cell(py: Python<'_>, field: &str, obj: &Bound<'_, PyAny>, shape: &[usize]) -> PyResult<[usize; 3]> {
    let dim = shape.len();
    let to_py = |e| crate::errors::to_py(py, e);
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(to_py(Error::Shape {
            field: field.into(),
            expected: format!("a sequence of {dim} integer cell indices"),
            got: short_repr(obj),
        }));
    }
    let not_a_sequence =
        || PyTypeError::new_err(format!("{field} must be a sequence of {dim} integers, got {}", short_repr(obj)));
    // A sequence, or a sized iterable (a numpy array): its length first, so a huge one
    // is never iterated.
    let n = match obj.len() {
        Ok(n) if obj.hasattr("__getitem__")? || obj.hasattr("__iter__")? => n,
        _ => return Err(not_a_sequence()),
    };
    if n != dim {
        return Err(to_py(Error::Shape {
            field: field.into(),
            expected: format!("{dim} integer cell indices"),
            got: format!("{n} values {}", short_repr(obj)),
        }));
    }
    let items: Vec<Bound<'_, PyAny>> = match obj.cast::<PySequence>() {
        Ok(seq) => (0..dim).map(|k| seq.get_item(k)).collect::<PyResult<_>>()?,
        Err(_) => obj.try_iter().map_err(|_| not_a_sequence())?.take(dim).collect::<PyResult<_>>()?,
    };
    if items.len() != dim {
        return Err(not_a_sequence());
    }
    let mut c = [0usize; 3];
    for (k, slot) in c.iter_mut().enumerate().take(dim) {
        let item = &items[k];
        if item.is_instance_of::<PyBool>() || !item.hasattr("__index__")? {
            return Err(PyTypeError::new_err(format!("{field}[{k}] must be an integer, got {}", short_repr(item))));
        }
        let i = item.call_method0("__index__")?;
        let out_of =
            |why: &str| to_py(Error::endpoint(field, short_repr(obj), format!("cell index {field}[{k}] = {i} {why}")));
        match i.extract::<i64>() {
            Ok(x) if x < 0 => return Err(out_of("must not be negative")),
            Ok(x) if x as u64 >= shape[k] as u64 => {
                return Err(out_of(&format!("is outside the grid of shape {shape:?}")));
            }
            Ok(x) => *slot = x as usize,
            Err(_) => return Err(out_of(&format!("is outside the grid of shape {shape:?}"))),
        }
    }
    Ok(c)
}
