"""skyroute.export: QGC .plan, QGC WPL 110, GeoJSON and KML, each read back to local."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import skyroute
from skyroute.export import (
    FORMATS,
    ExportError,
    export_plan,
    mission_waypoints,
    parse_export,
    read_qgc,
    read_wpl,
    simplify_path,
    waypoints,
)

ORIGIN = [47.397742, 8.545594, 488.0]
TOL_M = 0.01  # the bound: 1 cm


def plan_3d() -> dict:
    """A hand-written plan dict in the shape of Plan.to_dict() (plan JSON + resolved scenario),
    with a long leg (2 km) so that Earth's curvature matters."""
    path = [
        [0, 0, 0],
        [0.5, 0.5, 2.0],
        [10, 0, 10],
        [20, 0, 10],
        [30, 0, 10],
        [45.25, 12.5, 14],
        [300, 800, 40],
        [2000, 900.5, 60],
        [2010, 910, 5],
    ]
    return {
        "status": "exact",
        "planner": "hybrid",
        "dim": 3,
        "path": path,
        "source": ["apf", "apf", "astar", "astar", "astar", "smooth", "apf", "apf", "approach"],
        "length": 2400.0,
        "cost": {"threat": 0.8, "fuel": 103.1, "total": 51.95, "objective": 0.0192},
        "constraints": [{"name": "max_length", "limit": 2500.0, "value": 2400.0, "ok": True}],
        "stats": {"steps": 190, "expansions": 12, "escapes": 0, "replans": 0, "time_s": 0.0004},
        "events": [{"step": 120, "kind": "local_minimum", "criterion": "C1"}],
        "scenario": {
            "name": "hand-3d",
            "dim": 3,
            "bounds": [[-50, 2100], [-50, 1000], [0, 100]],
            "start": [0, 0, 0],
            "goal": [2010, 910, 5],
            "uav": {"radius": 0.5, "margin": 0.5, "v_min": 0.0, "v_max": 8.0, "a_max": 3.0},
            "obstacles": [
                {"kind": "hemisphere", "center": [20, 25, 0], "radius": 8},
                {"kind": "cylinder", "center": [40, 12, 0], "radius": 4, "height": 30},
                {"kind": "box", "min": [30, 40, 0], "max": [36, 50, 25]},
                {"kind": "polygon", "vertices": [[5, 40], [10, 52], [15, 40]], "height": 60},
            ],
            "threats": [{"kind": "radar", "center": [45, 45, 0], "radius": 15, "intensity": 1.0}],
            "geo_origin": ORIGIN,
        },
    }


def plan_2d() -> dict:
    p = plan_3d()
    p["dim"] = 2
    p["path"] = [[x, y] for x, y, _ in p["path"]]
    sc = p["scenario"]
    sc.update(dim=2, bounds=sc["bounds"][:2], start=[0, 0], goal=[2010, 910])
    sc["obstacles"] = [
        {"kind": "circle", "center": [20, 25], "radius": 8},
        {"kind": "polygon", "vertices": [[5, 40], [15, 40], [10, 52]]},
    ]
    sc["threats"] = [{"kind": "sam", "center": [45, 45], "radius": 15, "intensity": 2.0}]
    return p


def max_err(a, b) -> float:
    assert len(a) == len(b), (len(a), len(b))
    return max(math.dist(p, q) for p, q in zip(a, b, strict=True))


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("simplify", [True, False])
def test_round_trip_3d_within_a_centimetre(fmt, simplify):
    plan = plan_3d()
    text = export_plan(plan, fmt, simplify=simplify)
    back = parse_export(text, fmt)
    expect = waypoints(plan, simplify=simplify)
    if not simplify:
        assert expect == [[float(c) for c in p] for p in plan["path"]]
    if fmt in ("qgc", "wpl"):
        # the start is on the ground (z = 0): the takeoff item stands there instead
        assert math.dist(back["takeoff"], expect[0][:2]) < TOL_M
        expect = expect[1:]
        assert mission_waypoints(plan, simplify=simplify) == expect
    assert max_err(back["path"], expect) < TOL_M


@pytest.mark.parametrize("fmt", ["qgc", "wpl"])
def test_mission_keeps_the_start_when_asked_or_when_airborne(fmt):
    plan = plan_3d()
    back = parse_export(export_plan(plan, fmt, skip_ground_start=False), fmt)
    assert max_err(back["path"], waypoints(plan)) < TOL_M
    plan["path"][0] = [0, 0, 12.0]  # an airborne start, above the takeoff altitude
    back = parse_export(export_plan(plan, fmt), fmt)
    assert max_err(back["path"], waypoints(plan)) < TOL_M


