"""The bad-input contract: every case raises the typed error that names the field and
the value; outcomes (no path, budget hit) are statuses, tested in test_api.py."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import skyroute
from skyroute import errors

SCN_2D = """
[world]
bounds = [[0, 20], [0, 20]]
resolution = {resolution}
[[world.obstacles]]
kind = "circle"
center = [10, 10]
radius = {radius}
[uav]
radius = 0.5
margin = 0.5
[mission]
start = {start}
goal = {goal}
"""


def scn(
    start: str = "[1, 1]", goal: str = "[18, 18]", radius: str = "3", resolution: str = "1.0"
) -> str:
    return SCN_2D.format(start=start, goal=goal, radius=radius, resolution=resolution)


# --- the hierarchy ----------------------------------------------------------------------


def test_hierarchy() -> None:
    assert issubclass(errors.ScenarioError, errors.SkyrouteError)
    assert issubclass(errors.ScenarioError, ValueError)
    assert issubclass(errors.PlanningError, errors.SkyrouteError)
    assert issubclass(errors.PlanningError, ValueError)
    for cls in (
        errors.ScenarioSyntaxError,
        errors.UnknownKeyError,
        errors.InvalidValueError,
        errors.ShapeError,
    ):
        assert issubclass(cls, errors.ScenarioError)
    for cls in (errors.EndpointError, errors.ParameterError, errors.UnknownPlannerError):
        assert issubclass(cls, errors.PlanningError)
    assert issubclass(errors.FileError, OSError)
    assert issubclass(errors.FileError, errors.SkyrouteError)
    for name in errors.__all__:
        assert getattr(skyroute, name) is getattr(errors, name)


def test_every_error_carries_field_and_value() -> None:
    e = errors.EndpointError("m", field="mission.start", value="[1.0, 2.0]")
    assert (e.field, e.value, str(e)) == ("mission.start", "[1.0, 2.0]", "m")
    s = errors.ScenarioSyntaxError("m", field="f", value="3", line=3)
    assert s.line == 3


# --- endpoints --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("start", "goal", "field", "value"),
    [
        ("[-1, 1]", "[18, 18]", "mission.start", "[-1.0, 1.0]"),
        ("[1, 25]", "[18, 18]", "mission.start", "[1.0, 25.0]"),
        ("[1, 1]", "[20.5, 18]", "mission.goal", "[20.5, 18.0]"),
        ("[10, 10]", "[18, 18]", "mission.start", "[10.0, 10.0]"),  # inside the circle
        ("[13.5, 10]", "[18, 18]", "mission.start", "[13.5, 10.0]"),  # inside the inflation
        ("[1, 1]", "[10, 6.5]", "mission.goal", "[10.0, 6.5]"),
    ],
)
def test_endpoint_out_of_bounds_or_in_an_inflated_obstacle(
    start: str, goal: str, field: str, value: str
) -> None:
    with pytest.raises(skyroute.EndpointError) as e:
        skyroute.loads_scenario(scn(start=start, goal=goal))
    assert e.value.field == field
    assert e.value.value == value
    assert field in str(e.value)


def test_endpoint_just_outside_the_inflation_is_fine() -> None:
    s = skyroute.loads_scenario(scn(start="[14.1, 10]"))
    assert s.start == [14.1, 10.0]


def test_grid_astar_endpoints() -> None:
    occ = np.zeros((5, 5), dtype=bool)
    occ[2, 2] = True
    with pytest.raises(skyroute.EndpointError) as e:
        skyroute.astar(occ, (2, 2), (4, 4))
    assert e.value.field == "start"
    with pytest.raises(skyroute.EndpointError) as e:
        skyroute.astar(occ, (0, 0), (5, 0))
    assert e.value.field == "goal"
    with pytest.raises(skyroute.EndpointError) as e:
        skyroute.astar(occ, (-1, 0), (4, 4))
    assert e.value.field == "start"


# --- numbers out of their domain --------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "field"),
    [
        (scn(radius="nan"), "world.obstacles[0].radius"),
        (scn(radius="inf"), "world.obstacles[0].radius"),
        (scn(radius="-2"), "world.obstacles[0].radius"),
        (scn(radius="0"), "world.obstacles[0].radius"),
        (scn(resolution="-1.0"), "world.resolution"),
        (scn(resolution="0.0"), "world.resolution"),
        (scn(resolution="nan"), "world.resolution"),
        (scn(start="[nan, 1]"), "mission.start[0]"),
        (scn(goal="[18, inf]"), "mission.goal[1]"),
        (scn().replace("radius = 0.5", "radius = -0.5"), "uav.radius"),
        (scn().replace("margin = 0.5", "margin = nan"), "uav.margin"),
        (
            scn().replace("bounds = [[0, 20], [0, 20]]", "bounds = [[0, 20], [5, 5]]"),
            "world.bounds[1]",
        ),
    ],
)
def test_invalid_values_name_the_field(text: str, field: str) -> None:
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.loads_scenario(text)
    assert e.value.field == field
    assert e.value.value is not None and e.value.value != ""
    assert isinstance(e.value, ValueError)


def test_nan_budget_and_parameters(scenario_2d: skyroute.Scenario) -> None:
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.plan(scenario_2d, deadline_s=math.nan)
    assert e.value.field == "planner.deadline_s"
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.plan(scenario_2d, deadline_s=-1.0)
    assert e.value.field == "planner.deadline_s" and e.value.value == "-1.0"
    with pytest.raises(skyroute.ParameterError) as e:
        skyroute.plan(scenario_2d, heuristic_weight=math.nan)
    assert e.value.field == "planner.params.heuristic_weight"
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.astar(np.zeros((4, 4), bool), (0, 0), (3, 3), heuristic_weight=math.inf)
    assert e.value.field == "heuristic_weight"
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.astar(np.zeros((4, 4), bool), (0, 0), (3, 3), deadline_s=0.0)
    assert e.value.field == "deadline_s"


# --- files ------------------------------------------------------------------------------


def test_empty_file(write: Callable[[str, str], Path]) -> None:
    for text in ("", "   \n\n"):
        with pytest.raises(skyroute.ScenarioSyntaxError) as e:
            skyroute.load_scenario(write("empty.toml", text))
        assert isinstance(e.value.line, int)
        assert "empty" in str(e.value)
    with pytest.raises(skyroute.ScenarioSyntaxError):
        skyroute.loads_scenario("", format="json")


def test_malformed_toml_gives_the_line(write: Callable[[str, str], Path]) -> None:
    p = write("bad.toml", "name = 'x'\n[world]\nbounds = = [[0, 10], [0, 10]]\n[mission]\n")
    with pytest.raises(skyroute.ScenarioSyntaxError) as e:
        skyroute.load_scenario(p)
    assert e.value.line == 3
    assert "line 3" in str(e.value)
    assert e.value.field == str(p)


def test_malformed_json_gives_the_line(write: Callable[[str, str], Path]) -> None:
    p = write(
        "bad.json", '{"world": {"bounds": [[0, 10], [0, 10]]},\n "mission": {"start": [1, 1],,}}'
    )
    with pytest.raises(skyroute.ScenarioSyntaxError) as e:
        skyroute.load_scenario(p)
    assert e.value.line == 2


def test_wrong_type_is_a_syntax_error_with_line() -> None:
    with pytest.raises(skyroute.ScenarioSyntaxError) as e:
        skyroute.loads_scenario(scn().replace("resolution = 1.0", 'resolution = "fine"'))
    assert e.value.line == 4


def test_missing_file_is_file_error(tmp_path: Path) -> None:
    with pytest.raises(skyroute.FileError) as e:
        skyroute.load_scenario(tmp_path / "nope.toml")
    assert isinstance(e.value, OSError)
    assert e.value.field == str(tmp_path / "nope.toml")
    with pytest.raises(skyroute.FileError):
        skyroute.load_movingai(tmp_path / "nope.map")


@pytest.mark.parametrize(
    ("text", "key", "line"),
    [
        (
            scn().replace("resolution = 1.0", "resolution = 1.0\nresolutoin = 2.0"),
            "world.resolutoin",
            5,
        ),
        (scn().replace("margin = 0.5", "margin = 0.5\nspeed = 3"), "uav.speed", 12),
        ("colour = 'red'\n" + scn(), "colour", 1),
    ],
)
def test_unknown_key_names_the_key(text: str, key: str, line: int) -> None:
    with pytest.raises(skyroute.UnknownKeyError) as e:
        skyroute.loads_scenario(text)
    assert e.value.field == key
    assert e.value.value == key.rsplit(".", 1)[-1]
    assert e.value.line == line
    assert key.rsplit(".", 1)[-1] in str(e.value)


# --- arrays -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "occupancy",
    [
        np.zeros((4, 4), dtype=np.complex128),
        np.zeros((4, 4), dtype="U1"),
        np.zeros(16, dtype=bool),
        np.zeros((2, 2, 2, 2), dtype=bool),
        np.zeros((0, 4), dtype=bool),
        [[False, False], [False, False]],
        "not an array",
    ],
)
def test_wrong_occupancy_is_shape_error(occupancy: object) -> None:
    with pytest.raises(skyroute.ShapeError) as e:
        skyroute.astar(occupancy, (0, 0), (1, 1))  # type: ignore[arg-type]
    assert e.value.field == "occupancy"
    assert e.value.value


@pytest.mark.parametrize(
    ("start", "goal", "field"),
    [((0, 0, 0), (3, 3), "start"), ((0, 0), (3,), "goal"), ("ab", (3, 3), "start")],
)
def test_wrong_cell_is_shape_error(start: object, goal: object, field: str) -> None:
    with pytest.raises(skyroute.ShapeError) as e:
        skyroute.astar(np.zeros((4, 4), dtype=bool), start, goal)  # type: ignore[arg-type]
    assert e.value.field == field


# --- planners ---------------------------------------------------------------------------


def test_unknown_planner(scenario_2d: skyroute.Scenario, base_2d: str) -> None:
    with pytest.raises(skyroute.UnknownPlannerError) as e:
        skyroute.plan(scenario_2d, "dijkstra_deluxe")
    assert e.value.field == "planner.name"
    assert e.value.value == "dijkstra_deluxe"
    assert "astar" in str(e.value)
    in_file = skyroute.loads_scenario(base_2d.replace('name = "astar"', 'name = "nope"'))
    with pytest.raises(skyroute.UnknownPlannerError):
        skyroute.plan(in_file)


def test_unknown_or_bad_parameter(scenario_2d: skyroute.Scenario) -> None:
    with pytest.raises(skyroute.ParameterError) as e:
        skyroute.plan(scenario_2d, "astar", hueristic_weight=2.0)
    assert e.value.field == "planner.params.hueristic_weight"
    assert "2.0" in str(e.value.value)
    with pytest.raises(skyroute.ParameterError) as e:
        skyroute.plan(scenario_2d, "astar", corner_cutting=[1, 2])
    assert e.value.field == "planner.params.corner_cutting"


def test_negative_budgets_and_seeds(scenario_2d: skyroute.Scenario) -> None:
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.plan(scenario_2d, max_steps=-1)
    assert (e.value.field, e.value.value) == ("planner.max_steps", "-1")
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.plan(scenario_2d, max_expansions=-5)
    assert e.value.field == "planner.max_expansions"
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.astar(np.zeros((4, 4), bool), (0, 0), (3, 3), max_expansions=-1)
    assert e.value.field == "max_expansions"
    paper = skyroute.load_scenario(skyroute.scenario_path("paper-2d"))
    with pytest.raises(skyroute.InvalidValueError) as e:
        paper.reseed(-3)
    assert e.value.field == "world.random.seed"


def test_reseed_without_generator(scenario_2d: skyroute.Scenario) -> None:
    with pytest.raises(skyroute.InvalidValueError) as e:
        scenario_2d.reseed(3)
    assert e.value.field == "world.random"


def test_no_panic_crosses_into_python() -> None:
    with pytest.raises(skyroute.SkyrouteError) as e:
        skyroute._core._panic_for_test()
    assert type(e.value) is skyroute.SkyrouteError
    assert "deliberate panic" in str(e.value)
