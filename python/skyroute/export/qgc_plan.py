"""The QGroundControl ``.plan`` file (JSON): the writer, and the one reader that both
:func:`read_qgc` and the scenario import (:mod:`skyroute.qgc`) use.

The writer puts a takeoff, one ``NAV_WAYPOINT`` per waypoint (with the speed changes and
the acceptance radius of :mod:`skyroute.export.mission`) and a land, RTL or hold in the
chosen altitude frame (relative to home by default), the obstacles that the plan cannot
fly over or under as exclusion geofence polygons and circles (their footprints,
:mod:`skyroute.footprint`; which ones: :mod:`skyroute.export.fences`), and rally points at
the start and the goal. It loads into QGroundControl for PX4
(``firmware="px4"``, the default) or ArduPilot.

The reader (:func:`read_qgc_doc`) checks what it reads and raises
:class:`QgcImportError` naming the field. Its frame semantics: a waypoint's or a
takeoff's altitude is read by its ``frame`` (absolute in frames 0 and 5, relative to home
in 3 and 6, and in the terrain frames 10 and 11 for want of a terrain model; any other
frame is an error); rally points are relative to home, as QGroundControl writes them; a
fence without ``inclusion`` is an inclusion fence (QGroundControl's version-1 fences were
all inclusion fences).

>>> plan = {"path": [[0, 0, 0], [10, 0, 10], [20, 0, 10]], "scenario": {"dim": 3,
...         "obstacles": [{"kind": "box", "min": [4, 4, 0], "max": [6, 6, 9]}]}}
>>> back = read_qgc(write_qgc(plan, (47.397742, 8.545594, 488.0)))
>>> back["items"], [[round(c, 3) + 0.0 for c in p] for p in back["path"]]
([22, 16, 16, 21], [[10.0, 0.0, 10.0], [20.0, 0.0, 10.0]])
>>> back["fence_polygons"][0][0], len(back["fence_polygons"][0][1])
(False, 4)
"""

from __future__ import annotations

import json
import math
from typing import Any

from skyroute.export.datum import to_datum
from skyroute.export.fences import bounds_fence_ring, fence_selection
from skyroute.export.geometry import (
    ExportError,
    geodetic,
    options,
    scenario_of,
    start_goal,
)
from skyroute.export.mission import (
    ALTITUDE_FRAMES,
    FIRMWARE,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_TYPE_QUADROTOR,
    QGC_ALTITUDE_MODE,
    RELATIVE_FRAMES,
    altitude_amsl,
    mission_items,
    mission_waypoints,
)
from skyroute.footprint import footprint
from skyroute.geo import GeoError, geodetic_to_enu, parse_origin

__all__ = ["QgcImportError", "parse_plan_text", "read_qgc", "read_qgc_doc", "write_qgc"]


class QgcImportError(GeoError):
    """A ``.plan`` that is malformed or lacks what a scenario needs; names the field."""


# ---------------------------------------------------------------------------------------
# Writing


def write_qgc(plan: dict[str, Any], origin: tuple[float, float, float], **opts: Any) -> str:
    """The plan as a QGroundControl ``.plan`` (options: see
    :func:`skyroute.export.export_plan`)."""
    o = options(opts)
    firmware = str(o.get("firmware", "px4")).lower()
    if firmware not in FIRMWARE:
        raise ExportError(f"firmware = {firmware!r}: must be 'px4' or 'ardupilot'")
    items = mission_items(plan, origin, o)
    sc = scenario_of(plan)
    uav = sc.get("uav") or {}
    v = float(uav.get("v_max", 5.0) or 5.0)
    circles, polygons = [], []
    obstacles = sc.get("obstacles") or []
    for i in fence_selection(plan).fenced:
        ob = obstacles[i]
        kind, shape = footprint(ob)
        if kind == "circle":
            [(lat, lon, _)] = geodetic([shape[0]], origin)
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
                    "polygon": [[lat, lon] for lat, lon, _ in geodetic(shape, origin)],
                    "version": 1,
                }
            )
    if o.get("bounds_fence"):
        b = sc.get("bounds")
        if b:
            # Home (the origin), the takeoff and the landing strictly inside, with a margin.
            wps = mission_waypoints(plan, origin=origin, **_wp_opts(o))
            ends = [
                [0.0, 0.0],
                wps[0][:2],
                wps[-1][:2],
                *[p[:2] for p in start_goal(plan, o["altitude_m"])],
            ]
            ring = bounds_fence_ring(b, ends, float(o.get("fence_margin_m", 5.0)))
            polygons.append(
                {
                    "inclusion": True,
                    "polygon": [[la, lo] for la, lo, _ in geodetic(ring, origin)],
                    "version": 1,
                }
            )
    start, goal = start_goal(plan, o["altitude_m"])
    rally = [[lat, lon, alt - origin[2]] for lat, lon, alt in geodetic([start, goal], origin)]
    doc = {
        "fileType": "Plan",
        "geoFence": {"circles": circles, "polygons": polygons, "version": 2},
        "groundStation": o.get("ground_station", "QGroundControl"),
        "mission": {
            "cruiseSpeed": float(o.get("cruise_speed", v)),
            "firmwareType": FIRMWARE[firmware],
            "globalPlanAltitudeMode": QGC_ALTITUDE_MODE[
                ALTITUDE_FRAMES[str(o.get("altitude_frame", "relative")).lower()]
            ],
            "hoverSpeed": float(o.get("hover_speed", v)),
            "items": items,
            # AMSL, as QGroundControl's home altitude is ([geo] datum converted).
            "plannedHomePosition": [
                origin[0],
                origin[1],
                origin[2] + to_datum(plan, origin, "amsl")[0],
            ],
            "vehicleType": MAV_TYPE_QUADROTOR,
            "version": 2,
        },
        "rallyPoints": {"points": rally, "version": 2},
        "version": 1,
    }
    return json.dumps(doc, indent=4) + "\n"


