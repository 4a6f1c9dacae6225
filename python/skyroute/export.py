"""Plan exports that ground stations and GIS tools load unchanged, and their readers.

``export_plan(plan_dict, fmt, **opts)`` turns a plan dict (the plan JSON with the resolved
scenario under ``"scenario"``, as ``Plan.to_dict()`` gives it) into one of:

- ``"qgc"``: a QGroundControl ``.plan`` file (JSON): a takeoff, one ``NAV_WAYPOINT`` per
  waypoint in frame 3 (altitude relative to home), a land or RTL; the no-fly obstacles as
  exclusion geofence polygons and circles; rally points at the start and the goal.
  Loads into QGroundControl for PX4 (``firmware="px4"``, the default) or ArduPilot.
- ``"wpl"``: the MAVLink ``QGC WPL 110`` text that Mission Planner and ArduPilot read
  (item 0 is home, in absolute altitude; the rest relative to home).
- ``"geojson"``: an RFC 7946 FeatureCollection: the path as a LineString with altitude,
  start and goal Points, obstacles and threats as Polygons, the metrics in properties.
- ``"kml"``: KML 2.2 with absolute altitudes.

The local frame is ENU at the scenario's ``geo.origin`` (see :mod:`skyroute.geo`); a plan
without one needs ``origin=[lat, lon, alt]``. Coordinates are written with enough digits
that reading a file back (:func:`parse_export`) returns every waypoint to well under a
centimetre of its local position.

>>> plan = {"status": "exact", "planner": "astar", "path": [[0, 0, 5], [10, 0, 5], [20, 5, 8]],
...         "source": ["astar"] * 3, "length": 21.4,
...         "scenario": {"dim": 3, "geo": {"origin": [47.397742, 8.545594, 488.0]}}}
>>> back = parse_export(export_plan(plan, "wpl"), "wpl")
>>> max(abs(a - b) for p, q in zip(back["path"], plan["path"]) for a, b in zip(p, q)) < 0.01
True
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any
from xml.sax.saxutils import escape

from skyroute.geo import GeoError, enu_to_geodetic, geodetic_to_enu, origin_of, parse_origin

__all__ = [
    "FORMATS",
    "ExportError",
    "MAV_CMD_NAV_LAND",
    "MAV_CMD_NAV_RETURN_TO_LAUNCH",
    "MAV_CMD_NAV_TAKEOFF",
    "MAV_CMD_NAV_WAYPOINT",
    "export_plan",
    "footprint",
    "mission_waypoints",
    "parse_export",
    "read_geojson",
    "read_kml",
    "read_qgc",
    "read_wpl",
    "simplify_path",
    "waypoints",
]

FORMATS = ("qgc", "wpl", "geojson", "kml")
SUFFIX = {"qgc": ".plan", "wpl": ".waypoints", "geojson": ".geojson", "kml": ".kml"}

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_FRAME_GLOBAL = 0  # absolute (AMSL) altitude
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3  # altitude relative to home
MAV_TYPE_QUADROTOR = 2
FIRMWARE = {"px4": 12, "ardupilot": 3, "apm": 3}  # MAV_AUTOPILOT_PX4 / _ARDUPILOTMEGA

#: Degrees are written with 10 decimals (about 11 micrometres), metres with 4.
_DEG = "{:.10f}"
_M = "{:.4f}"


class ExportError(GeoError):
    """A plan cannot be exported (no origin, no path, unknown format); names the field."""


# ---------------------------------------------------------------------------------------
# Geometry shared by the formats


def _vec3(p: Sequence[float], z2d: float) -> list[float]:
    return [float(p[0]), float(p[1]), float(p[2]) if len(p) > 2 else z2d]


def simplify_path(path: Sequence[Sequence[float]], tol: float = 1e-9) -> list[int]:
    """Indices of the vertices kept when collinear runs are merged (the first and the last
    are always kept; a vertex goes only when it lies on the segment of its neighbours to
    within ``tol`` metres). Kept vertices are the plan's own, unchanged.

    >>> simplify_path([[0, 0], [1, 0], [2, 0], [2, 1]])
    [0, 2, 3]
    """
    n = len(path)
    if n <= 2:
        return list(range(n))
    kept = [0]
    for i in range(1, n - 1):
        a = _vec3(path[kept[-1]], 0.0)
        b = _vec3(path[i], 0.0)
        c = _vec3(path[i + 1], 0.0)
        u = [b[k] - a[k] for k in range(3)]
        v = [c[k] - b[k] for k in range(3)]
        w = [c[k] - a[k] for k in range(3)]
        lw = math.sqrt(sum(x * x for x in w))
        dot = sum(u[k] * v[k] for k in range(3))
        if lw == 0.0 or dot <= 0.0:
            kept.append(i)
            continue
        cross = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
        dist = math.sqrt(sum(x * x for x in cross)) / lw  # distance of b from line a-c
        if dist > tol:
            kept.append(i)
    kept.append(n - 1)
    return kept


def _scenario(plan: dict[str, Any]) -> dict[str, Any]:
    sc = plan.get("scenario")
    return sc if isinstance(sc, dict) else {}


def _dim(plan: dict[str, Any]) -> int:
    sc = _scenario(plan)
    if sc.get("dim") in (2, 3):
        return int(sc["dim"])
    bounds = sc.get("bounds")
    if isinstance(bounds, list) and len(bounds) in (2, 3):
        return len(bounds)
    path = plan.get("path") or [[0, 0, 0]]
    return 3 if len(path[0]) > 2 else 2


def _origin(plan: dict[str, Any], origin: Sequence[float] | None) -> tuple[float, float, float]:
    if origin is not None:
        return parse_origin(list(origin), "origin")
    o = origin_of(_scenario(plan)) or origin_of(plan)
    if o is None:
        raise ExportError(
            "the plan has no geo.origin: add [geo] origin = [lat, lon, alt] to the scenario "
            "or pass origin=[lat, lon, alt] (--origin LAT,LON,ALT on the command line)"
        )
    return o


def waypoints(
    plan: dict[str, Any], simplify: bool = True, altitude_m: float = 10.0
) -> list[list[float]]:
    """The local ``[x, y, z]`` waypoints an export flies: the plan's ``waypoints`` (the
    vertices the planner kept within ``waypoint_tolerance`` of the path, legs merged to
    ``min_segment``, every leg verified: what the constraint checks and the timing were
    computed on), else its path vertices; collinear runs merged when ``simplify``. A 2D
    plan flies at ``altitude_m`` above the origin's plane.
    """
    path = plan.get("waypoints")
    if not isinstance(path, list) or len(path) < 2:
        path = plan.get("path")
    if not isinstance(path, list) or not path:
        raise ExportError("plan.path is empty: nothing to export")
    z2d = float(altitude_m)
    pts = [_vec3(p, z2d) for p in path]
    if _dim(plan) == 2:
        for p in pts:
            p[2] = z2d
    if simplify:
        pts = [pts[i] for i in simplify_path(pts)]
    return pts


def footprint(obstacle: dict[str, Any], segments: int = 64) -> tuple[str, Any]:
    """The ground footprint of an obstacle or threat dict (scenario-file keys):
    ``("circle", (center_xy, radius))`` for round shapes, ``("polygon", [[x, y], ...])``
    for polygons and boxes (counter-clockwise), ``("none", None)`` otherwise."""
    kind = obstacle.get("kind", "")
    if (
        kind in ("circle", "sphere", "hemisphere", "cylinder", "radar", "sam")
        and "center" in obstacle
    ):
        c = obstacle["center"]
        r = float(obstacle.get("radius", 0.0))
        return "circle", ([float(c[0]), float(c[1])], r)
    if kind == "box" and "min" in obstacle and "max" in obstacle:
        lo, hi = obstacle["min"], obstacle["max"]
        return "polygon", [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]]
    if kind == "polygon" and obstacle.get("vertices"):
        vs = [[float(v[0]), float(v[1])] for v in obstacle["vertices"]]
        area = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(vs, vs[1:] + vs[:1], strict=True))
        return "polygon", vs if area >= 0 else vs[::-1]
    return "none", None


def _circle_ring(center: Sequence[float], radius: float, segments: int) -> list[list[float]]:
    return [
        [
            center[0] + radius * math.cos(2 * math.pi * k / segments),
            center[1] + radius * math.sin(2 * math.pi * k / segments),
        ]
        for k in range(segments)
    ]


def _ring(obstacle: dict[str, Any], segments: int = 64) -> list[list[float]] | None:
    kind, shape = footprint(obstacle)
    if kind == "circle":
        return _circle_ring(shape[0], shape[1], segments)
    if kind == "polygon":
        return [list(map(float, v)) for v in shape]
    return None


def _start_goal(plan: dict[str, Any], z2d: float) -> tuple[list[float], list[float]]:
    sc = _scenario(plan)
    path = plan.get("path") or []
    start = sc.get("start") or (path[0] if path else None)
    goal = sc.get("goal") or (path[-1] if path else None)
    if start is None or goal is None:
        raise ExportError("plan.scenario.start / goal are missing and the path is empty")
    s, g = _vec3(start, z2d), _vec3(goal, z2d)
    if _dim(plan) == 2:
        s[2] = g[2] = z2d
    return s, g


def _geo(
    points: Sequence[Sequence[float]], origin: Sequence[float]
) -> list[tuple[float, float, float]]:
    return enu_to_geodetic(points, origin)


# ---------------------------------------------------------------------------------------
# QGroundControl .plan


def _qgc_item(
    seq: int, command: int, frame: int, params: list[Any], rel_alt: float
) -> dict[str, Any]:
    return {
        "AMSLAltAboveTerrain": None,
        "Altitude": rel_alt,
        "AltitudeMode": 1,
        "autoContinue": True,
        "command": command,
        "doJumpId": seq,
        "frame": frame,
        "params": params,
        "type": "SimpleItem",
    }


def _mission_plan(
    plan: dict[str, Any],
    origin: tuple[float, float, float],
    *,
    simplify: bool,
    altitude_m: float,
    takeoff_alt_m: float | None,
    skip_ground_start: bool = True,
) -> tuple[list[list[float]], list[tuple[float, float, float]], list[float], float, bool]:
    """The mission's waypoints: (local points, their geodetic points, their altitudes
    relative to home, the takeoff altitude, whether the start vertex was left to the
    takeoff item).

    A path that starts below the takeoff altitude (on the ground, typically z = 0) does not
    repeat its start as a NAV_WAYPOINT: the takeoff item stands at the start, and a
    waypoint there at 0 m would fly the vehicle back down to the ground after take-off.
    """
    wps = waypoints(plan, simplify=simplify, altitude_m=altitude_m)
    geo = _geo(wps, origin)
    rel = [alt - origin[2] for _, _, alt in geo]
    takeoff = float(max(2.5, rel[0]) if takeoff_alt_m is None else takeoff_alt_m)
    # "below" means by more than a curvature or rounding difference
    skipped = bool(skip_ground_start and len(wps) > 1 and rel[0] < takeoff - 0.5)
    if skipped:
        return wps[1:], geo, rel, takeoff, True
    return wps, geo, rel, takeoff, False


def mission_waypoints(plan: dict[str, Any], **opts: Any) -> list[list[float]]:
    """The local ``[x, y, z]`` points that the ``qgc`` and ``wpl`` exports write as
    NAV_WAYPOINT items, for the same options as :func:`export_plan`: the plan's path
    vertices (see :func:`waypoints`), less a start below the takeoff altitude, which
    the takeoff item stands for.
    """
    origin = _origin(plan, opts.get("origin"))
    wps, *_ = _mission_plan(
        plan,
        origin,
        simplify=opts.get("simplify", True),
        altitude_m=opts.get("altitude_m", 10.0),
        takeoff_alt_m=opts.get("takeoff_alt_m"),
        skip_ground_start=opts.get("skip_ground_start", True),
    )
    return wps


def _mission_items(
    plan: dict[str, Any],
    origin: tuple[float, float, float],
    *,
    simplify: bool,
    altitude_m: float,
    takeoff_alt_m: float | None,
    end: str,
    skip_ground_start: bool = True,
) -> tuple[list[dict[str, Any]], list[float]]:
    """(items without home, the takeoff relative altitude)."""
    _, geo, rel, takeoff_alt_m, skipped = _mission_plan(
        plan,
        origin,
        simplify=simplify,
        altitude_m=altitude_m,
        takeoff_alt_m=takeoff_alt_m,
        skip_ground_start=skip_ground_start,
    )
    items: list[dict[str, Any]] = []
    lat0, lon0, _ = geo[0]
    items.append(
        _qgc_item(
            1,
            MAV_CMD_NAV_TAKEOFF,
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            [0, 0, 0, None, lat0, lon0, takeoff_alt_m],
            takeoff_alt_m,
        )
    )
    first = 1 if skipped else 0
    for (lat, lon, _), h in zip(geo[first:], rel[first:], strict=True):
        items.append(
            _qgc_item(
                len(items) + 1,
                MAV_CMD_NAV_WAYPOINT,
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                [0, 0, 0, None, lat, lon, h],
                h,
            )
        )
    if end == "land":
        lat, lon, _ = geo[-1]
        items.append(
            _qgc_item(
                len(items) + 1,
                MAV_CMD_NAV_LAND,
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                [0, 0, 0, None, lat, lon, 0],
                0,
            )
        )
    elif end == "rtl":
        items.append(
            _qgc_item(
                len(items) + 1,
                MAV_CMD_NAV_RETURN_TO_LAUNCH,
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                [0, 0, 0, 0, 0, 0, 0],
                0,
            )
        )
    else:
        raise ExportError(f"end = {end!r}: must be 'land' or 'rtl'")
    return items, [takeoff_alt_m]


def _items_from_opts(
    plan: dict[str, Any], origin: tuple[float, float, float], opts: dict[str, Any]
) -> list[dict[str, Any]]:
    """The mission items of the export options shared by the QGC and WPL formats."""
    items, _ = _mission_items(
        plan,
        origin,
        simplify=opts["simplify"],
        altitude_m=opts["altitude_m"],
        takeoff_alt_m=opts.get("takeoff_alt_m"),
        end=opts["end"],
        skip_ground_start=opts.get("skip_ground_start", True),
    )
    return items


def _qgc(plan: dict[str, Any], origin: tuple[float, float, float], opts: dict[str, Any]) -> str:
    firmware = str(opts.get("firmware", "px4")).lower()
    if firmware not in FIRMWARE:
        raise ExportError(f"firmware = {firmware!r}: must be 'px4' or 'ardupilot'")
    items = _items_from_opts(plan, origin, opts)
    uav = _scenario(plan).get("uav") or {}
    v = float(uav.get("v_max", 5.0) or 5.0)
    circles, polygons = [], []
    for ob in _scenario(plan).get("obstacles") or []:
        kind, shape = footprint(ob)
        if kind == "circle":
            [(lat, lon, _)] = _geo([shape[0]], origin)
            circles.append(
                {
                    "circle": {"center": [lat, lon], "radius": shape[1]},
                    "inclusion": False,
                    "version": 1,
                }
            )
        elif kind == "polygon":
            polygons.append(
                {
                    "inclusion": False,
                    "polygon": [[lat, lon] for lat, lon, _ in _geo(shape, origin)],
                    "version": 1,
                }
            )
    if opts.get("bounds_fence"):
        b = _scenario(plan).get("bounds")
        if b:
            ring = [[b[0][0], b[1][0]], [b[0][1], b[1][0]], [b[0][1], b[1][1]], [b[0][0], b[1][1]]]
            polygons.append(
                {
                    "inclusion": True,
                    "polygon": [[la, lo] for la, lo, _ in _geo(ring, origin)],
                    "version": 1,
                }
            )
    start, goal = _start_goal(plan, opts["altitude_m"])
    rally = [[lat, lon, alt - origin[2]] for lat, lon, alt in _geo([start, goal], origin)]
    doc = {
        "fileType": "Plan",
        "geoFence": {"circles": circles, "polygons": polygons, "version": 2},
        "groundStation": opts.get("ground_station", "QGroundControl"),
        "mission": {
            "cruiseSpeed": float(opts.get("cruise_speed", v)),
            "firmwareType": FIRMWARE[firmware],
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": float(opts.get("hover_speed", v)),
            "items": items,
            "plannedHomePosition": [origin[0], origin[1], origin[2]],
            "vehicleType": MAV_TYPE_QUADROTOR,
            "version": 2,
        },
        "rallyPoints": {"points": rally, "version": 2},
        "version": 1,
    }
    return json.dumps(doc, indent=4) + "\n"


def read_qgc(text: str) -> dict[str, Any]:
    """A QGC ``.plan`` back in local coordinates: ``home`` (lat, lon, alt), ``items`` (the
    commands in order), ``path`` (the NAV_WAYPOINTs, local ``[x, y, z]``), ``takeoff_alt``,
    ``takeoff`` (the takeoff item's local ``[x, y]``),
    ``fence_polygons`` ([(inclusion, [[x, y], ...])]), ``fence_circles``
    ([(inclusion, [x, y], radius)]), ``rally`` (local points), ``firmware_type``."""
    doc = json.loads(text)
    mission = doc["mission"]
    home = parse_origin(mission["plannedHomePosition"], "mission.plannedHomePosition")
    path, commands, takeoff = [], [], None
    takeoff_xy: list[float] | None = None
    for it in mission["items"]:
        if it.get("type") != "SimpleItem":
            continue
        cmd, frame, p = int(it["command"]), int(it.get("frame", 3)), it["params"]
        commands.append(cmd)
        if cmd == MAV_CMD_NAV_WAYPOINT:
            alt = float(p[6]) + (home[2] if frame != MAV_FRAME_GLOBAL else 0.0)
            path.append(list(geodetic_to_enu([[p[4], p[5], alt]], home)[0]))
        elif cmd == MAV_CMD_NAV_TAKEOFF:
            takeoff = float(p[6])
            takeoff_xy = list(geodetic_to_enu([[p[4], p[5]]], home)[0][:2])
    fence = doc.get("geoFence") or {}
    polys = [
        (bool(f.get("inclusion")), [[x, y] for x, y, _ in geodetic_to_enu(f["polygon"], home)])
        for f in fence.get("polygons", [])
    ]
    circles = []
    for f in fence.get("circles", []):
        [(x, y, _)] = geodetic_to_enu([f["circle"]["center"]], home)
        circles.append((bool(f.get("inclusion")), [x, y], float(f["circle"]["radius"])))
    rally = [
        list(geodetic_to_enu([[p[0], p[1], p[2] + home[2]]], home)[0])
        for p in (doc.get("rallyPoints") or {}).get("points", [])
    ]
    return {
        "home": home,
        "items": commands,
        "path": path,
        "takeoff_alt": takeoff,
        "takeoff": takeoff_xy,
        "fence_polygons": polys,
        "fence_circles": circles,
        "rally": rally,
        "firmware_type": mission.get("firmwareType"),
        "vehicle_type": mission.get("vehicleType"),
    }


# ---------------------------------------------------------------------------------------
# MAVLink QGC WPL 110


def _wpl(plan: dict[str, Any], origin: tuple[float, float, float], opts: dict[str, Any]) -> str:
    items = _items_from_opts(plan, origin, opts)

    def row(i: int, current: int, frame: int, cmd: int, params: list[Any]) -> str:
        p = [0.0 if v is None else float(v) for v in params]
        cols = [str(i), str(current), str(frame), str(cmd)]
        cols += [f"{v:.6f}" for v in p[:4]]
        cols += [_DEG.format(p[4]), _DEG.format(p[5]), _M.format(p[6]), "1"]
        return "\t".join(cols)

    lines = [
        "QGC WPL 110",
        row(0, 1, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, [0, 0, 0, 0, *origin]),
    ]
    for k, it in enumerate(items, start=1):
        lines.append(row(k, 0, it["frame"], it["command"], it["params"]))
    return "\n".join(lines) + "\n"


def read_wpl(text: str) -> dict[str, Any]:
    """A ``QGC WPL 110`` file back: ``home``, ``items`` (commands after home), ``path``
    (the NAV_WAYPOINTs after home, local ``[x, y, z]``), ``takeoff`` (local ``[x, y]``)."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines or not lines[0].startswith("QGC WPL"):
        raise ExportError("not a QGC WPL file: the first line must be 'QGC WPL 110'")
    rows = [ln.split("\t") if "\t" in ln else ln.split() for ln in lines[1:]]
    if not rows:
        raise ExportError("the WPL file has no home row")
    h = rows[0]
    home = parse_origin([float(h[8]), float(h[9]), float(h[10])], "home")
    path, commands = [], []
    takeoff: list[float] | None = None
    for r in rows[1:]:
        frame, cmd = int(r[2]), int(r[3])
        commands.append(cmd)
        if cmd == MAV_CMD_NAV_TAKEOFF:
            takeoff = list(geodetic_to_enu([[float(r[8]), float(r[9])]], home)[0][:2])
        if cmd == MAV_CMD_NAV_WAYPOINT:
            alt = float(r[10]) + (home[2] if frame != MAV_FRAME_GLOBAL else 0.0)
            path.append(list(geodetic_to_enu([[float(r[8]), float(r[9]), alt]], home)[0]))
    return {"home": home, "items": commands, "path": path, "takeoff": takeoff}


# ---------------------------------------------------------------------------------------
# GeoJSON (RFC 7946: [lon, lat, alt], counter-clockwise exterior rings)


def _lla(
    points: Sequence[Sequence[float]], origin: Sequence[float], alt: bool = True
) -> list[list[float]]:
    out = []
    for lat, lon, a in _geo(points, origin):
        out.append(
            [round(lon, 10), round(lat, 10), round(a, 4)]
            if alt
            else [round(lon, 10), round(lat, 10)]
        )
    return out


def _metrics(plan: dict[str, Any]) -> dict[str, Any]:
    keys = ("status", "planner", "length", "cost", "constraints", "stats", "events")
    return {k: plan[k] for k in keys if k in plan}


def _geojson(plan: dict[str, Any], origin: tuple[float, float, float], opts: dict[str, Any]) -> str:
    sc = _scenario(plan)
    wps = waypoints(plan, simplify=opts["simplify"], altitude_m=opts["altitude_m"])
    start, goal = _start_goal(plan, opts["altitude_m"])
    feats: list[dict[str, Any]] = []
    props = {"role": "path", **_metrics(plan), "vertices": len(wps)}
    if not opts["simplify"] and "source" in plan:
        props["source"] = plan["source"]
    feats.append(
        {
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": _lla(wps, origin)},
            "properties": props,
        }
    )
    for role, p in (("start", start), ("goal", goal)):
        feats.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": _lla([p], origin)[0]},
                "properties": {"role": role},
            }
        )
    for role, key in (("obstacle", "obstacles"), ("threat", "threats")):
        for i, ob in enumerate(sc.get(key) or []):
            ring = _ring(ob, opts["segments"])
            if ring is None:
                continue
            coords = _lla(ring + ring[:1], origin, alt=False)
            props = {"role": role, "index": i, **{k: v for k, v in ob.items() if k != "vertices"}}
            feats.append(
                {
                    "type": "Feature",
                    "geometry": {"type": "Polygon", "coordinates": [coords]},
                    "properties": props,
                }
            )
    doc = {
        "type": "FeatureCollection",
        "name": sc.get("name", "skyroute plan"),
        # A foreign member (RFC 7946 section 6.1): what a reader needs to go back to local.
        "skyroute": {"origin": list(origin), "dim": _dim(plan)},
        "features": feats,
    }
    # One feature a line: compact, and still readable and diffable.
    head = json.dumps({k: v for k, v in doc.items() if k != "features"})[:-1]
    body = ",\n".join(json.dumps(f, separators=(",", ":")) for f in feats)
    return f'{head}, "features": [\n{body}\n]}}\n'


