//! skyroute._core: thin PyO3 bindings of skyroute-core.
//!
//! Everything here converts and maps errors; nothing plans. Users import `skyroute`, whose
//! Python API wraps these functions; `python/skyroute/_core.pyi` mirrors this module.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use skyroute_core::plan::{Plan, Source};
use skyroute_core::request::{resolve, Budgets};
use skyroute_core::search::{GridAlgorithm, GridSearch, GridSearchOptions};
use skyroute_core::termination::MemoryBudget;
use std::cell::RefCell;
use std::path::PathBuf;
use std::time::Instant;

mod convert;
mod errors;
mod scenario;

use convert::{params_from, path_array};
use errors::guard;
use scenario::PyScenario;

/// The core's plan JSON (`Plan::to_json_with`, the resolved scenario under
/// `"scenario"` when given) read as a dict by Python's `json.loads`, which keeps the
/// core's key order; `path` then becomes an `(N, dim)` float64 array.
fn plan_dict<'py>(py: Python<'py>, plan: &Plan, scenario: Option<&serde_json::Value>) -> PyResult<Bound<'py, PyDict>> {
    let text = plan.to_json_with(scenario);
    let d = py.import("json")?.call_method1("loads", (text,))?.cast_into::<PyDict>()?;
    d.set_item("path", path_array(py, &plan.path.points, plan.dim.clamp(2, 3)))?;
    Ok(d)
}

/// The plan and the resolved scenario of a `plan` call.
#[allow(clippy::too_many_arguments)]
fn run_plan<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    planner: Option<String>,
    params: Option<&Bound<'py, PyDict>>,
    max_steps: Option<&Bound<'py, PyAny>>,
    max_expansions: Option<&Bound<'py, PyAny>>,
    deadline_s: Option<f64>,
    max_memory_mb: Option<f64>,
) -> PyResult<(Plan, serde_json::Value)> {
    let to_py = |e| errors::to_py(py, e);
    let max_steps = convert::count_arg(py, "planner.max_steps", max_steps)?;
    let max_expansions = convert::count_arg(py, "planner.max_expansions", max_expansions)?;
    let scn = scenario.inner.clone();
    let given = params.map(params_from).transpose().map_err(to_py)?.unwrap_or_default();
    let budgets = Budgets { max_steps, max_expansions, deadline_s, max_memory_mb };
    let cfg = resolve(&scn, planner.as_deref(), given, &budgets);
    guard(py, move || {
        let plan = skyroute_core::planners::plan(&scn, &cfg)?;
        Ok((plan, skyroute_core::resolved::scenario_json(&scn)))
    })
}

/// Plans `scenario` with `planner` (default: the scenario's). `params` override the
/// scenario's `[planner.params]` when the planner is the scenario's own, and are the only
/// parameters otherwise; the budgets override the scenario's `[planner]` budgets.
/// Returns the plan JSON as a dict, the resolved scenario under `"scenario"`
/// (`skyroute.plan` wraps it in a `Plan`).
///
/// >>> import skyroute
/// >>> s = skyroute.load_scenario(skyroute.scenario_path("paper-2d"))
/// >>> d = skyroute._core.plan(s, "astar", {"heuristic_weight": 1.0})
/// >>> d["status"], d["path"].shape[1]
/// ('exact', 2)
#[pyfunction]
#[pyo3(signature = (scenario, planner=None, params=None, max_steps=None, max_expansions=None, deadline_s=None, max_memory_mb=None))]
#[allow(clippy::too_many_arguments)]
fn plan<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    planner: Option<String>,
    params: Option<&Bound<'py, PyDict>>,
    max_steps: Option<&Bound<'py, PyAny>>,
    max_expansions: Option<&Bound<'py, PyAny>>,
    deadline_s: Option<f64>,
    max_memory_mb: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let (plan, resolved) =
        run_plan(py, scenario, planner, params, max_steps, max_expansions, deadline_s, max_memory_mb)?;
    plan_dict(py, &plan, Some(&resolved))
}