@pytest.mark.parametrize("fmt", FORMATS)
def test_round_trip_2d_flies_at_altitude(fmt):
    plan = plan_2d()
    back = parse_export(export_plan(plan, fmt, altitude_m=25.0), fmt)["path"]
    expect = waypoints(plan, altitude_m=25.0)
    assert max_err([p[:2] for p in back], [p[:2] for p in expect]) < TOL_M
    assert all(abs(p[2] - 25.0) < TOL_M for p in back)


def test_simplify_keeps_only_vertices_of_the_plan():
    path = plan_3d()["path"]
    kept = simplify_path(path)
    assert kept == [0, 1, 2, 4, 5, 6, 7, 8]  # [20, 0, 10] is on the segment 10 -> 30
    assert simplify_path([[0, 0], [1, 1]]) == [0, 1]
    assert simplify_path([[0, 0], [1, 0], [0, 0]]) == [0, 1, 2]  # a reversal is kept


def test_qgc_plan_structure():
    plan = plan_3d()
    plan["scenario"]["constraints"] = {"h_max": 28.0}
    doc = json.loads(export_plan(plan, "qgc"))
    assert doc["fileType"] == "Plan" and doc["version"] == 1 and doc["groundStation"]
    m = doc["mission"]
    assert m["plannedHomePosition"] == ORIGIN
    assert m["firmwareType"] == 12 and m["vehicleType"] == 2
    assert m["cruiseSpeed"] == 8.0 and m["hoverSpeed"] == 8.0
    cmds = [it["command"] for it in m["items"]]
    n = len(mission_waypoints(plan))
    assert n == len(waypoints(plan)) - 1
    assert cmds == [22] + [16] * n + [21]
    assert [it["doJumpId"] for it in m["items"]] == list(range(1, n + 3))
    for it in m["items"]:
        assert it["type"] == "SimpleItem" and it["frame"] == 3 and len(it["params"]) == 7
        assert it["autoContinue"] is True
        assert it["Altitude"] == it["params"][6]
    assert m["items"][0]["params"][6] >= 2.5
    fence = doc["geoFence"]
    assert fence["version"] == 2
    # Only the shapes that reach h_max = 28 are fences (the plan flies over the others):
    # the cylinder (to 30 m) a circle, the polygon (to 60 m) a polygon; all exclusion.
    assert len(fence["circles"]) == 1 and len(fence["polygons"]) == 1
    assert not any(f["inclusion"] for f in fence["circles"] + fence["polygons"])
    assert fence["circles"][0]["circle"]["radius"] == 4
    assert doc["rallyPoints"]["version"] == 2 and len(doc["rallyPoints"]["points"]) == 2


def test_qgc_ardupilot_rtl_and_bounds_fence():
    plan = plan_3d()
    plan["scenario"]["constraints"] = {"h_max": 8.0}  # every obstacle reaches it
    doc = json.loads(
        export_plan(
            plan, "qgc", firmware="ardupilot", end="rtl", bounds_fence=True, takeoff_alt_m=15
        )
    )
    m = doc["mission"]
    assert m["firmwareType"] == 3
    assert m["items"][-1]["command"] == 20 and m["items"][0]["params"][6] == 15
    assert [f["inclusion"] for f in doc["geoFence"]["polygons"]] == [False, False, True]


def test_qgc_fence_round_trip():
    plan = plan_3d()
    plan["scenario"]["constraints"] = {"h_max": 8.0}  # every obstacle reaches it: all fences
    back = read_qgc(export_plan(plan, "qgc"))
    (inc, c, r), (_, c2, r2) = back["fence_circles"]
    assert not inc and math.dist(c, [20, 25]) < TOL_M and r == 8
    assert math.dist(c2, [40, 12]) < TOL_M and r2 == 4
    (_, box), (_, poly) = back["fence_polygons"]
    assert max_err(box, [[30, 40], [36, 40], [36, 50], [30, 50]]) < TOL_M
    # written counter-clockwise: the input's clockwise ring comes back reversed
    assert max_err(poly, [[15, 40], [10, 52], [5, 40]]) < TOL_M
    assert max_err(back["rally"], [[0, 0, 0], [2010, 910, 5]]) < TOL_M