def read_geojson(text: str, origin: Sequence[float] | None = None) -> dict[str, Any]:
    """A GeoJSON export back in local coordinates: ``path``, ``start``, ``goal``,
    ``obstacles`` / ``threats`` (local rings without the closing vertex, with their
    properties), ``properties`` (the path feature's)."""
    doc = json.loads(text)
    if origin is None:
        origin = (doc.get("skyroute") or {}).get("origin")
    if origin is None:
        raise ExportError("the GeoJSON has no skyroute.origin: pass origin=[lat, lon, alt]")
    o = parse_origin(list(origin), "origin")

    def local(coords: list[list[float]]) -> list[list[float]]:
        pts = [[c[1], c[0], c[2]] if len(c) > 2 else [c[1], c[0]] for c in coords]
        out = geodetic_to_enu(pts, o)
        return [list(p) if len(c) > 2 else [p[0], p[1]] for p, c in zip(out, coords, strict=True)]

    res: dict[str, Any] = {"path": [], "obstacles": [], "threats": [], "origin": o}
    for f in doc["features"]:
        g, p = f["geometry"], f.get("properties") or {}
        role = p.get("role")
        if g["type"] == "LineString" and role == "path":
            res["path"], res["properties"] = local(g["coordinates"]), p
        elif g["type"] == "Point" and role in ("start", "goal"):
            res[role] = local([g["coordinates"]])[0]
        elif g["type"] == "Polygon" and role in ("obstacle", "threat"):
            res[role + "s"].append({"ring": local(g["coordinates"][0])[:-1], "properties": p})
    return res