/// As `plan`, the plan JSON text the core writes (`Plan::to_json_with`, the resolved
/// scenario under `"scenario"`): what `skyroute.Plan.to_json` must reproduce.
///
/// >>> import json, skyroute
/// >>> s = skyroute.load_scenario(skyroute.scenario_path("paper-2d"))
/// >>> list(json.loads(skyroute._core.plan_json(s, "astar")))[:3]
/// ['status', 'planner', 'dim']
#[pyfunction]
#[pyo3(signature = (scenario, planner=None, params=None, max_steps=None, max_expansions=None, deadline_s=None, max_memory_mb=None))]
#[allow(clippy::too_many_arguments)]
fn plan_json<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    planner: Option<String>,
    params: Option<&Bound<'py, PyDict>>,
    max_steps: Option<&Bound<'py, PyAny>>,
    max_expansions: Option<&Bound<'py, PyAny>>,
    deadline_s: Option<f64>,
    max_memory_mb: Option<f64>,
) -> PyResult<String> {
    let (plan, resolved) =
        run_plan(py, scenario, planner, params, max_steps, max_expansions, deadline_s, max_memory_mb)?;
    Ok(plan.to_json_with(Some(&resolved)))
}

/// One sampled field point: unit direction `(dx, dy, dz)`, `|F|`, `|F_att|`.
type FieldRow = (f64, f64, f64, f64, f64);

/// Samples the potential field of an APF planner (or the hybrid's) at `points` (rows of
/// 2 or 3 coordinates). Returns one `(dx, dy, dz, force, attraction)` row per point:
/// the unit step direction, `|F|` and `|F_att|`.
///
/// >>> import skyroute
/// >>> s = skyroute.load_scenario(skyroute.scenario_path("paper-2d"))
/// >>> rows = skyroute._core.apf_field(s, "apf_improved", {}, [[5.0, 5.0]])
/// >>> len(rows), len(rows[0])
/// (1, 5)
#[pyfunction]
#[pyo3(signature = (scenario, planner, params=None, points=Vec::new()))]
fn apf_field<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    planner: String,
    params: Option<&Bound<'py, PyDict>>,
    points: Vec<Vec<f64>>,
) -> PyResult<Vec<FieldRow>> {
    let to_py = |e| errors::to_py(py, e);
    let scn = scenario.inner.clone();
    let given = params.map(params_from).transpose().map_err(to_py)?.unwrap_or_default();
    // The field ignores the budgets: only the planner and its parameters matter.
    let cfg = resolve(&scn, Some(&planner), given, &Budgets::default());
    let dim = scn.world.dim;
    let mut pts = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if p.len() != 2 && p.len() != 3 {
            return Err(to_py(skyroute_core::Error::Shape {
                field: format!("points[{i}]"),
                expected: "2 or 3 coordinates".into(),
                got: format!("{}", p.len()),
            }));
        }
        let mut q = skyroute_core::geom::to_p3(p);
        if dim == 2 {
            q[2] = 0.0;
        }
        pts.push(q);
    }
    let samples = guard(py, move || skyroute_core::planners::field::force_field(&scn, &cfg, &pts))?;
    Ok(samples.iter().map(|s| (s.direction[0], s.direction[1], s.direction[2], s.force, s.attraction)).collect())
}