def _wp_opts(o: dict[str, Any]) -> dict[str, Any]:
    keys = ("simplify", "altitude_m", "takeoff_alt_m", "skip_ground_start")
    return {k: o[k] for k in keys if k in o}


# ---------------------------------------------------------------------------------------
# Reading


def _num(v: Any, field: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise QgcImportError(f"{field} = {v!r}: must be a finite number", field)
    return float(v)


def _checked(value: list[float], field: str) -> tuple[float, float, float]:
    try:
        return parse_origin(value, field)
    except GeoError as e:
        raise QgcImportError(str(e), getattr(e, "field", None) or field) from None


def _latlon(v: Any, field: str) -> list[float]:
    if not isinstance(v, list) or len(v) < 2:
        raise QgcImportError(f"{field} = {v!r}: must be [lat, lon]", field)
    return list(_checked([_num(v[0], f"{field}[0]"), _num(v[1], f"{field}[1]")], field))[:2]


def _home(mission: dict[str, Any]) -> tuple[float, float, float]:
    home_raw = mission.get("plannedHomePosition")
    if home_raw is None:
        raise QgcImportError(
            "mission.plannedHomePosition: missing; the home position is the scenario's origin",
            "mission.plannedHomePosition",
        )
    if not isinstance(home_raw, list) or len(home_raw) != 3:
        raise QgcImportError(
            f"mission.plannedHomePosition = {home_raw!r}: must be [lat, lon, alt]",
            "mission.plannedHomePosition",
        )
    return _checked(
        [_num(c, f"mission.plannedHomePosition[{i}]") for i, c in enumerate(home_raw)],
        "mission.plannedHomePosition",
    )


def _fences(fence: Any, home: tuple[float, float, float]) -> list[dict[str, Any]]:
    if not isinstance(fence, dict):
        raise QgcImportError("geoFence: not an object", "geoFence")
    out: list[dict[str, Any]] = []
    for i, f in enumerate(fence.get("polygons") or []):
        field = f"geoFence.polygons[{i}]"
        if not isinstance(f, dict) or not isinstance(f.get("polygon"), list):
            raise QgcImportError(f"{field}.polygon: missing or not a list", f"{field}.polygon")
        ll = [_latlon(v, f"{field}.polygon[{k}]") for k, v in enumerate(f["polygon"])]
        if len(ll) < 3:
            raise QgcImportError(f"{field}.polygon: {len(ll)} vertices, a polygon needs 3", field)
        xy = [[x, y] for x, y, _ in geodetic_to_enu([[a, b, home[2]] for a, b in ll], home)]
        out.append(
            {
                "kind": "polygon",
                "field": field,
                "inclusion": bool(f.get("inclusion", True)),
                "geo": ll,
                "ring": xy,
            }
        )
    for i, f in enumerate(fence.get("circles") or []):
        field = f"geoFence.circles[{i}]"
        c = f.get("circle") if isinstance(f, dict) else None
        if not isinstance(c, dict):
            raise QgcImportError(f"{field}.circle: missing or not an object", f"{field}.circle")
        lat, lon = _latlon(c.get("center"), f"{field}.circle.center")
        r = _num(c.get("radius"), f"{field}.circle.radius")
        if r <= 0:
            raise QgcImportError(
                f"{field}.circle.radius = {r}: must be > 0", f"{field}.circle.radius"
            )
        [(x, y, _)] = geodetic_to_enu([[lat, lon, home[2]]], home)
        out.append(
            {
                "kind": "circle",
                "field": field,
                "inclusion": bool(f.get("inclusion", True)),
                "geo": [lat, lon],
                "center": [x, y],
                "radius": r,
            }
        )
    return out


def read_qgc_doc(doc: Any) -> dict[str, Any]:
    """A parsed ``.plan`` in local coordinates (ENU at its home): ``home`` (lat, lon,
    alt), ``items`` (the SimpleItem commands in order), ``path`` (the NAV_WAYPOINTs, local
    ``[x, y, z]``), ``takeoff_alt`` (above home) and ``takeoff`` (local ``[x, y]``) of the
    takeoff item, ``fences`` (each ``kind``, ``field``, ``inclusion``, ``geo`` and the
    local ``ring`` or ``center`` and ``radius``), the same as ``fence_polygons``
    (``[(inclusion, [[x, y], ...])]``) and ``fence_circles`` (``[(inclusion, [x, y],
    radius)]``), ``rally`` (local points), ``firmware_type``, ``vehicle_type``,
    ``cruise_speed``, ``hover_speed``. Frames: see the module docstring."""
    if not isinstance(doc, dict):
        raise QgcImportError("the .plan is not a JSON object", "<plan>")
    if doc.get("fileType") != "Plan":
        raise QgcImportError(
            f'fileType = {doc.get("fileType")!r}: a QGroundControl plan has fileType "Plan"',
            "fileType",
        )
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        raise QgcImportError("mission: missing or not an object", "mission")
    home = _home(mission)
    items = mission.get("items")
    if not isinstance(items, list):
        raise QgcImportError("mission.items: missing or not a list", "mission.items")

    path: list[list[float]] = []
    commands: list[int] = []
    takeoff_alt: float | None = None
    takeoff_xy: list[float] | None = None
    for i, it in enumerate(items):
        f = f"mission.items[{i}]"
        if not isinstance(it, dict):
            raise QgcImportError(f"{f}: not an object", f)
        if it.get("type") != "SimpleItem":
            continue  # survey and other ComplexItems: not positions skyroute reads
        cmd = it.get("command")
        if isinstance(cmd, int) and not isinstance(cmd, bool):
            commands.append(cmd)
        if cmd not in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_TAKEOFF):
            continue  # land, RTL, DO_* commands ...: no position to read
        p = it.get("params")
        if not isinstance(p, list) or len(p) != 7:
            raise QgcImportError(f"{f}.params = {p!r}: must be 7 numbers", f"{f}.params")
        frame = it.get("frame", 3)
        if cmd == MAV_CMD_NAV_TAKEOFF:
            # A takeoff may leave its position to the vehicle (null lat / lon).
            alt = _num(p[6], f"{f}.params[6]")
            amsl = altitude_amsl(frame, alt, home[2])
            if amsl is not None:
                takeoff_alt = alt if frame in RELATIVE_FRAMES else amsl - home[2]
            if all(isinstance(c, (int, float)) for c in p[4:6]):
                lat, lon = _latlon([p[4], p[5]], f"{f}.params[4:6]")
                takeoff_xy = list(geodetic_to_enu([[lat, lon]], home)[0][:2])
            continue
        lat, lon = _latlon([p[4], p[5]], f"{f}.params[4:6]")
        amsl = altitude_amsl(frame, _num(p[6], f"{f}.params[6]"), home[2])
        if amsl is None:
            raise QgcImportError(f"{f}.frame = {frame!r}: not a global frame", f"{f}.frame")
        path.append(list(geodetic_to_enu([[lat, lon, amsl]], home)[0]))

    fences = _fences(doc.get("geoFence") or {}, home)
    rally = []
    for i, p in enumerate((doc.get("rallyPoints") or {}).get("points", [])):
        field = f"rallyPoints.points[{i}]"
        if not isinstance(p, list) or len(p) != 3:
            raise QgcImportError(f"{field} = {p!r}: must be [lat, lon, alt]", field)
        lat, lon = _latlon(p, field)
        alt = home[2] + _num(p[2], f"{field}[2]")
        rally.append(list(geodetic_to_enu([[lat, lon, alt]], home)[0]))
    return {
        "home": home,
        "items": commands,
        "path": path,
        "takeoff_alt": takeoff_alt,
        "takeoff": takeoff_xy,
        "fences": fences,
        "fence_polygons": [(f["inclusion"], f["ring"]) for f in fences if f["kind"] == "polygon"],
        "fence_circles": [
            (f["inclusion"], f["center"], f["radius"]) for f in fences if f["kind"] == "circle"
        ],
        "rally": rally,
        "firmware_type": mission.get("firmwareType"),
        "vehicle_type": mission.get("vehicleType"),
        "cruise_speed": mission.get("cruiseSpeed"),
        "hover_speed": mission.get("hoverSpeed"),
    }


def parse_plan_text(text: str) -> Any:
    """The JSON document of a ``.plan``'s text; :class:`QgcImportError` with the line
    when it is not JSON."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise QgcImportError(
            f"the .plan is not valid JSON: line {e.lineno}: {e.msg}", "<plan>"
        ) from None


def read_qgc(text: str) -> dict[str, Any]:
    """A QGC ``.plan`` (its text) back in local coordinates: see :func:`read_qgc_doc`."""
    return read_qgc_doc(parse_plan_text(text))
