//! The grid search functions: `GridSearcher` (an occupancy array converted once, queries
//! answered one at a time or many in parallel) and `astar`, the one-shot call over it.
//!
//! Occupancy arrays of any bool, integer or float dtype (non-zero = blocked) in C or
//! Fortran order are read straight into the search map in their own memory order; any
//! other layout is made contiguous first. Everything is checked before the array is read:
//! its shape and dtype, start and goal, and the memory the searcher needs.

use crate::convert;
use crate::errors::{self, guard};
use numpy::prelude::*;
use numpy::{PyArrayDyn, PyUntypedArray};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use skyroute_core::plan::{Plan, Source};
use skyroute_core::search::{CellCosts, GridAlgorithm, GridMap, GridPath, GridSearchOptions, GridSearcher};
use skyroute_core::termination::MemoryBudget;
use skyroute_core::Error;
use std::time::Instant;

const EXPECTED: &str = "a 2D or 3D numpy array of bool, integers or floats";

fn shape_err(field: &str, expected: &str, got: String) -> Error {
    Error::Shape { field: field.into(), expected: expected.into(), got }
}

/// The array behind an occupancy or costs argument, with its shape checked: a non-empty
/// 2D/3D numpy array of a bool, integer or float dtype.
fn numeric_array<'py>(field: &str, obj: &Bound<'py, PyAny>) -> skyroute_core::Result<Bound<'py, PyUntypedArray>> {
    let arr = obj.cast::<PyUntypedArray>().map_err(|_| {
        let t = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        shape_err(field, EXPECTED, format!("an object of type {t}"))
    })?;
    let ndim = arr.ndim();
    let dtype = arr.dtype();
    let name = dtype.to_string();
    if ndim != 2 && ndim != 3 {
        return Err(shape_err(field, EXPECTED, format!("a {ndim}D array of {name} with shape {:?}", arr.shape())));
    }
    if arr.shape().contains(&0) {
        return Err(shape_err(field, "a non-empty array", format!("shape {:?}", arr.shape())));
    }
    if !matches!(dtype.kind(), b'b' | b'i' | b'u' | b'f') {
        return Err(shape_err(field, EXPECTED, format!("a {ndim}D array of {name}")));
    }
    Ok(arr.clone())
}

fn is_contiguous(arr: &Bound<'_, PyUntypedArray>) -> bool {
    arr.is_c_contiguous() || arr.is_fortran_contiguous()
}

macro_rules! map_from {
    ($arr:expr, $shape:expr, $fortran:expr, $($t:ty),*) => {{
        $(
            if let Ok(a) = $arr.cast::<PyArrayDyn<$t>>() {
                let ro = a.try_readonly().map_err(|e| shape_err("occupancy", EXPECTED, e.to_string()))?;
                let cells = ro.as_slice().map_err(|e| shape_err("occupancy", EXPECTED, e.to_string()))?;
                let zero = <$t>::default();
                return if $fortran {
                    GridMap::from_col_major($shape, cells, |v| v != zero)
                } else {
                    GridMap::from_row_major($shape, cells, |v| v != zero)
                };
            }
        )*
    }};
}

/// Reads a checked, contiguous occupancy array into a search map: C order with its last
/// axis innermost, Fortran order in the grid's own order; no copy either way.
fn read_map(arr: &Bound<'_, PyUntypedArray>) -> skyroute_core::Result<GridMap> {
    let shape = arr.shape().to_vec();
    let fortran = !arr.is_c_contiguous();
    map_from!(arr, &shape, fortran, bool, u8, i8, u16, i16, u32, i32, u64, i64, f32, f64);
    Err(shape_err("occupancy", EXPECTED, format!("an array of {}", arr.dtype())))
}

/// `obj` as a contiguous array of its own dtype (a view or an odd dtype copied once by
/// numpy): `np.ascontiguousarray`, or `obj != 0` for a dtype the reader has no type for
/// (float16, longdouble).
fn contiguous<'py>(py: Python<'py>, arr: &Bound<'py, PyUntypedArray>) -> PyResult<Bound<'py, PyUntypedArray>> {
    let np = py.import("numpy")?;
    let known = matches!(arr.dtype().kind(), b'b' | b'i' | b'u') || matches!(arr.dtype().itemsize(), 4 | 8);
    let out = if !known {
        arr.call_method1("__ne__", (0,))?
    } else if !is_contiguous(arr) {
        np.call_method1("ascontiguousarray", (arr,))?
    } else {
        return Ok(arr.clone());
    };
    Ok(out.cast_into::<PyUntypedArray>()?)
}

