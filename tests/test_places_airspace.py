"""Airspaces (issue #10, section 2): ``kind = "airspace"`` imports from OpenAir files and
GIS layers, with floors and ceilings in AMSL or AGL, as the core's polygon slabs; the
slab shape itself (validation, exact distance, flying under and around one)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import skyroute
from skyroute.places.airspace import parse_altitude, read_openair

shapely = pytest.importorskip("shapely")
pytest.importorskip("aerofiles")
pytest.importorskip("pyogrio")

ORIGIN = (47.0, 8.0, 400.0)
SF = skyroute.scenario_path("sf-combined").parent / "data"


def scenario(extra: str, bounds: str = "[[-100, 100], [-100, 100], [0, 300]]") -> str:
    return f"""
[geo]
origin = [{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]
[world]
bounds = {bounds}
resolution = 4.0
{extra}
[mission]
start = [-90, -90, 10]
goal = [90, 90, 10]
"""


def test_openair_file_circle_arc_and_heights() -> None:
    geoms, tags, ids = read_openair(SF / "sf-airspace.txt", "sf-airspace.txt", "f")
    assert [t["class"] for t in tags] == ["R", "Q"]
    assert tags[0]["floor"] == "SFC" and tags[1]["ceiling"] == "1000ft AMSL"
    assert ids[0].startswith("airspace 'TELEGRAPH HILL")
    # DC 0.05: a circle of 0.05 NM (92.6 m), as points 2 degrees apart.
    scn = skyroute.load_scenario(skyroute.scenario_path("sf-combined"))
    slabs = [o for o in scn.obstacles if o["kind"] == "slab"]
    circle, danger = slabs
    c = np.mean(circle["vertices"], axis=0)
    r = np.linalg.norm(np.asarray(circle["vertices"]) - c, axis=1)
    assert len(circle["vertices"]) == 180 and r == pytest.approx(0.05 * 1852, rel=2e-3)
    assert circle["floor"] == 0.0  # SFC: the world's floor
    assert circle["ceiling"] == pytest.approx(400 * 0.3048)  # AMSL over a 0 m origin
    # The danger area: two points, an arc (D=-, counter-clockwise about X) bulging east.
    v = np.asarray(danger["vertices"])
    assert v[:, 0].max() > 275 and v[:, 0].min() == pytest.approx(60, abs=0.5)
    assert danger["floor"] <= 200 * 0.3048 and danger["floor"] > 200 * 0.3048 - 0.05
    [rep] = [i for i in scn.places.imports if i.kind == "airspace"]
    assert rep.features == 2 and rep.polygons == 2


def test_combined_scenario_plans_exactly_under_the_danger_area() -> None:
    scn = skyroute.load_scenario(skyroute.scenario_path("sf-combined"))
    kinds = [o["kind"] for o in scn.obstacles]
    assert kinds.count("slab") == 2 and kinds.count("polygon") == 5
    assert scn.threats[0]["masking"] is True
    plan = skyroute.plan(scn)
    assert plan.status == "exact" and all(c["ok"] for c in plan.constraints)
    danger = next(o for o in scn.obstacles if o["kind"] == "slab" and o["floor"] > 0)
    ring = shapely.Polygon(danger["vertices"])
    path = np.asarray(plan.path)
    # The exact check held: no vertex inside a slab (nor within the inflation of one).
    for p in path:
        if ring.contains(shapely.Point(p[:2])):
            assert p[2] < danger["floor"] - 2.0
    text = plan.report()
    assert "sf-airspace.txt (airspace): 2 features -> 2 slabs" in text


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("SFC", (None, "sfc")),
        ("GND", (None, "sfc")),
        ("UNL", (None, "unl")),
        ("FL95", (9500 * 0.3048, "amsl")),
        ("FL 65", (6500 * 0.3048, "amsl")),
        ("2500ft MSL", (2500 * 0.3048, "amsl")),
        ("2500 ft AMSL", (2500 * 0.3048, "amsl")),
        ("500ft AGL", (500 * 0.3048, "agl")),
        ("1000 AGL", (1000.0, "agl")),
        ("300 m", (300.0, None)),
        ("300m AMSL", (300.0, "amsl")),
        (120, (120.0, None)),
        ("high", None),
        ("", None),
    ],
)
def test_altitudes(text: object, want: object) -> None:
    got = parse_altitude(text)
    if want is None:
        assert got is None
    else:
        assert got is not None and got[1] == want[1]  # type: ignore[index]
        assert got[0] == pytest.approx(want[0])  # type: ignore[index]


def _zones(path: Path, props: list[dict], crs: str | None = None) -> Path:
    d = 2e-4
    feats = []
    for k, p in enumerate(props):
        lon, lat = ORIGIN[1] + 4e-4 * (k - 1), ORIGIN[0]
        ring = [[lon - d, lat - d], [lon + d, lat - d], [lon + d, lat + d], [lon - d, lat + d]]
        hole = [[lon - d / 4, lat - d / 4], [lon - d / 4, lat + d / 4], [lon + d / 4, lat + d / 4]]
        feats.append(
            {
                "type": "Feature",
                "properties": p,
                "geometry": {"type": "Polygon", "coordinates": [ring + ring[:1], hole + hole[:1]]},
            }
        )
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return path


def test_gis_airspace_keys_refs_select_and_holes(tmp_path: Path) -> None:
    _zones(
        tmp_path / "zones.geojson",
        [
            {"class": "R", "lower": 420, "upper": "2000ft AMSL"},
            {"class": "D", "lower": "30 m AGL", "upper": 100},
            {"class": "G", "lower": 0, "upper": 10},
        ],
    )
    imp = """
[[world.import]]
file = "zones.geojson"
kind = "airspace"
floor_key = "lower"
ceiling_key = "upper"
ceiling_ref = "agl"
select = { class = ["R", "D"] }
"""
    scn = skyroute.loads_scenario(scenario(imp), base_dir=tmp_path)
    a, b = scn.obstacles
    # 420 m AMSL over a 400 m origin: 20 m, less the earth's curvature at the vertices
    # (a few mm at 20 m from the origin); 2000 ft AMSL: 609.6 - 400.
    assert a["kind"] == "slab" and 19.99 < a["floor"] <= 20.0
    assert a["ceiling"] == pytest.approx(2000 * 0.3048 - 400)
    # A bare number takes the import's reference: the ceiling 100 m AGL (no terrain: z 0).
    assert b["floor"] == 30.0 and b["ceiling"] == 100.0
    assert len(a["holes"]) == 1 and len(a["holes"][0]) == 3  # the hole stays a hole
    [rep] = scn.places.imports
    assert rep.unselected == 1 and rep.polygons == 2
    # In the hole the slab's distance is positive (outside), under it too.
    s = skyroute.loads_scenario(scenario(imp), base_dir=tmp_path)
    hole_c = np.mean(a["holes"][0], axis=0)
    assert s.clearance_at([[hole_c[0], hole_c[1], 50.0]])[0] > 0


def test_airspace_bad_input_is_named(tmp_path: Path) -> None:
    _zones(tmp_path / "z.geojson", [{"floor": "high", "ceiling": 100}])
    imp = '[[world.import]]\nfile = "z.geojson"\nkind = "airspace"\n'
    with pytest.raises(
        skyroute.GeoDataError, match=r"feature 0: floor = 'high' is not an altitude"
    ):
        skyroute.loads_scenario(scenario(imp), base_dir=tmp_path)
    _zones(tmp_path / "z.geojson", [{"floor": 200, "ceiling": 100}])
    with pytest.raises(skyroute.GeoDataError, match=r"ceiling \(z = -300\) is not above its floor"):
        skyroute.loads_scenario(scenario(imp), base_dir=tmp_path)
    with pytest.raises(skyroute.InvalidValueError, match=r"world\.import\[0\]\.floor_ref"):
        skyroute.loads_scenario(scenario(imp + 'floor_ref = "qnh"\n'), base_dir=tmp_path)
    (tmp_path / "bad.txt").write_text("AC R\nAN X\nAL SFC\nAH 100ft\nDP 47:00:00 N\n")
    imp = '[[world.import]]\nfile = "bad.txt"\nkind = "airspace"\n'
    with pytest.raises(skyroute.GeoDataError, match=r"bad\.txt.*line"):
        skyroute.loads_scenario(scenario(imp), base_dir=tmp_path)


def test_slab_shape_validation_names_the_field() -> None:
    base = """
[world]
bounds = [[0, 50], [0, 50], [0, 40]]
[[world.obstacles]]
kind = "slab"
vertices = [[10, 10], [40, 10], [40, 40], [10, 40]]
{extra}
[mission]
start = [1, 1, 1]
goal = [49, 49, 1]
"""
    cases = {
        "floor = 20\nceiling = 10": r"world\.obstacles\[0\]\.ceiling",
        "holes = [[[60, 60], [70, 60], [70, 70]]]": r"world\.obstacles\[0\]\.holes.*not inside",
        "holes = [[[20, 20], [45, 20], [30, 30]]]": r"world\.obstacles\[0\]\.holes.*meets",
        "height = 5": r"world\.obstacles\[0\]\.height",
    }
    for extra, match in cases.items():
        with pytest.raises(skyroute.ScenarioError, match=match):
            skyroute.loads_scenario(base.format(extra=extra))
    with pytest.raises(skyroute.ScenarioError, match=r"world\.obstacles\[0\]\.floor"):
        skyroute.loads_scenario(
            base.format(extra="").replace('kind = "slab"', 'kind = "box"\nfloor = 3')
        )


@pytest.mark.parametrize("planner", ["astar", "theta_star"])
def test_plans_fly_under_a_slab_or_around_it(planner: str) -> None:
    # A wall-to-wall slab from z = 12 up: the route must stay below it.
    text = f"""
[world]
bounds = [[0, 60], [0, 40], [0, 30]]
resolution = 1.0
[[world.obstacles]]
kind = "slab"
vertices = [[20, -5], [40, -5], [40, 45], [20, 45]]
holes = []
floor = 12
ceiling = 40
[mission]
start = [2, 20, 20]
goal = [58, 20, 20]
[planner]
name = "{planner}"
"""
    scn = skyroute.loads_scenario(text)
    plan = skyroute.plan(scn)
    assert plan.status == "exact"
    path = np.asarray(plan.path)
    t = np.linspace(0, 1, 200)[:, None]
    dense = np.vstack([a + t * (b - a) for a, b in zip(path[:-1], path[1:], strict=True)])
    under = dense[(dense[:, 0] > 19) & (dense[:, 0] < 41)]
    assert len(under) and under[:, 2].max() <= 12 - scn.uav["radius"] - scn.uav["margin"] + 1e-6
    assert plan.stats["min_clearance_m"] >= -1e-9  # beyond the inflation
    # The slab round-trips through the resolved dict.
    assert skyroute.Scenario.from_dict(scn.to_dict()).obstacles == scn.obstacles
    assert math.isfinite(plan.length)


def test_inline_slab_with_agl_and_amsl_references() -> None:
    rasterio = pytest.importorskip("rasterio")
    del rasterio
    # Over an inline terrain rising from 0 to 40 m along x, an AGL floor stands on the
    # lowest ground under the footprint and an AGL ceiling on the highest.
    rows = [[4.0 * ix] * 11 for ix in range(11)]
    text = f"""
[geo]
origin = [{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]
[world]
bounds = [[0, 100], [0, 100], [0, 300]]
resolution = 10.0
[world.terrain]
resolution = 10.0
heights = {rows}
[[world.obstacles]]
kind = "slab"
vertices = [[20, 20], [60, 20], [60, 60], [20, 60]]
floor = 30
floor_ref = "agl"
ceiling = "1500ft AMSL"
ceiling_ref = "amsl"
[mission]
start = [5, 5, 10]
goal = [95, 95, 60]
"""
    scn = skyroute.loads_scenario(text)
    [ob] = scn.obstacles
    assert ob["floor"] == pytest.approx(8.0 + 30.0)  # ground 8..24 m under x = 20..60
    assert ob["ceiling"] == pytest.approx(1500 * 0.3048 - ORIGIN[2])
    with pytest.raises(skyroute.InvalidValueError, match=r"world\.obstacles\[0\]\.floor_ref"):
        skyroute.loads_scenario(text.replace('floor_ref = "agl"', 'floor_ref = "qfe"'))


@pytest.mark.parametrize("obstacles", ["3.0", "-2086204024495025275", '"x"'])
def test_obstacles_that_are_no_list_are_the_loaders_typed_error(obstacles):
    # make fuzz (seed 19, inputs 15777 and 297754): the inline-slab pass iterated a number.
    text = f"""
[world]
bounds = [[0, 10], [0, 10], [0, 20]]
obstacles = {obstacles}
[mission]
start = [1, 1, 5]
goal = [9, 9, 5]
"""
    with pytest.raises(skyroute.ScenarioError):
        skyroute.loads_scenario(text, "toml")


def test_a_subnormal_terrain_resolution_is_a_typed_error_not_an_overflow(tmp_path):
    # make fuzz (seed 19, input 244982): 5e-324 made the node count infinite.
    np = pytest.importorskip("numpy")
    np.save(tmp_path / "h.npy", np.zeros((3, 3)))
    text = """
[world]
bounds = [[0, 10], [0, 10], [0, 20]]
[world.terrain]
file = "h.npy"
resolution = 5e-324
[mission]
start = [1, 1, 5]
goal = [9, 9, 5]
"""
    with pytest.raises(skyroute.SkyrouteError, match="world.terrain.resolution"):
        skyroute.loads_scenario(text, "toml", base_dir=tmp_path)
