"""skyroute.geo: ENU <-> WGS84 through pymap3d, and geodetic scenario keys."""

from __future__ import annotations

import math

import pytest

from skyroute.geo import GeoError, enu_to_geodetic, geodetic_to_enu, origin_of, resolve_geo

ORIGIN = (47.397742, 8.545594, 488.0)


def test_round_trip_below_a_millimetre_over_ten_kilometres():
    pts = [
        [x, y, z]
        for x in (-10000, -150.5, 0, 3.25, 9999)
        for y in (-7000, 0, 42.1)
        for z in (0, 35, 500)
    ]
    back = geodetic_to_enu(enu_to_geodetic(pts, ORIGIN), ORIGIN)
    err = max(math.dist(p, q) for p, q in zip(pts, back, strict=True))
    assert err < 1e-6


def test_known_offsets_north_and_east():
    # One degree of latitude is about 111.2 km at 47 deg N; 1e-3 deg is ~111.2 m.
    [(x, y, z)] = geodetic_to_enu([[ORIGIN[0] + 1e-3, ORIGIN[1], ORIGIN[2]]], ORIGIN)
    assert abs(x) < 1e-6 and 111.0 < y < 111.4 and abs(z) < 0.01
    [(x, y, _)] = geodetic_to_enu([[ORIGIN[0], ORIGIN[1] + 1e-3]], ORIGIN)
    assert 75.0 < x < 75.5 and abs(y) < 0.01  # cos(47.4 deg) * 111.3 m


def test_2d_points_are_on_the_tangent_plane():
    [(lat, lon, alt)] = enu_to_geodetic([[0, 0]], ORIGIN)
    assert (round(lat, 9), round(lon, 9), round(alt, 6)) == (ORIGIN[0], ORIGIN[1], ORIGIN[2])


def test_resolve_geo_converts_obstacles_and_threats():
    [(lat, lon, _)] = enu_to_geodetic([[30.0, -20.0, 0.0]], ORIGIN)
    ring = enu_to_geodetic([[0, 0], [10, 0], [5, 8]], ORIGIN)
    raw = {
        "world": {
            "bounds": [[-100, 100], [-100, 100], [0, 50]],
            "obstacles": [
                {"kind": "cylinder", "center_geo": [lat, lon], "radius": 4, "height": 20},
                {"kind": "sphere", "center_geo": [lat, lon, ORIGIN[2] + 12.0], "radius": 3},
                {"kind": "polygon", "vertices_geo": [[a, b] for a, b, _ in ring]},
                {"kind": "box", "min": [1, 1, 0], "max": [2, 2, 2]},
            ],
            "threats": [{"kind": "radar", "center_geo": [lat, lon], "radius": 15}],
        },
        "mission": {"start": [0, 0, 0], "goal": [1, 1, 1]},
        "geo": {"origin": list(ORIGIN)},
    }
    out = resolve_geo(raw)
    obs = out["world"]["obstacles"]
    assert "center_geo" not in obs[0] and "vertices_geo" not in obs[2]
    assert math.dist(obs[0]["center"], [30, -20, 0]) < 1e-6
    assert obs[0]["center"][2] == 0.0  # no altitude: on the ground
    assert abs(obs[1]["center"][2] - 12.0) < 0.001  # 12 m up, minus 0.1 mm of curvature
    for v, w in zip(obs[2]["vertices"], [[0, 0], [10, 0], [5, 8]], strict=True):
        assert len(v) == 2 and math.dist(v, w) < 1e-6
    assert obs[3] == raw["world"]["obstacles"][3]
    assert math.dist(out["world"]["threats"][0]["center"], [30, -20, 0]) < 1e-6
    assert "center_geo" in raw["world"]["obstacles"][0]  # the input is not modified


