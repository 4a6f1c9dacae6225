"""One scenario schema that round-trips: resolve -> file dict -> resolve is the identity
(`Scenario.to_dict()` -> `scenario_dict.file_dict` -> the loader -> `to_dict()`), for
every shipped scenario and for a scenario that sets every key of the scenario-file spec
(and the keys skyroute adds) to a value other than its default."""

from __future__ import annotations

from pathlib import Path

import pytest

import skyroute
from skyroute.scenario_dict import file_dict

SCENARIOS = Path(skyroute.scenario_path("paper-2d")).parent
SHIPPED = sorted(p for p in SCENARIOS.rglob("*.toml"))

EVERY_KEY = """
name = "every-key"

[world]
bounds = [[0, 60], [0, 60], [0, 80]]
resolution = 2.0

[[world.obstacles]]
kind = "hemisphere"
center = [20, 25, 0]
radius = 8

[[world.obstacles]]
kind = "cylinder"
center = [40, 12, 0]
radius = 4
height = 30

[[world.obstacles]]
kind = "box"
min = [30, 40, 0]
max = [36, 50, 25]

[[world.obstacles]]
kind = "polygon"
vertices = [[5, 40], [15, 40], [10, 52]]
height = 60

[[world.obstacles]]
kind = "polygon"
vertices = [[50, 50], [55, 50], [55, 55]]

[[world.obstacles]]
kind = "sphere"
center = [45, 30, 40]
radius = 3

[[world.obstacles]]
kind = "circle"
center = [10, 10]
radius = 2

[[world.threats]]
kind = "radar"
center = [45, 45, 0]
radius = 15
intensity = 1.5

[[world.threats]]
kind = "sam"
center = [15, 30, 0]
radius = 10
intensity = 0.5
r50 = 4.0
band = 1.5

[world.random]
seed = 7
count = 4
kind = "cylinder"
radius = [1, 2]
keep_clear = 3.0
height = [5, 20]

[world.terrain]
resolution = 20.0
heights = [[0, 1, 2, 3], [1, 2, 3, 4], [0, 0, 1, 2], [2, 1, 0, 0]]

[uav]
radius = 0.4
margin = 0.3
sensor_range = 15
v_min = 1.0
v_max = 9.0
a_max = 2.5
mass_kg = 2.1
hover_power_w = 310.0

[mission]
start = [1, 1, 20]
goal = [58, 57, 30]
value = 2.0

[cost]
w_threat = 0.4
w_fuel = 0.6
w_altitude = 0.2
fuel_per_m = 1.1
fuel_per_m_climb = 1.7
fuel_per_m_descent = 0.9

[constraints]
h_min = 5.0
h_max = 70.0
h_max_agl = 65.0
max_length = 250.0
max_fuel = 400.0
min_segment = 1.0
max_turn_deg = 170.0
entry_heading_deg = 45.0
entry_tolerance_deg = 15.0
entry_length = 5.0
max_exposure = 10.0
prefer_low = true

[planner]
name = "hybrid"
max_steps = 20000
max_expansions = 50000
deadline_s = 2.5
max_memory_mb = 900.0

[planner.params]
step_m = 0.6
max_escapes = 4

[geo]
origin = [47.397742, 8.545594, 488.0]
"""


def _round_trip(s: skyroute.Scenario) -> tuple[dict, dict]:
    d = s.to_dict()
    back = skyroute.loads_scenario(__import__("json").dumps(file_dict(d)), "json")
    return d, back.to_dict()


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(SCENARIOS)))
def test_every_shipped_scenario_round_trips(path: Path) -> None:
    d, back = _round_trip(skyroute.load_scenario(path))
    assert back == d


def test_every_key_of_the_spec_round_trips() -> None:
    s = skyroute.loads_scenario(EVERY_KEY, "toml")
    d, back = _round_trip(s)
    assert back == d
    # Every key was given a value, none dropped on the way.
    assert d["terrain"]["heights"][3] == [2.0, 1.0, 0.0, 0.0]
    assert d["random"]["count"] == 4 and len(d["obstacles"]) == 7 + 4
    assert {t["kind"] for t in d["threats"]} == {"radar", "sam"}
    assert (d["threats"][1]["r50"], d["threats"][1]["band"]) == (4.0, 1.5)
    assert d["uav"]["hover_power_w"] == 310.0 and d["uav"]["sensor_range"] == 15
    assert d["cost"]["w_altitude"] == 0.2 and d["cost"]["fuel_per_m_climb"] == 1.7
    assert d["cost"]["value"] == 2.0
    assert d["constraints"]["h_max_agl"] == 65.0 and d["constraints"]["prefer_low"] is True
    planner = d["planner"]
    assert (planner["max_expansions"], planner["max_memory_mb"]) == (50000, 900.0)
    assert planner["params"] == {"step_m": 0.6, "max_escapes": 4}
    assert d["geo_origin"] == [47.397742, 8.545594, 488.0]


def test_a_movingai_map_round_trips_by_its_path(tmp_path: Path) -> None:
    maps = Path(__file__).resolve().parents[1] / "data" / "movingai"
    m = next(iter(sorted(maps.rglob("*.map"))))
    text = (
        f'[world]\nbounds = [[0, 1], [0, 1]]\n[world.map]\nmovingai = "{m.as_posix()}"\n'
        "[mission]\nstart = [0, 0]\ngoal = [0, 0]\n"
    )
    try:
        s = skyroute.loads_scenario(text, "toml")
    except skyroute.SkyrouteError as e:  # a map whose corner cell is blocked
        pytest.skip(f"the first map does not take this start: {e}")
    d, back = _round_trip(s)
    assert back == d and d["map"] == m.as_posix()