# ---------------------------------------------------------------------------------------
# KML 2.2 (lon,lat,alt tuples; absolute altitude)

_KML_NS = "http://www.opengis.net/kml/2.2"


def _kml_coords(points: list[list[float]]) -> str:
    return " ".join(
        ",".join(_DEG.format(c) if i < 2 else _M.format(c) for i, c in enumerate(p)) for p in points
    )


def _kml(plan: dict[str, Any], origin: tuple[float, float, float], opts: dict[str, Any]) -> str:
    sc = _scenario(plan)
    wps = waypoints(plan, simplify=opts["simplify"], altitude_m=opts["altitude_m"])
    start, goal = _start_goal(plan, opts["altitude_m"])

    def lla(points: Sequence[Sequence[float]]) -> list[list[float]]:
        return [[lon, lat, alt] for lat, lon, alt in _geo(points, origin)]

    name = escape(str(sc.get("name", "skyroute plan")))
    m = _metrics(plan)
    desc = escape(
        f"status {m.get('status', '?')}, planner {m.get('planner', '?')}, "
        f"length {float(m.get('length', 0.0)):.2f} m"
    )
    parts = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<kml xmlns="{_KML_NS}">',
        "<Document>",
        f"<name>{name}</name>",
        '<Style id="path"><LineStyle><color>ff0078ff</color><width>3</width></LineStyle></Style>',
        '<Style id="obstacle"><LineStyle><color>ff3030d0</color></LineStyle>'
        "<PolyStyle><color>663030d0</color></PolyStyle></Style>",
        '<Style id="threat"><LineStyle><color>ff00a5ff</color></LineStyle>'
        "<PolyStyle><color>4400a5ff</color></PolyStyle></Style>",
        "<ExtendedData>"
        f'<Data name="origin"><value>{",".join(repr(c) for c in origin)}</value></Data>'
        f'<Data name="metrics"><value>{escape(json.dumps(m))}</value></Data>'
        "</ExtendedData>",
        f"<Placemark><name>path</name><description>{desc}</description><styleUrl>#path</styleUrl>"
        "<LineString><altitudeMode>absolute</altitudeMode>"
        f"<coordinates>{_kml_coords(lla(wps))}</coordinates></LineString></Placemark>",
    ]
    for role, p in (("start", start), ("goal", goal)):
        parts.append(
            f"<Placemark><name>{role}</name><Point><altitudeMode>absolute</altitudeMode>"
            f"<coordinates>{_kml_coords(lla([p]))}</coordinates></Point></Placemark>"
        )
    bounds = sc.get("bounds")
    for role, key in (("obstacle", "obstacles"), ("threat", "threats")):
        for i, ob in enumerate(sc.get(key) or []):
            ring = _ring(ob, opts["segments"])
            if ring is None:
                continue
            # Obstacles stand from the ground to their top (relative to ground), extruded.
            h = ob.get("height")
            if h is None and ob.get("kind") == "box":
                h = ob["max"][2] if len(ob["max"]) > 2 else None
            if h is None and ob.get("kind") in ("sphere", "hemisphere", "radar", "sam"):
                h = ob.get("radius")
            if h is None:
                h = bounds[2][1] if bounds and len(bounds) > 2 else 0.0
            pts = [[lon, lat, float(h)] for lat, lon, _ in _geo(ring + ring[:1], origin)]
            parts.append(
                f"<Placemark><name>{role} {i} ({escape(str(ob.get('kind')))})</name>"
                f"<styleUrl>#{role}</styleUrl><Polygon><extrude>1</extrude>"
                "<altitudeMode>relativeToGround</altitudeMode><outerBoundaryIs><LinearRing>"
                f"<coordinates>{_kml_coords(pts)}</coordinates>"
                "</LinearRing></outerBoundaryIs></Polygon></Placemark>"
            )
    parts += ["</Document>", "</kml>"]
    return "\n".join(parts) + "\n"


