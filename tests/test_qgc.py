"""skyroute.qgc: a QGroundControl .plan imported as a scenario."""

from __future__ import annotations

import copy
import json
import math

import pytest

import skyroute
from skyroute._compat import tomllib
from skyroute.export import export_plan, read_qgc
from skyroute.export.qgc_plan import read_qgc_doc
from skyroute.geo import enu_to_geodetic
from skyroute.qgc import QgcImportError, import_qgc, import_qgc_text

HOME = [47.397742, 8.545594, 488.0]


def qgc_doc() -> dict:
    """A .plan as QGroundControl writes it: takeoff, three waypoints, land, one exclusion
    polygon and one exclusion circle, an inclusion polygon."""
    wps = enu_to_geodetic([[10, 10, 20], [60, 40, 25], [120, 90, 30]], HOME)
    fence_poly = enu_to_geodetic([[40, 0], [60, 0], [60, 20], [40, 20]], HOME)
    circle = enu_to_geodetic([[80, 80]], HOME)[0]
    inclusion = enu_to_geodetic([[-20, -20], [150, -20], [150, 120], [-20, 120]], HOME)

    def item(seq, cmd, lat, lon, alt):
        return {
            "AMSLAltAboveTerrain": None,
            "Altitude": alt,
            "AltitudeMode": 1,
            "autoContinue": True,
            "command": cmd,
            "doJumpId": seq,
            "frame": 3,
            "params": [0, 0, 0, None, lat, lon, alt],
            "type": "SimpleItem",
        }

    items = [item(1, 22, HOME[0], HOME[1], 15)]
    items += [item(i + 2, 16, lat, lon, alt - HOME[2]) for i, (lat, lon, alt) in enumerate(wps)]
    items.append(item(5, 21, wps[-1][0], wps[-1][1], 0))
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": 15,
            "firmwareType": 12,
            "hoverSpeed": 5,
            "items": items,
            "plannedHomePosition": HOME,
            "vehicleType": 2,
            "version": 2,
        },
        "geoFence": {
            "version": 2,
            "polygons": [
                {"inclusion": False, "version": 1, "polygon": [[a, b] for a, b, _ in fence_poly]},
                {"inclusion": True, "version": 1, "polygon": [[a, b] for a, b, _ in inclusion]},
            ],
            "circles": [
                {
                    "inclusion": False,
                    "version": 1,
                    "circle": {"center": [circle[0], circle[1]], "radius": 12.5},
                }
            ],
        },
        "rallyPoints": {"points": [], "version": 2},
    }


def test_import_maps_home_fence_and_waypoints(tmp_path):
    path = tmp_path / "field.plan"
    path.write_text(json.dumps(qgc_doc()))
    text = import_qgc(path)
    sc = tomllib.loads(text)
    assert sc["name"] == "field"
    assert sc["geo"]["origin"] == HOME
    assert math.dist(sc["mission"]["start"], [10, 10, 20]) < 0.01
    assert math.dist(sc["mission"]["goal"], [120, 90, 30]) < 0.01
    poly, cyl = sc["world"]["obstacles"]
    assert poly["kind"] == "polygon" and "height" not in poly  # the whole altitude range
    for v, w in zip(poly["vertices"], [[40, 0], [60, 0], [60, 20], [40, 20]], strict=True):
        assert math.dist(v, w) < 0.01
    assert (
        cyl["kind"] == "cylinder"
        and cyl["radius"] == 12.5
        and math.dist(cyl["center"], [80, 80]) < 0.01
    )
    # the inclusion fence bounds the world
    (x0, x1), (y0, y1), (z0, z1) = sc["world"]["bounds"]
    assert x0 <= -20 and x1 >= 150 and y0 <= -20 and y1 >= 120 and z0 == 0 and z1 >= 30
    assert sc["uav"]["v_max"] == 5.0
    assert "geoFence.circles[0]" in text  # comments tell where each obstacle came from


def test_imported_scenario_loads_and_plans():
    scn = skyroute.loads_scenario(import_qgc_text(json.dumps(qgc_doc())))
    assert scn.dim == 3 and len(scn.obstacles) == 2
    assert scn.geo_origin == tuple(HOME)


