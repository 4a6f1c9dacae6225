# Stubs of the native module skyroute._core (crates/skyroute-py). Keep in step with it:
# tests/test_stubs.py checks that every name here exists in the extension and back.
from collections.abc import Mapping, Sequence
from os import PathLike
from typing import Any, overload

import numpy as np
import numpy.typing as npt

__version__: str
PLANNERS: list[str]
DEFAULT_PLANNER: str
PLANNER_PARAMS_JSON: str

class Scenario:
    @staticmethod
    def load(path: str | PathLike[str]) -> Scenario: ...
    @staticmethod
    def from_toml(text: str, base_dir: str | PathLike[str] | None = None) -> Scenario: ...
    @staticmethod
    def from_json(text: str, base_dir: str | PathLike[str] | None = None) -> Scenario: ...
    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], base_dir: str | PathLike[str] | None = None
    ) -> Scenario: ...
    @classmethod
    def _from_state(
        cls, text: str, json: bool, base_dir: str | None, seed: int | None
    ) -> Scenario: ...
    #: What skyroute.places resolved from GIS files (set by the Python loader only).
    places: Any
    def reseed(self, seed: int) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def dim(self) -> int: ...
    @property
    def bounds(self) -> list[tuple[float, float]]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def start(self) -> list[float]: ...
    @property
    def goal(self) -> list[float]: ...
    @property
    def uav(self) -> dict[str, Any]: ...
    @property
    def obstacles(self) -> list[dict[str, Any]]: ...
    @property
    def threats(self) -> list[dict[str, Any]]: ...
    @property
    def geo_origin(self) -> tuple[float, float, float] | None: ...
    @property
    def planner(self) -> dict[str, Any]: ...
    @overload
    def clearance_at(self, x: float, y: float, z: float = 0.0) -> float: ...
    @overload
    def clearance_at(self, x: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def to_dict(self) -> dict[str, Any]: ...

def plan(
    scenario: Scenario,
    planner: str | None = None,
    params: dict[str, bool | int | float | str] | None = None,
    max_steps: int | None = None,
    max_expansions: int | None = None,
    deadline_s: float | None = None,
    max_memory_mb: float | None = None,
) -> dict[str, Any]: ...
def plan_json(
    scenario: Scenario,
    planner: str | None = None,
    params: dict[str, bool | int | float | str] | None = None,
    max_steps: int | None = None,
    max_expansions: int | None = None,
    deadline_s: float | None = None,
    max_memory_mb: float | None = None,
) -> str: ...
def apf_field(
    scenario: Scenario,
    planner: str,
    params: dict[str, bool | int | float | str] | None = None,
    points: Sequence[Sequence[float]] = ...,
) -> list[tuple[float, float, float, float, float]]: ...
def load_movingai(
    path: str | PathLike[str], max_memory_mb: float | None = None
) -> npt.NDArray[np.bool_]: ...
def load_movingai_scenarios(path: str | PathLike[str]) -> list[dict[str, Any]]: ...
def _panic_for_test() -> None: ...
def astar(
    occupancy: Any,
    start: Sequence[int],
    goal: Sequence[int],
    corner_cutting: bool = False,
    heuristic_weight: float = 1.0,
    max_expansions: int | None = None,
    deadline_s: float | None = None,
    algorithm: str = "astar",
    max_memory_mb: float | None = None,
    costs: Any = None,
) -> dict[str, Any]: ...

class Session:
    def __init__(
        self, scenario: Scenario, params: dict[str, bool | int | float | str] | None = None
    ) -> None: ...
    def insert_points(
        self, points: Any, origin: Sequence[float], max_range: float | None = None
    ) -> None: ...
    def insert_depth(
        self,
        depth: Any,
        pose: Any,
        fx: float,
        fy: float,
        cx: float,
        cy: float,
        max_range: float | None = None,
    ) -> None: ...
    def replan(
        self, position: Sequence[float], velocity: Sequence[float] | None = None
    ) -> dict[str, Any]: ...
    def clearance(self, points: Any) -> npt.NDArray[np.float64]: ...
    def set_goal(self, goal: Sequence[float]) -> None: ...
    def update_field(self) -> None: ...
    @property
    def status(self) -> str: ...
    def occupied(self) -> npt.NDArray[np.float64]: ...
    def stats(self) -> dict[str, Any]: ...

def fly(
    scenario: Scenario,
    width: int = 160,
    height: int = 120,
    hfov_deg: float = 90.0,
    vfov_deg: float = 60.0,
    rate_hz: float = 10.0,
    max_time_s: float | None = None,
    params: dict[str, bool | int | float | str] | None = None,
    goal: Sequence[float] | None = None,
) -> tuple[dict[str, Any], dict[str, Any]]: ...
def render_depth(
    scenario: Scenario,
    pose: npt.NDArray[np.float64],
    width: int = 160,
    height: int = 120,
    hfov_deg: float = 90.0,
    vfov_deg: float = 60.0,
    max_range: float = 15.0,
) -> npt.NDArray[np.float32]: ...

class GridSearcher:
    def __new__(
        cls,
        occupancy: Any,
        corner_cutting: bool = False,
        costs: Any = None,
        max_memory_mb: float | None = None,
    ) -> GridSearcher: ...
    @property
    def shape(self) -> list[int]: ...
    @property
    def corner_cutting(self) -> bool: ...
    @property
    def uniform(self) -> bool: ...
    def resolve(self, algorithm: str) -> str: ...
    def search(
        self,
        start: Sequence[int],
        goal: Sequence[int],
        algorithm: str = "auto",
        heuristic_weight: float = 1.0,
        max_expansions: int | None = None,
        deadline_s: float | None = None,
    ) -> dict[str, Any]: ...
    def search_many(
        self,
        pairs: Any,
        algorithm: str = "auto",
        heuristic_weight: float = 1.0,
        max_expansions: int | None = None,
        deadline_s: float | None = None,
        threads: int | None = None,
    ) -> list[dict[str, Any]]: ...