def read_kml(text: str, origin: Sequence[float] | None = None) -> dict[str, Any]:
    """A KML export back: ``path``, ``start``, ``goal`` (local ``[x, y, z]``), ``polygons``
    (local ``[[x, y], ...]`` rings without the closing vertex)."""
    root = ET.fromstring(text)
    ns = {"k": _KML_NS}
    if origin is None:
        for d in root.iter(f"{{{_KML_NS}}}Data"):
            if d.get("name") == "origin":
                v = d.find("k:value", ns)
                origin = [float(c) for c in (v.text or "").split(",")] if v is not None else None
    if origin is None:
        raise ExportError("the KML has no origin data: pass origin=[lat, lon, alt]")
    o = parse_origin(list(origin), "origin")

    def coords(el: ET.Element | None) -> list[list[float]]:
        if el is None or not el.text:
            return []
        return [[float(c) for c in t.split(",")] for t in el.text.split()]

    res: dict[str, Any] = {"polygons": [], "origin": o}
    for pm in root.iter(f"{{{_KML_NS}}}Placemark"):
        name = (pm.findtext("k:name", default="", namespaces=ns) or "").strip()
        ls = pm.find("k:LineString/k:coordinates", ns)
        pt = pm.find("k:Point/k:coordinates", ns)
        pg = pm.find("k:Polygon/k:outerBoundaryIs/k:LinearRing/k:coordinates", ns)
        if ls is not None:
            res["path"] = [
                list(p) for p in geodetic_to_enu([[c[1], c[0], c[2]] for c in coords(ls)], o)
            ]
        elif pt is not None and name in ("start", "goal"):
            c = coords(pt)[0]
            res[name] = list(geodetic_to_enu([[c[1], c[0], c[2]]], o)[0])
        elif pg is not None:
            ring = [[x, y] for x, y, _ in geodetic_to_enu([[c[1], c[0]] for c in coords(pg)], o)]
            res["polygons"].append({"name": name, "ring": ring[:-1]})
    return res


