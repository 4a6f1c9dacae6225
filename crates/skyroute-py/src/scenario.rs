//! `skyroute._core.Scenario`: a loaded, validated scenario (world + problem).

use crate::convert::json_to_py;
use crate::errors::{guard, IntoPyResult};
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple, PyType};
use serde_json::Value;
use skyroute_core::resolved;
use skyroute_core::scenario::Scenario;
use skyroute_core::Error;
use std::path::{Path, PathBuf};

/// A loaded, validated scenario. Build one with `Scenario.load`, `Scenario.from_toml` or
/// `Scenario.from_json` (or `skyroute.load_scenario`); it never changes except through
/// `reseed`. Obstacles and threats read back as dicts with the scenario-file keys.
///
/// >>> from skyroute import Scenario
/// >>> s = Scenario.from_toml('''
/// ... [world]
/// ... bounds = [[0, 20], [0, 20]]
/// ... [[world.obstacles]]
/// ... kind = "circle"
/// ... center = [10, 10]
/// ... radius = 3
/// ... [mission]
/// ... start = [1, 1]
/// ... goal = [18, 18]
/// ... ''')
/// >>> s.dim, s.obstacles[0]
/// (2, {'center': [10.0, 10.0], 'kind': 'circle', 'radius': 3.0})
///
/// A scenario pickles (to a process pool, say) and copies: the pickle holds the text it
/// was read from, its folder and its seed, and is read again on the other side.
///
/// >>> import copy, pickle
/// >>> pickle.loads(pickle.dumps(s)).to_dict() == s.to_dict() == copy.deepcopy(s).to_dict()
/// True
// `dict`: the Python loader attaches what it resolved from GIS files (the import report,
// `skyroute.places`) to the scenario it hands out.
#[pyclass(name = "Scenario", module = "skyroute._core", dict)]
pub struct PyScenario {
    pub inner: Scenario,
    origin: Origin,
}

/// What a scenario was read from: enough to read it again in another process.
#[derive(Clone, Debug)]
struct Origin {
    text: String,
    json: bool,
    base_dir: Option<PathBuf>,
    /// The seed of the last `reseed`, applied again after reading.
    seed: Option<u64>,
}

impl Origin {
    fn read(&self) -> skyroute_core::Result<Scenario> {
        let base = self.base_dir.as_deref();
        let mut s = if self.json {
            Scenario::from_json_str(&self.text, base)
        } else {
            Scenario::from_toml_str(&self.text, base)
        }?;
        if let Some(seed) = self.seed {
            s.reseed(seed)?;
        }
        Ok(s)
    }
}

impl PyScenario {
    fn parse(py: Python<'_>, origin: Origin) -> PyResult<Self> {
        let inner = guard(py, || origin.read())?;
        Ok(PyScenario { inner, origin })
    }
}

/// The points of `clearance_at(points)`: an `(N, 2)` or `(N, 3)` float array, finite.
fn points_of(obj: &Bound<'_, PyAny>) -> skyroute_core::Result<Vec<[f64; 3]>> {
    let field = "points";
    let expected = "an (N, 2) or (N, 3) array of finite numbers";
    let np = obj.py().import("numpy").map_err(|e| Error::invalid(field, "?", e.to_string()))?;
    let shape_err = |got: String| Error::Shape { field: field.into(), expected: expected.into(), got };
    let arr = np.getattr("asarray").and_then(|f| f.call1((obj, "float64"))).map_err(|e| shape_err(e.to_string()))?;
    let a = arr.cast::<PyArray2<f64>>().map_err(|_| {
        let shape = arr.getattr("shape").map(|s| s.to_string()).unwrap_or_default();
        shape_err(format!("shape {shape}"))
    })?;
    let ro = a.readonly();
    let view = ro.as_array();
    let cols = a.shape()[1];
    if cols != 2 && cols != 3 {
        return Err(shape_err(format!("shape ({}, {cols})", a.shape()[0])));
    }
    let mut out = Vec::with_capacity(view.nrows());
    for (i, row) in view.rows().into_iter().enumerate() {
        let mut p = [0.0; 3];
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::invalid(format!("{field}[{i}][{j}]"), v, "must be a finite number"));
            }
            p[j] = *v;
        }
        out.push(p);
    }
    Ok(out)
}

impl PyScenario {
    fn d(&self) -> usize {
        self.inner.world.dim
    }

    fn point(&self, p: [f64; 3]) -> Vec<f64> {
        p[..self.d()].to_vec()
    }

