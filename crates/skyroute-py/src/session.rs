//! `skyroute._core.Session` and `skyroute._core.fly`: the online planning session and the
//! flight simulator (`skyroute_core::session`). Arrays come in as numpy arrays, checked
//! here (a wrong dtype or shape is a `ShapeError` naming the argument); the work runs
//! without the GIL.

use crate::convert::{params_from, path_array, serde_to_py};
use crate::errors::{guard, to_py};
use crate::scenario::PyScenario;
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use skyroute_core::geom::P3;
use skyroute_core::session::depth::{Intrinsics, Pose};
use skyroute_core::session::fly::{fly as fly_core, FlyParams};
use skyroute_core::session::{FlightSession, SessionParams};
use skyroute_core::Error;

fn shape_err(field: &str, expected: &str, got: String) -> Error {
    Error::Shape { field: field.into(), expected: expected.into(), got }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// An `(N, 2)` / `(N, 3)` float array as points (2D worlds: z = 0; a third column is
/// ignored there).
fn points_arg(field: &str, obj: &Bound<'_, PyAny>, dim: usize) -> skyroute_core::Result<Vec<P3>> {
    let expected = if dim == 2 { "an (N, 2) or (N, 3) float array" } else { "an (N, 3) float array" };
    let arr = obj
        .cast::<PyUntypedArray>()
        .map_err(|_| shape_err(field, expected, format!("an object of type {}", type_name(obj))))?;
    let shape = arr.shape().to_vec();
    let cols_ok = shape.len() == 2 && (shape[1] == 3 || (dim == 2 && shape[1] == 2));
    if !cols_ok {
        return Err(shape_err(field, expected, format!("shape {shape:?}")));
    }
    let a = obj
        .extract::<numpy::PyReadonlyArray2<f64>>()
        .or_else(|_| {
            obj.extract::<numpy::PyReadonlyArray2<f32>>()
                .map(|a| a.as_array().mapv(f64::from).into_pyarray(obj.py()).readonly())
        })
        .map_err(|_| shape_err(field, expected, format!("dtype {}", arr.dtype())))?;
    let v = a.as_array();
    Ok(v.rows().into_iter().map(|r| [r[0], r[1], if r.len() > 2 && dim == 3 { r[2] } else { 0.0 }]).collect())
}

/// A point argument of `dim` (or 3) coordinates.
fn point_arg(field: &str, v: &[f64], dim: usize) -> skyroute_core::Result<P3> {
    if v.len() != dim && v.len() != 3 {
        return Err(shape_err(field, &format!("{dim} coordinates"), format!("{}", v.len())));
    }
    let mut p = skyroute_core::geom::to_p3(v);
    if dim == 2 {
        p[2] = 0.0;
    }
    Ok(p)
}

/// An online planning session over a scenario's bounds, UAV and goal (nothing known at
/// first). `skyroute.Session` wraps it; see `docs/session.md`.
///
/// >>> import numpy as np, skyroute
/// >>> s = skyroute._core.Session(skyroute.load_scenario(skyroute.scenario_path("paper-3d")))
/// >>> s.replan([0.0, 0.0, 0.0])["status"], s.status
/// ('exact', 'tracking')
#[pyclass(name = "Session", module = "skyroute._core")]
pub struct PySession {
    inner: FlightSession,
    dim: usize,
}

#[pymethods]
impl PySession {
    #[new]
    #[pyo3(signature = (scenario, params=None))]
    fn new(py: Python<'_>, scenario: &PyScenario, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let given = params.map(params_from).transpose().map_err(|e| to_py(py, e))?.unwrap_or_default();
        let scn = scenario.inner.clone();
        let inner = guard(py, move || {
            let p = SessionParams::read(&given)?;
            FlightSession::new(&scn, &p)
        })?;
        Ok(PySession { dim: scenario.inner.world.dim, inner })
    }

    /// Inserts an `(N, 3)` array of points measured from `origin`, clipped at `max_range`
    /// (default: the sensor range).
    #[pyo3(signature = (points, origin, max_range=None))]
    fn insert_points(
        &mut self,
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        origin: Vec<f64>,
        max_range: Option<f64>,
    ) -> PyResult<()> {
        let dim = self.dim;
        let pts = points_arg("points", points, dim).map_err(|e| to_py(py, e))?;
        let o = point_arg("origin", &origin, dim).map_err(|e| to_py(py, e))?;
        let range = max_range.unwrap_or(self.inner.sensor_range());
        let s = &mut self.inner;
        guard(py, move || s.insert_points(&pts, o, range))
    }

    /// Inserts a depth image (an `(H, W)` float32 or float64 array, metres along the
    /// optical axis) taken from `pose` (a 4 x 4 camera-to-world matrix, optical frame x
    /// right, y down, z forward) with intrinsics `fx, fy, cx, cy` (pixels).
    #[pyo3(signature = (depth, pose, fx, fy, cx, cy, max_range=None))]
    #[allow(clippy::too_many_arguments)]
    fn insert_depth(
        &mut self,
        py: Python<'_>,
        depth: &Bound<'_, PyAny>,
        pose: &Bound<'_, PyAny>,
        fx: f64,
        fy: f64,
        cx: f64,
        cy: f64,
        max_range: Option<f64>,
    ) -> PyResult<()> {
        let err = |e| to_py(py, e);
        let expected = "an (H, W) float32 or float64 array";
        let arr = depth
            .cast::<PyUntypedArray>()
            .map_err(|_| err(shape_err("depth", expected, format!("an object of type {}", type_name(depth)))))?;
        if arr.ndim() != 2 || arr.shape().contains(&0) {
            return Err(err(shape_err("depth", expected, format!("shape {:?}", arr.shape()))));
        }
        let (h, w) = (arr.shape()[0], arr.shape()[1]);
        let values: Vec<f32> = if let Ok(a) = depth.extract::<numpy::PyReadonlyArray2<f32>>() {
            a.as_array().iter().copied().collect()
        } else if let Ok(a) = depth.extract::<numpy::PyReadonlyArray2<f64>>() {
            a.as_array().iter().map(|&x| x as f32).collect()
        } else {
            return Err(err(shape_err("depth", expected, format!("dtype {}", arr.dtype()))));
        };
        let m: [[f64; 4]; 4] = match pose.extract::<numpy::PyReadonlyArray2<f64>>() {
            Ok(a) if a.shape() == [4, 4] => {
                let v = a.as_array();
                std::array::from_fn(|i| std::array::from_fn(|j| v[[i, j]]))
            }
            Ok(a) => return Err(err(shape_err("pose", "a 4 x 4 float array", format!("shape {:?}", a.shape())))),
            Err(_) => {
                return Err(err(shape_err(
                    "pose",
                    "a 4 x 4 float array",
                    format!("an object of type {}", type_name(pose)),
                )))
            }
        };
        let range = max_range.unwrap_or(self.inner.sensor_range());
        let s = &mut self.inner;
        guard(py, move || {
            let pose = Pose::from_matrix(&m)?;
            let k = Intrinsics::new(fx, fy, cx, cy)?;
            s.insert_depth(&values, w, h, &pose, &k, range)
        })
    }

    /// Plans from `position` (with `velocity` when known); the plan JSON as a dict.
    #[pyo3(signature = (position, velocity=None))]
    fn replan<'py>(
        &mut self,
        py: Python<'py>,
        position: Vec<f64>,
        velocity: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dim = self.dim;
        let p = point_arg("position", &position, dim).map_err(|e| to_py(py, e))?;
        let v = velocity.map(|v| point_arg("velocity", &v, dim)).transpose().map_err(|e| to_py(py, e))?;
        let s = &mut self.inner;
        let plan = guard(py, move || s.replan(p, v))?;
        crate::plan_dict(py, &plan, None)
    }

    /// The known map's clearance at each point of an `(N, 3)` array, metres.
    fn clearance<'py>(&mut self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let pts = points_arg("points", points, self.dim).map_err(|e| to_py(py, e))?;
        let s = &mut self.inner;
        let c = guard(py, move || s.clearance(&pts))?;
        Ok(Array1::from(c).into_pyarray(py).into_any())
    }

    /// Sets a new goal.
    fn set_goal(&mut self, py: Python<'_>, goal: Vec<f64>) -> PyResult<()> {
        let g = point_arg("goal", &goal, self.dim).map_err(|e| to_py(py, e))?;
        self.inner.set_goal(g).map_err(|e| to_py(py, e))
    }

    /// Brings the distance field up to date (with `defer_field`, inserts leave it to the
    /// next replan or clearance query).
    fn update_field(&mut self, py: Python<'_>) -> PyResult<()> {
        let s = &mut self.inner;
        guard(py, move || {
            s.update_field();
            Ok(())
        })
    }

    /// The status of the last replan.
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status().as_str()
    }

    /// The centres of the occupied cells, an `(N, dim)` array.
    fn occupied<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let m = &self.inner.known().map;
        let pts: Vec<P3> = m.occupied_cells().into_iter().map(|c| m.center(c)).collect();
        path_array(py, &pts, self.dim)
    }

    /// Counters and sizes: replans, searches, kept, adopted, expansions, scans, points,
    /// map_version, blocks, memory_bytes, resolution_m, clear_m.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let st = self.inner.stats();
        let k = self.inner.known();
        let d = PyDict::new(py);
        d.set_item("replans", st.replans)?;
        d.set_item("searches", st.searches)?;
        d.set_item("kept", st.kept)?;
        d.set_item("adopted", st.adopted)?;
        d.set_item("expansions", st.expansions)?;
        d.set_item("scans", st.scans)?;
        d.set_item("points", st.points)?;
        d.set_item("map_version", k.map.version())?;
        d.set_item("blocks", k.map.block_count() + k.df.block_count())?;
        d.set_item("memory_bytes", k.memory_bytes())?;
        d.set_item("resolution_m", k.map.resolution())?;
        d.set_item("clear_m", k.clear_m())?;
        Ok(d)
    }
}