def test_wpl_text_format():
    text = export_plan(plan_3d(), "wpl")
    lines = text.splitlines()
    assert lines[0] == "QGC WPL 110"
    rows = [ln.split("\t") for ln in lines[1:]]
    assert all(len(r) == 12 for r in rows)
    assert rows[0][:4] == ["0", "1", "0", "16"]  # home: current, absolute frame
    assert [float(c) for c in rows[0][8:11]] == ORIGIN
    assert [int(r[0]) for r in rows] == list(range(len(rows)))
    assert [int(r[3]) for r in rows[1:]] == [22] + [16] * len(mission_waypoints(plan_3d())) + [21]
    assert all(r[2] == "3" for r in rows[1:]) and all(r[11] == "1" for r in rows)


def test_geojson_is_rfc7946():
    plan = plan_3d()
    doc = json.loads(export_plan(plan, "geojson"))
    assert doc["type"] == "FeatureCollection"
    roles = [f["properties"]["role"] for f in doc["features"]]
    assert roles[:3] == ["path", "start", "goal"]
    assert roles.count("obstacle") == 4 and roles.count("threat") == 1
    line = doc["features"][0]
    assert line["geometry"]["type"] == "LineString"
    lon, lat, alt = line["geometry"]["coordinates"][0]  # lon first, then lat, altitude
    assert (
        abs(lon - ORIGIN[1]) < 1e-9 and abs(lat - ORIGIN[0]) < 1e-9 and abs(alt - ORIGIN[2]) < 1e-3
    )
    props = line["properties"]
    assert props["status"] == "exact" and props["length"] == 2400.0
    assert props["cost"]["total"] == 51.95 and props["constraints"][0]["ok"] is True
    for f in doc["features"][3:]:
        ring = f["geometry"]["coordinates"][0]
        assert f["geometry"]["type"] == "Polygon" and ring[0] == ring[-1] and len(ring) >= 4
        area = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, ring[1:], strict=False))
        assert area > 0  # exterior rings counter-clockwise (RFC 7946, 3.1.6)


def test_geojson_shapes_round_trip():
    back = parse_export(export_plan(plan_3d(), "geojson"), "geojson")
    assert (
        math.dist(back["start"], [0, 0, 0]) < TOL_M
        and math.dist(back["goal"], [2010, 910, 5]) < TOL_M
    )
    hemi = back["obstacles"][0]["ring"]
    assert len(hemi) == 64 and all(abs(math.dist(v, [20, 25]) - 8) < TOL_M for v in hemi)
    assert max_err(back["obstacles"][2]["ring"], [[30, 40], [36, 40], [36, 50], [30, 50]]) < TOL_M
    radar = back["threats"][0]
    assert radar["properties"]["kind"] == "radar"
    assert all(abs(math.dist(v, [45, 45]) - 15) < TOL_M for v in radar["ring"])


def test_kml_parses_and_round_trips_shapes():
    text = export_plan(plan_3d(), "kml")
    root = ET.fromstring(text)  # well-formed XML
    assert root.tag == "{http://www.opengis.net/kml/2.2}kml"
    assert "<altitudeMode>absolute</altitudeMode>" in text
    back = parse_export(text, "kml")
    assert math.dist(back["goal"], [2010, 910, 5]) < TOL_M
    assert len(back["polygons"]) == 5
    assert max_err(back["polygons"][3]["ring"], [[15, 40], [10, 52], [5, 40]]) < TOL_M


def test_no_origin_is_an_error_naming_geo_origin():
    plan = plan_3d()
    plan["scenario"]["geo_origin"] = None
    for fmt in FORMATS:
        with pytest.raises(ExportError, match=r"geo\.origin.*origin"):
            export_plan(plan, fmt)
    # an explicit origin stands in for it
    back = parse_export(export_plan(plan, "qgc", origin=ORIGIN), "qgc")
    assert max_err(back["path"], mission_waypoints(plan, origin=ORIGIN)) < TOL_M


def test_bad_options():
    with pytest.raises(ExportError, match="format"):
        export_plan(plan_3d(), "gpx")
    with pytest.raises(ExportError, match="firmware"):
        export_plan(plan_3d(), "qgc", firmware="betaflight")
    with pytest.raises(ExportError, match="end"):
        export_plan(plan_3d(), "wpl", end="crash")
    empty = plan_3d()
    empty["path"] = []
    with pytest.raises(ExportError, match="path"):
        export_plan(empty, "kml")