/// The per-cell costs as `f64` in the map's memory order, copied by numpy only when the
/// dtype or the order differ.
fn read_costs(py: Python<'_>, map: &GridMap, arr: &Bound<'_, PyUntypedArray>) -> PyResult<CellCosts> {
    let order = if map.is_reversed() { "C" } else { "F" };
    let kw = PyDict::new(py);
    kw.set_item("dtype", "float64")?;
    kw.set_item("order", order)?;
    let a = py.import("numpy")?.call_method("asarray", (arr,), Some(&kw))?;
    let a = a.cast_into::<PyArrayDyn<f64>>()?;
    let ro = a.readonly();
    let cells = ro.as_slice().map_err(|e| errors::to_py(py, shape_err("costs", EXPECTED, e.to_string())))?;
    CellCosts::new(map, cells, |v| v).map_err(|e| errors::to_py(py, e))
}

/// Checks an occupancy (and costs) argument and the memory the searcher needs, then
/// converts: the shared front of `GridSearcher(...)` and `astar(...)`. `cells` are the
/// endpoint arguments checked (by `check_cells`) between the shape and the conversion.
fn build_searcher<'py>(
    py: Python<'py>,
    occupancy: &Bound<'py, PyAny>,
    costs: Option<&Bound<'py, PyAny>>,
    corner_cutting: bool,
    max_memory_mb: Option<f64>,
    check_cells: impl FnOnce(&[usize]) -> PyResult<()>,
) -> PyResult<GridSearcher> {
    let to_py = |e| errors::to_py(py, e);
    let budget = MemoryBudget::from_mb(max_memory_mb).map_err(to_py)?;
    let arr = numeric_array("occupancy", occupancy).map_err(to_py)?;
    let shape = arr.shape().to_vec();
    let costs = costs.filter(|c| !c.is_none());
    let cost_arr = costs.map(|c| numeric_array("costs", c)).transpose().map_err(to_py)?;
    if let Some(c) = &cost_arr {
        if c.shape() != shape.as_slice() {
            return Err(to_py(shape_err(
                "costs",
                &format!("an array of the occupancy's shape {shape:?}"),
                format!("shape {:?}", c.shape()),
            )));
        }
    }
    check_cells(&shape)?;
    let padded = shape.iter().fold(1u128, |n, &s| n.saturating_mul(s as u128 + 2));
    let copy = if is_contiguous(&arr) { 0 } else { arr.dtype().itemsize() as u64 };
    let per_node = GridSearcher::bytes_per_node(cost_arr.is_some(), 1) + copy + if cost_arr.is_some() { 8 } else { 0 };
    budget
        .check("occupancy", &format!("a grid search on an array of shape {shape:?}"), padded, per_node)
        .map_err(to_py)?;
    let arr = contiguous(py, &arr)?;
    let map = read_map(&arr).map_err(to_py)?;
    let costs = cost_arr.map(|c| read_costs(py, &map, &c)).transpose()?;
    GridSearcher::new(map, costs, corner_cutting, budget).map_err(to_py)
}

/// The plan dict of a grid search (path in cell units) with `cells`, the path's cell
/// indices as an `(N, dim)` int64 array.
fn grid_plan<'py>(
    py: Python<'py>,
    planner: &str,
    dim: usize,
    found: &GridPath,
    time_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let mut plan = Plan::from_search(planner, dim, Source::Astar, found);
    plan.stats.time_s = time_s;
    let d = crate::plan_dict(py, &plan, None)?;
    let flat: Vec<i64> = found.nodes.iter().flat_map(|c| c[..dim].iter().map(|&v| v as i64)).collect();
    let cells = numpy::ndarray::Array2::from_shape_vec((found.nodes.len(), dim), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    d.set_item("cells", cells.into_pyarray(py))?;
    if let Ok(Some(stats)) = d.get_item("stats") {
        stats.set_item("search_cost", found.cost)?;
    }
    Ok(d)
}

fn planner_name(a: GridAlgorithm) -> &'static str {
    match a {
        GridAlgorithm::Jps => "jps",
        _ => "astar",
    }
}

