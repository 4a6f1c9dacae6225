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
) -> dict[str, Any]: ...
