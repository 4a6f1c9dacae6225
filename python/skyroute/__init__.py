"""skyroute: path planning for quadrotor UAVs.

Improved artificial potential fields in 2D, plane-decomposed potential fields in 3D,
grid A* and their hybrid, with a mission model (threats, fuel, constraints), map exports
and a web viewer. The engine is Rust (``skyroute._core``); this package is its face.

>>> import skyroute
>>> scn = skyroute.load_scenario(skyroute.scenario_path("paper-2d"))
>>> plan = skyroute.plan(scn)
>>> plan.status in skyroute.STATUSES
True
"""

from __future__ import annotations

from skyroute._core import __version__
from skyroute.api import PLANNERS, plan, planner_params, scenario_path
from skyroute.errors import (
    EndpointError,
    FileError,
    GeoDataError,
    InvalidValueError,
    MemoryBudgetError,
    MissingExtraError,
    ParameterError,
    PlanningError,
    ScenarioError,
    ScenarioSyntaxError,
    ShapeError,
    SkyrouteError,
    UnknownKeyError,
    UnknownPlannerError,
)
from skyroute.grid import Grid, MovingAIProblem, astar, load_movingai, load_movingai_scenarios
from skyroute.plan import STATUSES, Plan
from skyroute.scenario import Scenario, load_scenario, loads_scenario

__all__ = [
    "PLANNERS",
    "STATUSES",
    "EndpointError",
    "FileError",
    "GeoDataError",
    "Grid",
    "InvalidValueError",
    "MemoryBudgetError",
    "MissingExtraError",
    "MovingAIProblem",
    "ParameterError",
    "Plan",
    "PlanningError",
    "Scenario",
    "ScenarioError",
    "ScenarioSyntaxError",
    "ShapeError",
    "SkyrouteError",
    "UnknownKeyError",
    "UnknownPlannerError",
    "__version__",
    "astar",
    "load_movingai",
    "load_movingai_scenarios",
    "load_scenario",
    "loads_scenario",
    "plan",
    "planner_params",
    "scenario_path",
]