/// A grid converted once for many searches: `GridSearcher(occupancy, corner_cutting=False,
/// costs=None, max_memory_mb=None)`. `occupancy` is a 2D/3D array of any bool, integer or
/// float dtype indexed `[x, y(, z)]` (non-zero = blocked), C or Fortran order; `costs` an
/// optional array of the same shape of per-cell multipliers >= 1 (a move into a cell
/// costs its length times the cell's multiplier).
///
/// >>> import numpy as np, skyroute
/// >>> s = skyroute._core.GridSearcher(np.zeros((3, 3), dtype=np.int32))
/// >>> d = s.search([0, 0], [2, 2])
/// >>> d["status"], d["cells"].tolist()
/// ('exact', [[0, 0], [1, 1], [2, 2]])
#[pyclass(name = "GridSearcher", module = "skyroute._core", frozen)]
pub struct PyGridSearcher {
    inner: GridSearcher,
}

fn options(
    py: Python<'_>,
    heuristic_weight: f64,
    max_expansions: Option<&Bound<'_, PyAny>>,
    deadline_s: Option<f64>,
) -> PyResult<GridSearchOptions> {
    let max_expansions = convert::count_arg(py, "max_expansions", max_expansions)?;
    let opts = GridSearchOptions { corner_cutting: false, heuristic_weight, max_expansions, deadline_s, until: None };
    opts.validate().map_err(|e| errors::to_py(py, e))?;
    Ok(opts)
}

#[pymethods]
impl PyGridSearcher {
    #[new]
    #[pyo3(signature = (occupancy, corner_cutting=false, costs=None, max_memory_mb=None))]
    fn new(
        py: Python<'_>,
        occupancy: &Bound<'_, PyAny>,
        corner_cutting: bool,
        costs: Option<&Bound<'_, PyAny>>,
        max_memory_mb: Option<f64>,
    ) -> PyResult<Self> {
        let inner = build_searcher(py, occupancy, costs, corner_cutting, max_memory_mb, |_| Ok(()))?;
        Ok(PyGridSearcher { inner })
    }

    /// Cells per axis.
    #[getter]
    fn shape(&self) -> Vec<usize> {
        self.inner.shape().to_vec()
    }

    /// The corner rule of every search.
    #[getter]
    fn corner_cutting(&self) -> bool {
        self.inner.corner_cutting()
    }

    /// True when the costs are uniform (Jump Point Search applies).
    #[getter]
    fn uniform(&self) -> bool {
        self.inner.uniform()
    }

    /// The algorithm `algorithm` resolves to on this grid (`"astar"` or `"jps"`).
    fn resolve(&self, py: Python<'_>, algorithm: &str) -> PyResult<&'static str> {
        let a = GridAlgorithm::from_name(algorithm).and_then(|a| self.inner.resolve(a));
        Ok(planner_name(a.map_err(|e| errors::to_py(py, e))?))
    }

    /// One search from `start` to `goal` (cell indices); returns the plan dict with
    /// `cells`. The GIL is released while it searches.
    #[pyo3(signature = (start, goal, algorithm="auto", heuristic_weight=1.0, max_expansions=None, deadline_s=None))]
    #[allow(clippy::too_many_arguments)]
    fn search<'py>(
        &self,
        py: Python<'py>,
        start: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
        algorithm: &str,
        heuristic_weight: f64,
        max_expansions: Option<&Bound<'py, PyAny>>,
        deadline_s: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let to_py = |e| errors::to_py(py, e);
        let algorithm = GridAlgorithm::from_name(algorithm).and_then(|a| self.inner.resolve(a)).map_err(to_py)?;
        let shape = self.inner.shape().to_vec();
        let s = convert::cell(py, "start", start, &shape)?;
        let g = convert::cell(py, "goal", goal, &shape)?;
        let opts = options(py, heuristic_weight, max_expansions, deadline_s)?;
        let inner = &self.inner;
        let (found, dt) = guard(py, move || {
            let t0 = Instant::now();
            let found = inner.search(s, g, algorithm, &opts)?;
            Ok((found, t0.elapsed().as_secs_f64()))
        })?;
        grid_plan(py, planner_name(algorithm), shape.len(), &found, dt)
    }

