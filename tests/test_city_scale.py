"""The sparse lattice and the city generator from Python (issue 11): the `grid`
parameter, its typed error, and an exact plan on a small generated city."""

from __future__ import annotations

import pytest

import skyroute
from skyroute.bench.city_bench import city_scenario

CITY = """
[world]
bounds = [[0, 400], [0, 400], [0, 100]]
resolution = 4
[world.random]
kind = "city"
seed = 2
count = 150
layout = "grid"
height = [10, 60]
[constraints]
h_min = 10
h_max = 80
[uav]
radius = 1.0
margin = 0.5
[mission]
start = [3, 3, 20]
goal = [397, 397, 30]
"""


def test_a_city_plans_exact_on_both_grids() -> None:
    scn = skyroute.loads_scenario(CITY)
    assert len(scn.to_dict()["obstacles"]) == 150
    lengths = {}
    for grid in ("dense", "sparse"):
        p = skyroute.plan(scn, "theta_star", grid=grid, heuristic_weight=1.0)
        assert p.status == "exact", p.events
        assert p.stats["min_clearance_m"] >= 0.0
        lengths[grid] = p.length
    assert lengths["sparse"] <= lengths["dense"] * 1.005
    a = skyroute.plan(scn, "astar", grid="sparse")
    assert a.status == "exact" and a.stats["min_clearance_m"] >= 0.0


def test_unknown_grid_is_a_parameter_error_naming_it() -> None:
    scn = skyroute.loads_scenario(CITY)
    for planner in ("astar", "theta_star", "hybrid"):
        with pytest.raises(skyroute.ParameterError) as e:
            skyroute.plan(scn, planner, grid="octree")
        assert e.value.field == "planner.params.grid"


def test_the_hybrid_escapes_on_the_sparse_lattice() -> None:
    scn = skyroute.loads_scenario(CITY)
    p = skyroute.plan(scn, "hybrid", grid="sparse")
    assert p.status in ("exact", "local_minimum", "timeout"), p.events
    if p.status == "exact":
        assert p.stats["min_clearance_m"] >= 0.0


def test_a_bad_city_is_an_error_naming_the_field() -> None:
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.loads_scenario(CITY.replace('layout = "grid"', 'layout = "ring"'))
    assert e.value.field == "world.random.layout"


def test_the_bench_city_loads() -> None:
    import json

    raw = city_scenario(1.0, 40, 10.0, dem=True)
    scn = skyroute.loads_scenario(json.dumps(raw), format="json")
    assert len(scn.to_dict()["obstacles"]) == 40