    /// The resolved scenario, as docs/architecture.md describes `Plan.to_dict()["scenario"]`
    /// (built by the core: `skyroute_core::resolved::scenario_json`).
    pub fn to_json_value(&self) -> Value {
        resolved::scenario_json(&self.inner)
    }
}

#[pymethods]
impl PyScenario {
    /// Reads a scenario file (`.toml`, or `.json`).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let (inner, text) = guard(py, || {
            let inner = Scenario::load(&path)?;
            let text = std::fs::read_to_string(&path)
                .map_err(|e| Error::Io { path: path.display().to_string(), message: e.to_string() })?;
            Ok((inner, text))
        })?;
        let json = path.extension().is_some_and(|e| e == "json");
        // Absolute, so that a pickle read in another working folder finds the same maps.
        let base_dir = path.parent().map(|d| {
            let d = if d.as_os_str().is_empty() { Path::new(".") } else { d };
            std::path::absolute(d).unwrap_or_else(|_| d.to_path_buf())
        });
        Ok(PyScenario { inner, origin: Origin { text, json, base_dir, seed: None } })
    }

    /// Parses a TOML scenario; `base_dir` resolves relative map paths.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_toml(py: Python<'_>, text: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        Self::parse(py, Origin { text: text.to_string(), json: false, base_dir, seed: None })
    }

    /// Parses a JSON scenario (the same structure as the TOML file).
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_json(py: Python<'_>, text: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        Self::parse(py, Origin { text: text.to_string(), json: true, base_dir, seed: None })
    }

    /// Builds a scenario from a dict: the scenario-file structure (a parsed TOML file,
    /// geodetic keys included), or the resolved form that `to_dict()` returns, so that
    /// `Scenario.from_dict(s.to_dict())` is `s` again (its generated obstacles become
    /// explicit ones; a terrain grid does not travel in the dict). `base_dir` resolves
    /// relative map paths.
    ///
    /// >>> import skyroute
    /// >>> s = skyroute.load_scenario(skyroute.scenario_path("paper-3d"))
    /// >>> skyroute.Scenario.from_dict(s.to_dict()).to_dict() == s.to_dict()
    /// True
    /// >>> skyroute.Scenario.from_dict({"world": {"bounds": [[0, 9], [0, 9]]},
    /// ...                              "mission": {"start": [1, 1], "goal": [8, 8]}}).dim
    /// 2
    #[classmethod]
    #[pyo3(signature = (data, base_dir=None))]
    fn from_dict<'py>(
        _cls: &Bound<'py, PyType>,
        py: Python<'py>,
        data: &Bound<'py, PyAny>,
        base_dir: Option<PathBuf>,
    ) -> PyResult<Bound<'py, PyAny>> {
        // The dict forms are Python's business (skyroute.scenario_dict); the text it
        // produces is read here like any other.
        py.import("skyroute.scenario_dict")?.getattr("from_dict")?.call1((data, base_dir))
    }

    /// Rebuilds a pickled scenario (see `__reduce__`).
    #[classmethod]
    fn _from_state(
        _cls: &Bound<'_, PyType>,
        py: Python<'_>,
        text: String,
        json: bool,
        base_dir: Option<PathBuf>,
        seed: Option<u64>,
    ) -> PyResult<Self> {
        Self::parse(py, Origin { text, json, base_dir, seed })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let o = slf.borrow().origin.clone();
        let rebuild = slf.get_type().getattr("_from_state")?;
        let base = o.base_dir.map(|p| p.display().to_string());
        Ok((
            rebuild,
            PyTuple::new(
                py,
                [
                    o.text.into_pyobject(py)?.into_any(),
                    o.json.into_pyobject(py)?.to_owned().into_any(),
                    base.into_pyobject(py)?.into_any(),
                    o.seed.into_pyobject(py)?.into_any(),
                ],
            )?,
        ))
    }

    fn __copy__(&self) -> Self {
        PyScenario { inner: self.inner.clone(), origin: self.origin.clone() }
    }

    #[pyo3(signature = (_memo=None))]
    fn __deepcopy__(&self, _memo: Option<&Bound<'_, PyAny>>) -> Self {
        self.__copy__()
    }

    /// Replaces the obstacles of `[world.random]` with those of another seed (the file's
    /// own obstacles stay); `InvalidValueError` when the scenario has no generator.
    ///
    /// >>> import skyroute
    /// >>> s = skyroute.load_scenario(skyroute.scenario_path("paper-2d"))
    /// >>> first = s.obstacles
    /// >>> s.reseed(2)
    /// >>> s.obstacles != first, len(s.obstacles) == len(first)
    /// (True, True)
    fn reseed(&mut self, py: Python<'_>, seed: i64) -> PyResult<()> {
        let seed = crate::convert::count("world.random.seed", Some(seed)).py_err(py)?.unwrap_or(0);
        self.inner.reseed(seed).py_err(py)?;
        self.origin.seed = Some(seed);
        Ok(())
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    #[getter]
    fn dim(&self) -> usize {
        self.inner.world.dim
    }

    #[getter]
    fn bounds(&self) -> Vec<(f64, f64)> {
        self.inner.world.bounds[..self.d()].iter().map(|b| (b[0], b[1])).collect()
    }

    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.world.resolution
    }

    #[getter]
    fn start(&self) -> Vec<f64> {
        self.point(self.inner.start)
    }

    #[getter]
    fn goal(&self) -> Vec<f64> {
        self.point(self.inner.goal)
    }

    #[getter]
    fn uav<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::serde_to_py(py, &self.inner.uav)
    }

    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &resolved::obstacles_json(&self.inner))
    }

    #[getter]
    fn threats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &resolved::threats_json(&self.inner))
    }

    #[getter]
    fn geo_origin(&self) -> Option<(f64, f64, f64)> {
        self.inner.geo_origin.map(|o| (o[0], o[1], o[2]))
    }

    #[getter]
    fn planner<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &resolved::planner_json(&self.inner))
    }

    /// The distance in metres from the point `(x, y[, z])` to the nearest obstacle surface
    /// (negative inside one): analytic shapes exactly, a voxel map by its distance field.
    /// The UAV keeps clear where it is at least `uav.radius + uav.margin`. A coordinate
    /// that is not finite is an `InvalidValueError` naming it.
    ///
    /// >>> import skyroute
    /// >>> s = skyroute.loads_scenario('''
    /// ... [world]
    /// ... bounds = [[0, 10], [0, 10]]
    /// ... obstacles = [{ kind = "circle", center = [5, 5], radius = 2 }]
    /// ... [mission]
    /// ... start = [1, 1]
    /// ... goal = [9, 9]
    /// ... ''')
    /// >>> s.clearance_at(9.0, 5.0), s.clearance_at(5.0, 5.0)
    /// (2.0, -2.0)
    ///
    /// Given one `(N, 2)` or `(N, 3)` array of points instead, it returns the `N`
    /// clearances as an array, computed in one call without the GIL (a 2D world ignores
    /// a third column; a 3D world reads a missing one as z = 0):
    ///
    /// >>> import numpy as np
    /// >>> s.clearance_at(np.array([[9.0, 5.0], [5.0, 5.0], [5.0, 9.0]]))
    /// array([ 2., -2.,  2.])
    #[pyo3(signature = (x, y=None, z=0.0))]
    fn clearance_at<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        y: Option<f64>,
        z: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let Some(y) = y else {
            let pts = points_of(x).py_err(py)?;
            let dim = self.inner.world.dim;
            let world = &self.inner.world;
            let out = py.detach(|| {
                let pts: Vec<[f64; 3]> = pts.iter().map(|p| if dim == 2 { [p[0], p[1], 0.0] } else { *p }).collect();
                skyroute_core::validity::clearances(world, &pts)
            });
            return Ok(Array1::from(out).into_pyarray(py).into_any());
        };
        let x: f64 = x.extract().map_err(|_| {
            crate::errors::to_py(
                py,
                Error::invalid("x", x.to_string(), "must be a number (or an (N, 2|3) array of points, without y)"),
            )
        })?;
        Ok(self.clearance_one(py, x, y, z)?.into_pyobject(py)?.into_any())
    }

    /// The resolved scenario as a dict (generated obstacles included); `Scenario.from_dict`
    /// reads it back.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        Ok(json_to_py(py, &self.to_json_value())?.cast_into::<PyDict>()?)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, dim={}, obstacles={}, threats={}, planner={:?})",
            self.inner.name,
            self.d(),
            self.inner.world.obstacles.len(),
            self.inner.world.threats.len(),
            self.inner.planner.name
        )
    }
}

impl PyScenario {
    fn clearance_one(&self, py: Python<'_>, x: f64, y: f64, z: f64) -> PyResult<f64> {
        for (name, v) in [("x", x), ("y", y), ("z", z)] {
            if !v.is_finite() {
                return Err(crate::errors::to_py(
                    py,
                    skyroute_core::Error::invalid(name, v, "must be a finite number"),
                ));
            }
        }
        let p = if self.inner.world.dim == 2 { [x, y, 0.0] } else { [x, y, z] };
        Ok(self.inner.world.clearance(p))
    }
}