    /// Many searches (`pairs`: a sequence of `(start, goal)`), run in parallel with the
    /// GIL released; the plan dicts in the order of `pairs`. Every pair is checked before
    /// any search runs; the first failing search's error is raised.
    #[pyo3(signature = (pairs, algorithm="auto", heuristic_weight=1.0, max_expansions=None, deadline_s=None, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn search_many<'py>(
        &self,
        py: Python<'py>,
        pairs: &Bound<'py, PyAny>,
        algorithm: &str,
        heuristic_weight: f64,
        max_expansions: Option<&Bound<'py, PyAny>>,
        deadline_s: Option<f64>,
        threads: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyList>> {
        let to_py = |e| errors::to_py(py, e);
        let algorithm = GridAlgorithm::from_name(algorithm).and_then(|a| self.inner.resolve(a)).map_err(to_py)?;
        let shape = self.inner.shape().to_vec();
        let opts = options(py, heuristic_weight, max_expansions, deadline_s)?;
        let threads = convert::count_arg(py, "threads", threads)?.map(|t| t.clamp(1, 1024) as usize);
        let mut cells = Vec::new();
        for (i, pair) in pairs.try_iter()?.enumerate() {
            let pair = pair?;
            let n = pair.len().ok();
            if n != Some(2) {
                return Err(to_py(shape_err(
                    &format!("pairs[{i}]"),
                    "a (start, goal) pair",
                    pair.repr().map(|r| r.to_string()).unwrap_or_default(),
                )));
            }
            let s = convert::cell(py, &format!("pairs[{i}].start"), &pair.get_item(0)?, &shape)?;
            let g = convert::cell(py, &format!("pairs[{i}].goal"), &pair.get_item(1)?, &shape)?;
            cells.push((s, g));
        }
        let inner = &self.inner;
        let results = guard(py, move || {
            let t0 = Instant::now();
            let r = inner.search_many(&cells, algorithm, &opts, threads);
            let dt = t0.elapsed().as_secs_f64() / r.len().max(1) as f64;
            r.into_iter().map(|x| x.map(|p| (p, dt))).collect::<skyroute_core::Result<Vec<_>>>()
        })?;
        let out = PyList::empty(py);
        for (found, dt) in &results {
            out.append(grid_plan(py, planner_name(algorithm), shape.len(), found, *dt)?)?;
        }
        Ok(out)
    }
}

/// Grid A* between two cells of an occupancy array (any bool, integer or float dtype,
/// indexed `[x, y]` or `[x, y, z]`, non-zero = blocked): a one-shot `GridSearcher`.
/// Returns the plan dict; the path is in cell units. `algorithm="jps"` runs Jump Point
/// Search, `"auto"` JPS where it applies.
///
/// >>> import numpy as np, skyroute
/// >>> d = skyroute._core.astar(np.zeros((3, 3), dtype=bool), [0, 0], [2, 2])
/// >>> d["status"], d["path"].tolist()
/// ('exact', [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
#[pyfunction]
#[pyo3(signature = (occupancy, start, goal, corner_cutting=false, heuristic_weight=1.0, max_expansions=None, deadline_s=None, algorithm="astar", max_memory_mb=None, costs=None))]
#[allow(clippy::too_many_arguments)]
pub fn astar<'py>(
    py: Python<'py>,
    occupancy: &Bound<'py, PyAny>,
    start: &Bound<'py, PyAny>,
    goal: &Bound<'py, PyAny>,
    corner_cutting: bool,
    heuristic_weight: f64,
    max_expansions: Option<&Bound<'py, PyAny>>,
    deadline_s: Option<f64>,
    algorithm: &str,
    max_memory_mb: Option<f64>,
    costs: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let to_py = |e| errors::to_py(py, e);
    let algorithm = GridAlgorithm::from_name(algorithm).map_err(to_py)?;
    let opts = options(py, heuristic_weight, max_expansions, deadline_s)?;
    // Arguments before allocation: the array's shape, start and goal, and the memory the
    // search needs are checked before the array is converted.
    let mut cells = ([0; 3], [0; 3]);
    let searcher = build_searcher(py, occupancy, costs, corner_cutting, max_memory_mb, |shape| {
        cells = (convert::cell(py, "start", start, shape)?, convert::cell(py, "goal", goal, shape)?);
        Ok(())
    })?;
    let algorithm = searcher.resolve(algorithm).map_err(to_py)?;
    let dim = searcher.shape().len();
    let (found, dt) = guard(py, move || {
        let t0 = Instant::now();
        let found = searcher.search(cells.0, cells.1, algorithm, &opts)?;
        Ok((found, t0.elapsed().as_secs_f64()))
    })?;
    grid_plan(py, planner_name(algorithm), dim, &found, dt)
}