def test_export_of_a_real_plan():
    scn = skyroute.loads_scenario(
        """
name = "geo-demo"
[world]
bounds = [[0, 60], [0, 60], [0, 30]]
[[world.obstacles]]
kind = "cylinder"
center = [30, 30]
radius = 8
height = 25
[mission]
start = [5, 5, 2]
goal = [55, 52, 10]
[geo]
origin = [47.397742, 8.545594, 488.0]
"""
    )
    plan = skyroute.plan(scn).to_dict()
    if not plan["path"]:
        pytest.skip(f"the planner gave no path ({plan['status']})")
    for fmt in FORMATS:
        back = parse_export(export_plan(plan, fmt, simplify=False, skip_ground_start=False), fmt)
        # An export flies the plan's waypoints (what the constraints were checked on).
        assert max_err(back["path"], plan["waypoints"]) < TOL_M
    # The grid path's staircase is flown as a few legs, each within 0.5 m of the path.
    assert 2 <= len(plan["waypoints"]) < len(plan["path"]) // 4
    path = np.asarray(plan["path"])
    for w in plan["waypoints"]:
        assert np.min(np.linalg.norm(path - np.asarray(w), axis=1)) < 1e-9


def test_wpl_reads_altitude_by_frame():
    """The WPL reader reads a row's altitude by its frame (skyroute.export.mission), as the
    QGC reader does: an absolute row (frame 0) lands where its relative twin does."""
    text = export_plan(plan_3d(), "wpl")
    lines = text.splitlines()
    row = lines[3].split("\t")  # the second NAV_WAYPOINT
    assert row[2] == "3" and row[3] == "16"
    row[2], row[10] = "0", f"{float(row[10]) + ORIGIN[2]:.4f}"
    absolute = "\n".join(lines[:3] + ["\t".join(row)] + lines[4:]) + "\n"
    assert max_err(read_wpl(absolute)["path"], read_wpl(text)["path"]) < 1e-6
    row[2] = "1"  # a local frame
    with pytest.raises(ExportError, match="not a global frame"):
        read_wpl("\n".join(lines[:3] + ["\t".join(row)] + lines[4:]) + "\n")


# ---------------------------------------------------------------------------------------
# What a flight controller accepts (issue #10, section 4)

shapely = pytest.importorskip("shapely")


def px4_feasibility(doc: dict) -> list[str]:
    """The problems PX4's mission feasibility checks (and ArduPilot's mission rules)
    would report for a QGC ``.plan``: a NAV item inside an exclusion fence or outside an
    inclusion fence, the takeoff not first, a takeoff or waypoint at or below home in the
    relative frame, a speed change to a speed <= 0, a waypoint acceptance radius <= 0
    (the default radius, not the planned one), a landing not last."""
    home = doc["mission"]["plannedHomePosition"]
    back = read_qgc(json.dumps(doc))
    items = doc["mission"]["items"]
    out = []
    nav = [it for it in items if it["command"] in (16, 21, 22)]
    pts = [np.array(p[:2]) for p in back["path"]]
    if back["takeoff"] is not None:
        pts.append(np.array(back["takeoff"]))
    pts.append(np.zeros(2))  # home
    for inc, ring in back["fence_polygons"]:
        poly = shapely.Polygon(ring)
        for p in pts:
            inside = poly.contains(shapely.Point(p))
            if not inc and inside:
                out.append(f"item at {p} inside an exclusion polygon")
            if inc and not poly.buffer(-1.0).contains(shapely.Point(p)):
                out.append(f"item at {p} not 1 m inside the inclusion fence")
    for inc, c, r in back["fence_circles"]:
        for p in pts:
            if not inc and math.dist(p, c) < r:
                out.append(f"item at {p} inside an exclusion circle")
    if items[0]["command"] != 22:
        out.append("the first item is not a takeoff")
    for it in items:
        if it["command"] == 178 and not it["params"][1] > 0:
            out.append(f"DO_CHANGE_SPEED to {it['params'][1]}")
        if it["command"] == 16 and not it["params"][1] > 0:
            out.append("a waypoint without an acceptance radius")
        if it["command"] in (16, 22) and it["frame"] == 3 and not it["params"][6] > 0:
            out.append(f"item {it['doJumpId']} at or below home")
    if any(it["command"] == 21 for it in nav[:-1]):
        out.append("a landing before the end")
    assert home
    return out