/// Loads a MovingAI `.map` / `.3dmap` as a boolean array indexed `[x, y]` / `[x, y, z]`
/// (True = blocked). The header is checked against the file's size and the grid against
/// `max_memory_mb` (default: a quarter of the physical memory) before it is allocated.
///
/// >>> import pathlib, tempfile, skyroute
/// >>> p = pathlib.Path(tempfile.mkdtemp()) / "t.map"
/// >>> _ = p.write_text("type octile\nheight 1\nwidth 2\nmap\n.@\n")
/// >>> skyroute._core.load_movingai(p).tolist()
/// [[False], [True]]
#[pyfunction]
#[pyo3(signature = (path, max_memory_mb=None))]
fn load_movingai(py: Python<'_>, path: PathBuf, max_memory_mb: Option<f64>) -> PyResult<Bound<'_, PyAny>> {
    let budget = MemoryBudget::from_mb(max_memory_mb).map_err(|e| errors::to_py(py, e))?;
    let grid = guard(py, move || skyroute_core::movingai::load_map_within(&path, &budget))?;
    convert::occupancy_array(py, grid)
}

/// Loads a MovingAI `.scen` / `.3dscen` as a list of dicts
/// `{bucket, start, goal, optimal}` (start/goal: cell index tuples of the map's dimension).
#[pyfunction]
fn load_movingai_scenarios(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyList>> {
    let three_d = path.extension().is_some_and(|e| e == "3dscen");
    let problems = guard(py, move || skyroute_core::movingai::load_scenarios(&path))?;
    let dim = if three_d { 3 } else { 2 };
    let out = PyList::empty(py);
    for p in problems {
        let d = PyDict::new(py);
        d.set_item("bucket", p.bucket)?;
        d.set_item("start", p.start[..dim].to_vec())?;
        d.set_item("goal", p.goal[..dim].to_vec())?;
        d.set_item("optimal", p.optimal)?;
        out.append(d)?;
    }
    Ok(out)
}

thread_local! {
    /// Search buffers reused by every `astar` call of a thread.
    static GRID_SEARCH: RefCell<GridSearch> = RefCell::new(GridSearch::new());
}

/// Grid A* between two cells of an occupancy array (bool or uint8, indexed `[x, y]` or
/// `[x, y, z]`, non-zero = blocked). Returns the plan dict; the path is in cell units.
/// `algorithm="jps"` runs Jump Point Search instead (2D only; the same optimal cost, the
/// full cell-by-cell path).
///
/// >>> import numpy as np, skyroute
/// >>> d = skyroute._core.astar(np.zeros((3, 3), dtype=bool), [0, 0], [2, 2])
/// >>> d["status"], d["path"].tolist()
/// ('exact', [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
#[pyfunction]
#[pyo3(signature = (occupancy, start, goal, corner_cutting=false, heuristic_weight=1.0, max_expansions=None, deadline_s=None, algorithm="astar", max_memory_mb=None))]
#[allow(clippy::too_many_arguments)]
fn astar<'py>(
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
) -> PyResult<Bound<'py, PyDict>> {
    let to_py = |e| errors::to_py(py, e);
    let algorithm = GridAlgorithm::from_name(algorithm).map_err(to_py)?;
    let max_expansions = convert::count_arg(py, "max_expansions", max_expansions)?;
    let budget = MemoryBudget::from_mb(max_memory_mb).map_err(to_py)?;
    // Arguments before allocation: the array's shape, start and goal, and the memory the
    // search needs are checked before the array is converted.
    let shape = convert::occupancy_shape("occupancy", occupancy).map_err(to_py)?;
    let s = convert::cell(py, "start", start, &shape)?;
    let g = convert::cell(py, "goal", goal, &shape)?;
    convert::check_search_memory("occupancy", occupancy, &shape, &budget).map_err(to_py)?;
    // The array is read once, in its own order, into the search map (no copy to a grid).
    let map = convert::occupancy_map("occupancy", occupancy).map_err(to_py)?;
    let dim = map.dim;
    let opts = GridSearchOptions { corner_cutting, heuristic_weight, max_expansions, deadline_s };
    let plan = guard(py, move || {
        let t0 = Instant::now();
        let found = GRID_SEARCH.with(|cell| map.search(algorithm, s, g, &opts, &mut cell.borrow_mut()))?;
        let mut plan = Plan::from_search("astar", dim, Source::Astar, &found);
        plan.stats.time_s = t0.elapsed().as_secs_f64();
        Ok(plan)
    })?;
    plan_dict(py, &plan, None)
}

/// Panics inside the guard: lets the tests check that no panic crosses into Python.
#[pyfunction]
fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    guard(py, || -> skyroute_core::Result<()> { panic!("deliberate panic for the test suite") })
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("PLANNERS", skyroute_core::planners::PLANNERS.to_vec())?;
    m.add("DEFAULT_PLANNER", skyroute_core::scenario::DEFAULT_PLANNER)?;
    m.add("PLANNER_PARAMS_JSON", skyroute_core::planners::declared::declared_json().to_string())?;
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan_json, m)?)?;
    m.add_function(wrap_pyfunction!(apf_field, m)?)?;
    m.add_function(wrap_pyfunction!(load_movingai, m)?)?;
    m.add_function(wrap_pyfunction!(load_movingai_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(astar, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    Ok(())
}