def test_export_then_import_round_trip():
    plan = {
        "status": "exact",
        "planner": "astar",
        "path": [[0, 0, 5], [50, 30, 12], [100, 80, 12]],
        "source": ["astar"] * 3,
        "scenario": {
            "dim": 3,
            "start": [0, 0, 5],
            "goal": [100, 80, 12],
            "geo_origin": HOME,
            "bounds": [[-10, 110], [-10, 90], [0, 40]],
            "obstacles": [
                {"kind": "cylinder", "center": [50, 60, 0], "radius": 6, "height": 40},
                {"kind": "polygon", "vertices": [[10, 40], [30, 40], [20, 55]]},
            ],
        },
    }
    sc = tomllib.loads(import_qgc_text(export_plan(plan, "qgc")))
    assert math.dist(sc["mission"]["start"], [0, 0, 5]) < 0.01
    assert math.dist(sc["mission"]["goal"], [100, 80, 12]) < 0.01
    kinds = sorted(o["kind"] for o in sc["world"]["obstacles"])
    assert kinds == ["cylinder", "polygon"]


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda d: d["mission"].pop("plannedHomePosition"), r"plannedHomePosition: missing"),
        (
            lambda d: d["mission"].__setitem__("plannedHomePosition", [47.0, 8.0]),
            r"plannedHomePosition.*lat, lon, alt",
        ),
        (lambda d: d["mission"].__setitem__("plannedHomePosition", [147.0, 8.0, 0]), r"latitude"),
        (
            lambda d: d["mission"].__setitem__("plannedHomePosition", ["x", 8.0, 0]),
            r"finite number",
        ),
        (lambda d: d.__setitem__("fileType", "Mission"), r"fileType"),
        (lambda d: d.pop("mission"), r"mission"),
        (lambda d: d["mission"].__setitem__("items", d["mission"]["items"][:2]), r"at least 2"),
        (lambda d: d["mission"]["items"][1].__setitem__("params", [0, 0]), r"items\[1\]\.params"),
        (lambda d: d["geoFence"]["circles"][0]["circle"].__setitem__("radius", -3), r"radius.*> 0"),
        (lambda d: d["geoFence"]["polygons"][0].__setitem__("polygon", [[47, 8]]), r"3"),
    ],
)
def test_malformed_plans_are_rejected_naming_the_field(mutate, match):
    doc = copy.deepcopy(qgc_doc())
    mutate(doc)
    with pytest.raises(QgcImportError, match=match):
        import_qgc_text(json.dumps(doc))


def test_not_json_and_missing_file(tmp_path):
    with pytest.raises(QgcImportError, match="not valid JSON"):
        import_qgc_text("{ nope")
    with pytest.raises(QgcImportError, match="cannot read"):
        import_qgc(tmp_path / "absent.plan")
    with pytest.raises(ValueError):  # QgcImportError is a ValueError (ScenarioError)
        import_qgc_text("[]")


@pytest.mark.parametrize(
    "frame, alt, z",
    [(3, 25.0, 25.0), (6, 25.0, 25.0), (10, 25.0, 25.0), (0, 513.0, 25.0), (5, 513.0, 25.0)],
)
def test_one_reader_reads_altitude_frames_alike(frame, alt, z):
    """read_qgc (the export reader) and the scenario import read a waypoint's altitude by
    its frame the same way: they are one reader, read_qgc_doc."""
    doc = qgc_doc()
    wp = doc["mission"]["items"][-2]  # the last NAV_WAYPOINT, at (120, 90)
    wp["frame"], wp["params"][6] = frame, alt
    back = read_qgc(json.dumps(doc))
    assert math.dist(back["path"][-1], [120, 90, z]) < 0.01
    sc = tomllib.loads(import_qgc_text(json.dumps(doc)))
    assert math.dist(sc["mission"]["goal"], [120, 90, z]) < 0.01
    assert back["path"] == read_qgc_doc(doc)["path"]


def test_one_reader_rejects_a_local_frame_naming_the_item():
    doc = qgc_doc()
    doc["mission"]["items"][1]["frame"] = 1  # MAV_FRAME_LOCAL_NED: not a global position
    for read in (read_qgc, import_qgc_text):
        with pytest.raises(QgcImportError, match=r"items\[1\]\.frame = 1: not a global frame"):
            read(json.dumps(doc))


def test_one_reader_reads_the_fences_for_both():
    doc = qgc_doc()
    back = read_qgc(json.dumps(doc))
    assert [(f["kind"], f["inclusion"]) for f in back["fences"]] == [
        ("polygon", False),
        ("polygon", True),
        ("circle", False),
    ]
    (inc, center, r), *_ = back["fence_circles"]
    assert not inc and math.dist(center, [80, 80]) < 0.01 and r == 12.5
    assert back["takeoff_alt"] == 15 and back["cruise_speed"] == 15
    del doc["geoFence"]["circles"][0]["inclusion"]  # a version-1 fence: inclusion
    assert read_qgc(json.dumps(doc))["fence_circles"][0][0] is True