def mission_3d_plan() -> dict:
    scn = skyroute.load_scenario(skyroute.scenario_path("mission-3d"))
    plan = skyroute.plan(scn).to_dict()
    assert plan["status"] == "exact"
    return plan


def test_fences_leave_out_what_the_plan_flies_over() -> None:
    # mission-3d flies over hemispheres: as exclusion circles they would hold waypoints
    # and PX4 would reject the mission. Only the polygon (60 m = h_max) is a fence.
    from skyroute.export.fences import fence_selection

    plan = mission_3d_plan()
    sel = fence_selection(plan)
    obs = plan["scenario"]["obstacles"]
    assert [obs[i]["kind"] for i in sel.fenced] == ["polygon"]
    assert len(sel.left_out) == len(obs) - 1
    assert all("below h_max = 60" in why for _, why in sel.left_out)
    doc = json.loads(export_plan(plan, "qgc", origin=ORIGIN, bounds_fence=True))
    assert px4_feasibility(doc) == []
    # The old rule (every obstacle a fence) puts waypoints inside exclusion circles.
    hemis = [o for o in obs if o["kind"] == "hemisphere"]
    wps = np.asarray(mission_waypoints(plan, origin=ORIGIN))
    assert any(math.dist(w[:2], o["center"][:2]) < o["radius"] for w in wps for o in hemis), (
        "the scenario no longer flies over a hemisphere: pick another"
    )


def test_slabs_are_fences_only_when_they_cover_the_band() -> None:
    from skyroute.export.fences import fence_selection

    sc = {
        "dim": 3,
        "bounds": [[0, 100], [0, 100], [0, 50]],
        "constraints": {"h_max": 40.0},
        "obstacles": [
            {"kind": "slab", "vertices": [[0, 0], [9, 0], [9, 9]], "floor": 0, "ceiling": 45},
            {"kind": "slab", "vertices": [[0, 0], [9, 0], [9, 9]], "floor": 12, "ceiling": 90},
            {"kind": "circle", "center": [50, 50], "radius": 3},
        ],
    }
    sel = fence_selection({"scenario": sc})
    assert sel.fenced == [0, 2] and sel.left_out[0][0] == 1 and "flown under" in sel.left_out[0][1]
    assert sel.lines() == [f"not a geofence: obstacles[1]: {sel.left_out[0][1]}"]


def test_bounds_fence_holds_home_takeoff_and_landing_with_a_margin() -> None:
    plan = plan_3d()  # starts at (0, 0): home and takeoff on the bounds' corner region
    plan["scenario"]["bounds"] = [[0, 2100], [0, 1000], [0, 100]]
    doc = json.loads(export_plan(plan, "qgc", bounds_fence=True, fence_margin_m=5.0))
    [(inc, ring)] = [f for f in read_qgc(json.dumps(doc))["fence_polygons"] if f[0]]
    fence = shapely.Polygon(ring)
    for p in ([0, 0], [2010, 910]):
        assert fence.buffer(-4.99).contains(shapely.Point(p))
    # Never inset: the world's bounds stay inside the fence.
    assert fence.buffer(0.01).contains(shapely.box(0, 0, 2100, 1000))


def test_speed_items_and_acceptance_radius() -> None:
    plan = mission_3d_plan()
    doc = json.loads(export_plan(plan, "qgc", origin=ORIGIN))
    items = doc["mission"]["items"]
    speeds = [it["params"][1] for it in items if it["command"] == 178]
    v_max = plan["scenario"]["uav"]["v_max"]
    assert speeds and all(0 < v <= v_max + 1e-9 for v in speeds)
    # A speed change stands before a waypoint, and only when the speed changes.
    for a, b in zip(items, items[1:], strict=False):
        if a["command"] == 178:
            assert b["command"] == 16
    assert all(abs(a - b) > 0.05 for a, b in zip(speeds, speeds[1:], strict=False))
    # The acceptance radius: half the clearance beyond the body, positive.
    from skyroute.export.mission import acceptance_radius

    r = acceptance_radius(plan)
    clear = plan["stats"]["min_clearance_m"] + plan["scenario"]["uav"]["margin"]
    assert r == pytest.approx(min(max(0.5 * clear, 0.1), 2.0))
    assert {it["params"][1] for it in items if it["command"] == 16} == {r}
    # DO items carry no position: MAV_FRAME_MISSION, as QGroundControl writes them.
    assert {it["frame"] for it in items if it["command"] == 178} == {2}