/// Flies `scenario` with the depth camera and the session (`skyroute_core::session::fly`).
/// Returns the flown plan JSON as a dict (with the resolved scenario) and the flight
/// report: reached, collisions, status, flight_time_s, replan_s, insert_s, render_s,
/// searched, peak_map_bytes.
#[pyfunction]
#[pyo3(signature = (scenario, width=160, height=120, hfov_deg=90.0, vfov_deg=60.0, rate_hz=10.0, max_time_s=None, params=None, goal=None))]
#[allow(clippy::too_many_arguments)]
pub fn fly<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    width: usize,
    height: usize,
    hfov_deg: f64,
    vfov_deg: f64,
    rate_hz: f64,
    max_time_s: Option<f64>,
    params: Option<&Bound<'py, PyDict>>,
    goal: Option<Vec<f64>>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let goal = goal.map(|g| point_arg("goal", &g, 3)).transpose().map_err(|e| to_py(py, e))?;
    let given = params.map(params_from).transpose().map_err(|e| to_py(py, e))?.unwrap_or_default();
    let scn = scenario.inner.clone();
    let (r, scn_json) = guard(py, move || {
        let session = SessionParams::read(&given)?;
        let p = FlyParams { width, height, hfov_deg, vfov_deg, rate_hz, max_time_s, goal, session };
        Ok((fly_core(&scn, &p)?, skyroute_core::resolved::scenario_json(&scn)))
    })?;
    let plan = crate::plan_dict(py, &r.plan, Some(&scn_json))?;
    let d = PyDict::new(py);
    d.set_item("reached", r.reached)?;
    d.set_item("collisions", r.collisions)?;
    d.set_item("status", r.status.as_str())?;
    d.set_item("flight_time_s", r.flight_time_s)?;
    d.set_item("replan_s", serde_to_py(py, &r.replan_s)?)?;
    d.set_item("insert_s", serde_to_py(py, &r.insert_s)?)?;
    d.set_item("render_s", serde_to_py(py, &r.render_s)?)?;
    d.set_item("searched", serde_to_py(py, &r.searched)?)?;
    d.set_item("peak_map_bytes", r.peak_map_bytes)?;
    Ok((plan, d))
}