# ---------------------------------------------------------------------------------------
# Entry points


def export_plan(plan_dict: dict[str, Any], fmt: str, **opts: Any) -> str:
    """The plan as the text of a ``fmt`` file (``"qgc"``, ``"wpl"``, ``"geojson"``, ``"kml"``).

    Options: ``origin=[lat, lon, alt]`` (overrides / stands in for the scenario's
    ``geo.origin``), ``simplify=True`` (merge collinear runs of path vertices),
    ``altitude_m=10.0`` (the flight altitude of a 2D plan, metres above the origin's
    plane), QGC/WPL only: ``firmware="px4"|"ardupilot"``, ``end="land"|"rtl"``,
    ``takeoff_alt_m`` (default: the start's altitude, at least 2.5 m),
    ``skip_ground_start=True`` (a start below the takeoff altitude is left to the takeoff
    item, see :func:`mission_waypoints`),
    ``cruise_speed`` / ``hover_speed`` (default: the UAV's ``v_max``), ``bounds_fence``
    (add the world bounds as an inclusion fence), ``ground_station``; GeoJSON/KML:
    ``segments=64`` (vertices of a circle's polygon).
    """
    fmt = fmt.lower()
    if fmt not in FORMATS:
        raise ExportError(f"format = {fmt!r}: must be one of {', '.join(FORMATS)}")
    origin = _origin(plan_dict, opts.pop("origin", None))
    o = {"simplify": True, "altitude_m": 10.0, "end": "land", "segments": 64, **opts}
    o["end"] = str(o["end"]).lower()
    return {"qgc": _qgc, "wpl": _wpl, "geojson": _geojson, "kml": _kml}[fmt](plan_dict, origin, o)


def parse_export(text: str, fmt: str, origin: Sequence[float] | None = None) -> dict[str, Any]:
    """Reads an export back to local coordinates (see the ``read_*`` functions); every
    result has ``path`` as a list of local ``[x, y, z]`` waypoints."""
    fmt = fmt.lower()
    if fmt == "qgc":
        return read_qgc(text)
    if fmt == "wpl":
        return read_wpl(text)
    if fmt == "geojson":
        return read_geojson(text, origin)
    if fmt == "kml":
        return read_kml(text, origin)
    raise ExportError(f"format = {fmt!r}: must be one of {', '.join(FORMATS)}")