def test_wpl_loads_in_pymavlink_with_valid_commands_and_frames(tmp_path) -> None:
    mavwp = pytest.importorskip("pymavlink.mavwp")
    from pymavlink.dialects.v20 import common as mavlink

    plan = mission_3d_plan()
    for frame, want in (("relative", 3), ("amsl", 0)):
        path = tmp_path / f"m-{frame}.waypoints"
        path.write_text(export_plan(plan, "wpl", origin=ORIGIN, altitude_frame=frame))
        loader = mavwp.MAVWPLoader()
        n = loader.load(str(path))
        wps = [loader.wp(i) for i in range(n)]
        assert n == len(path.read_text().splitlines()) - 1
        for w in wps:
            assert w.command in mavlink.enums["MAV_CMD"] and w.frame in mavlink.enums["MAV_FRAME"]
        assert {w.frame for w in wps[1:] if w.command == 16} == {want}
        cmds = [w.command for w in wps]
        assert mavlink.MAV_CMD_DO_CHANGE_SPEED in cmds and cmds[1] == mavlink.MAV_CMD_NAV_TAKEOFF
        assert cmds[-1] == mavlink.MAV_CMD_NAV_LAND
    # Both frames put the waypoints at the same place.
    rel = read_wpl(export_plan(plan, "wpl", origin=ORIGIN))["path"]
    amsl = read_wpl(export_plan(plan, "wpl", origin=ORIGIN, altitude_frame="amsl"))["path"]
    assert max_err(rel, amsl) < 1e-3


def test_terrain_frame_gives_heights_above_the_dem() -> None:
    pytest.importorskip("rasterio")
    scn = skyroute.load_scenario(skyroute.scenario_path("sf-terrain"))
    plan = skyroute.plan(scn).to_dict()
    from skyroute.export.mission import terrain_of_scenario

    ground = terrain_of_scenario(str(skyroute.scenario_path("sf-terrain")))
    doc = json.loads(export_plan(plan, "qgc", altitude_frame="terrain", terrain=ground))
    wps = [it for it in doc["mission"]["items"] if it["command"] == 16]
    assert {it["frame"] for it in wps} == {10} and {it["AltitudeMode"] for it in wps} == {4}
    assert doc["mission"]["globalPlanAltitudeMode"] == 4
    local = mission_waypoints(plan)
    agl = [w[2] - float(ground([w[:2]])[0]) for w in local]
    assert [it["params"][6] for it in wps] == pytest.approx(agl, abs=1e-6)
    assert min(agl) >= 10.0 - 1e-6 and max(agl) <= 120.0 + 1e-6  # the scenario's AGL band
    with pytest.raises(ExportError, match="terrain"):
        export_plan(plan, "qgc", altitude_frame="terrain")


def test_incomplete_plans_are_refused_unless_allowed(tmp_path, capsys) -> None:
    from skyroute.cli import main
    from skyroute.export.mission import IncompletePlanError

    plan = plan_3d()
    plan["status"] = "local_minimum"
    with pytest.raises(IncompletePlanError, match="local_minimum") as e:
        export_plan(plan, "qgc")
    assert e.value.status == "local_minimum"
    # Allowed: the mission ends with a return to launch (or a hold), never a landing.
    for end, last in (("land", 20), ("rtl", 20), ("hold", 17)):
        for fmt in ("qgc", "wpl"):
            text = export_plan(plan, fmt, allow_incomplete=True, end=end)
            cmds = parse_export(text, fmt)["items"]
            assert cmds[-1] == last and 21 not in cmds
    src = tmp_path / "p.json"
    src.write_text(json.dumps(plan))
    assert main(["export", str(src), "-f", "qgc", "-o", str(tmp_path / "a.plan")]) == 2
    assert "local_minimum" in capsys.readouterr().err and not (tmp_path / "a.plan").exists()
    rc = main(
        ["export", str(src), "-f", "qgc", "--allow-incomplete", "-o", str(tmp_path / "b.plan")]
    )
    assert rc == 0 and "warning" in capsys.readouterr().err
    assert json.loads((tmp_path / "b.plan").read_text())["mission"]["items"][-1]["command"] == 20