/// A depth image of `scenario`'s true obstacles (and its terrain) seen from `pose` (a 4 x 4 camera-to-world
/// matrix): an `(height, width)` float32 array, metres along the optical axis, `inf` where
/// nothing is within `max_range` (`skyroute_core::session::render`).
#[pyfunction]
#[pyo3(signature = (scenario, pose, width=160, height=120, hfov_deg=90.0, vfov_deg=60.0, max_range=15.0))]
#[allow(clippy::too_many_arguments)]
pub fn render_depth<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    pose: numpy::PyReadonlyArray2<'py, f64>,
    width: usize,
    height: usize,
    hfov_deg: f64,
    vfov_deg: f64,
    max_range: f64,
) -> PyResult<Bound<'py, PyAny>> {
    if pose.shape() != [4, 4] {
        return Err(to_py(py, shape_err("pose", "a 4 x 4 float array", format!("shape {:?}", pose.shape()))));
    }
    let v = pose.as_array();
    let m: [[f64; 4]; 4] = std::array::from_fn(|i| std::array::from_fn(|j| v[[i, j]]));
    let shapes = scenario.inner.world.obstacles.clone();
    let terrain = scenario.inner.world.terrain.clone();
    let out = guard(py, move || {
        let pose = Pose::from_matrix(&m)?;
        let k = Intrinsics::from_fov(width, height, hfov_deg, vfov_deg)?;
        if !(max_range.is_finite() && max_range > 0.0) {
            return Err(Error::invalid("max_range", max_range, "must be a positive number of metres"));
        }
        let mut d = Vec::new();
        skyroute_core::session::render::render_depth_over(
            &shapes,
            terrain.as_ref(),
            &pose,
            &k,
            width,
            height,
            max_range,
            &mut d,
        );
        Ok(d)
    })?;
    let arr = numpy::ndarray::Array2::from_shape_vec((height, width), out).expect("height * width values");
    Ok(arr.into_pyarray(py).into_any())
}