def test_resolve_geo_2d_world_gives_2d_centres():
    raw = {
        "world": {
            "bounds": [[-10, 10], [-10, 10]],
            "obstacles": [{"kind": "circle", "center_geo": [47.0, 8.0], "radius": 2}],
        },
        "geo": {"origin": [47.0, 8.0, 0.0]},
    }
    c = resolve_geo(raw)["world"]["obstacles"][0]["center"]
    assert len(c) == 2 and max(map(abs, c)) < 1e-6


def test_without_origin_the_error_names_the_field():
    raw = {
        "world": {
            "bounds": [[0, 10], [0, 10]],
            "obstacles": [{"kind": "circle", "center_geo": [47.0, 8.0], "radius": 2}],
        }
    }
    with pytest.raises(GeoError, match=r"world\.obstacles\[0\]\.center_geo.*geo\.origin"):
        resolve_geo(raw)
    raw["world"]["obstacles"] = [
        {"kind": "polygon", "vertices_geo": [[47, 8], [47.1, 8], [47, 8.1]]}
    ]
    with pytest.raises(ValueError, match=r"vertices_geo.*geo\.origin"):
        resolve_geo(raw)


def test_geo_error_is_a_scenario_error():
    errors = pytest.importorskip("skyroute.errors")
    assert issubclass(GeoError, errors.ScenarioError)


@pytest.mark.parametrize(
    "origin, match",
    [
        ([91, 0, 0], r"latitude"),
        ([0, 200, 0], r"longitude"),
        ([0, float("nan"), 0], r"finite"),
        ([1], r"lat, lon"),
    ],
)
def test_bad_origin(origin, match):
    with pytest.raises(GeoError, match=match):
        resolve_geo({"world": {"bounds": [[0, 1], [0, 1]]}, "geo": {"origin": origin}})


def test_both_local_and_geo_is_an_error():
    raw = {
        "world": {
            "bounds": [[0, 10], [0, 10]],
            "obstacles": [{"kind": "circle", "center": [1, 1], "center_geo": [47, 8], "radius": 1}],
        },
        "geo": {"origin": [47, 8, 0]},
    }
    with pytest.raises(GeoError, match="not both"):
        resolve_geo(raw)


def test_origin_of_raw_and_resolved():
    assert origin_of({"geo": {"origin": [1, 2, 3]}}) == (1.0, 2.0, 3.0)
    assert origin_of({"geo_origin": [1, 2, 3]}) == (1.0, 2.0, 3.0)
    assert origin_of({"geo_origin": None}) is None and origin_of(None) is None


def test_loads_scenario_resolves_geo_keys():
    skyroute = pytest.importorskip("skyroute")
    if not hasattr(skyroute, "loads_scenario"):
        pytest.skip("the binding is not built")
    [(lat, lon, _)] = enu_to_geodetic([[20.0, 25.0]], ORIGIN)
    scn = skyroute.loads_scenario(
        f"""
[world]
bounds = [[0, 60], [0, 60]]
[[world.obstacles]]
kind = "circle"
center_geo = [{lat!r}, {lon!r}]
radius = 5
[mission]
start = [1, 1]
goal = [55, 55]
[geo]
origin = [{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]
"""
    )
    [ob] = scn.obstacles
    assert math.dist(ob["center"][:2], [20.0, 25.0]) < 1e-6


def test_mission_start_and_goal_in_geo():
    [(lat, lon, alt)] = enu_to_geodetic([[40.0, 30.0, 12.0]], ORIGIN)
    raw = {
        "world": {"bounds": [[0, 60], [0, 60], [0, 30]]},
        "mission": {"start_geo": [ORIGIN[0], ORIGIN[1]], "goal_geo": [lat, lon, alt]},
        "geo": {"origin": list(ORIGIN)},
    }
    m = resolve_geo(raw)["mission"]
    assert m["start"] == pytest.approx([0, 0, 0], abs=1e-6)
    assert m["goal"] == pytest.approx([40, 30, 12], abs=1e-6)
    del raw["geo"]
    with pytest.raises(GeoError, match=r"mission\.start_geo.*geo\.origin"):
        resolve_geo(raw)