def test_kml_path_and_shapes_share_one_altitude_mode() -> None:
    text = export_plan(plan_3d(), "kml")
    root = ET.fromstring(text)
    modes = {el.text for el in root.iter("{http://www.opengis.net/kml/2.2}altitudeMode")}
    assert modes == {"absolute"}
    # A shape at its top: the box's 25 m above the origin's 488 m (at its corner's
    # distance from the origin, within the earth's curvature there: well under 1 cm).
    box = next(
        pm
        for pm in root.iter("{http://www.opengis.net/kml/2.2}Placemark")
        if "(box)" in (pm.findtext("{http://www.opengis.net/kml/2.2}name") or "")
    )
    coords = box.find(".//{http://www.opengis.net/kml/2.2}coordinates").text.split()
    assert all(abs(float(c.split(",")[2]) - (488.0 + 25.0)) < 0.01 for c in coords)


def test_each_format_writes_its_own_vertical_datum() -> None:
    from skyroute.export.datum import to_datum

    # The origin's altitude is ellipsoidal, the geoid 32 m below the ellipsoid: QGC, WPL
    # and KML write AMSL (32 m higher), GeoJSON the ellipsoid heights as they are.
    plan = plan_3d()
    plan["scenario"].update(geo_datum="ellipsoid", geo_geoid_height_m=-32.0)
    assert to_datum(plan, tuple(ORIGIN), "amsl") == (32.0, "[geo] geoid_height_m")
    doc = json.loads(export_plan(plan, "qgc"))
    assert doc["mission"]["plannedHomePosition"][2] == pytest.approx(ORIGIN[2] + 32.0)
    wpl = export_plan(plan, "wpl")
    assert float(wpl.splitlines()[1].split("\t")[10]) == pytest.approx(ORIGIN[2] + 32.0)
    amsl = json.loads(export_plan(plan, "qgc", altitude_frame="amsl"))
    wp = next(it for it in amsl["mission"]["items"] if it["command"] == 16)
    rel = next(it for it in doc["mission"]["items"] if it["command"] == 16)
    assert wp["params"][6] == pytest.approx(rel["params"][6] + ORIGIN[2] + 32.0, abs=1e-3)
    kml = export_plan(plan, "kml")
    gj = json.loads(export_plan(plan, "geojson"))
    z0 = gj["features"][0]["geometry"]["coordinates"][0][2]
    assert z0 == pytest.approx(ORIGIN[2], abs=1e-3)  # ellipsoidal, as given
    assert f"{ORIGIN[2] + 32.0:.4f}" in kml  # the path's first vertex, AMSL
    # Every format still reads back to the local plan. A mission file's reader puts its
    # local frame at the AMSL home, 32 m above the ellipsoidal origin: a tangent plane 32 m
    # higher scales distances by 32 / 6.4e6, 1 cm over the plan's 2 km leg.
    for fmt in FORMATS:
        text = export_plan(plan, fmt, simplify=False, skip_ground_start=False)
        tol = 0.02 if fmt in ("qgc", "wpl") else TOL_M
        assert max_err(parse_export(text, fmt)["path"], plan["path"]) < tol, fmt
    # The default datum is AMSL: GeoJSON then adds N (here -32 m) to be ellipsoidal.
    plan["scenario"]["geo_datum"] = None
    gj = json.loads(export_plan(plan, "geojson"))
    assert gj["features"][0]["geometry"]["coordinates"][0][2] == pytest.approx(ORIGIN[2] - 32.0)
    assert gj["skyroute"]["geoid"] == "[geo] geoid_height_m"


def test_geo_datum_is_read_checked_and_kept() -> None:
    text = """
[geo]
origin = [37.8, -122.4, 10.0]
datum = "ellipsoid"
geoid_height_m = -32.2
[world]
bounds = [[0, 50], [0, 50], [0, 20]]
[mission]
start = [1, 1, 5]
goal = [49, 49, 5]
"""
    scn = skyroute.loads_scenario(text)
    d = scn.to_dict()
    assert d["geo_datum"] == "ellipsoid" and d["geo_geoid_height_m"] == -32.2
    assert skyroute.Scenario.from_dict(d).to_dict() == d
    with pytest.raises(skyroute.InvalidValueError, match=r"geo\.datum"):
        skyroute.loads_scenario(text.replace('"ellipsoid"', '"wgs72"'))
