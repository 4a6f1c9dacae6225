"""Importing a QGroundControl ``.plan`` as a skyroute scenario.

The plan's home (``mission.plannedHomePosition``) becomes ``geo.origin``; its exclusion
geofence polygons and circles become no-fly obstacles (``polygon`` and ``cylinder`` /
``circle``); its first and last waypoints become the start and the goal; an inclusion
fence, when there is one, bounds the world. So a user can plan around their own
geofence:

    skyroute import-qgc mission.plan -o scenario.toml
    skyroute plan scenario.toml --out plan.json
    skyroute export plan.json --format qgc -o planned.plan

>>> text = '''{"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
...  "mission": {"plannedHomePosition": [47.3977, 8.5456, 488], "items": [
...   {"type": "SimpleItem", "command": 16, "frame": 3,
...    "params": [0, 0, 0, null, 47.3977, 8.5456, 20]},
...   {"type": "SimpleItem", "command": 16, "frame": 3,
...    "params": [0, 0, 0, null, 47.3987, 8.5466, 20]}]},
...  "geoFence": {"version": 2, "polygons": [], "circles": [
...   {"inclusion": false, "version": 1,
...    "circle": {"center": [47.3982, 8.5461], "radius": 15}}]}}'''
>>> toml = import_qgc_text(text, name="demo")
>>> 'kind = "cylinder"' in toml and "origin = [47.3977, 8.5456, 488.0]" in toml
True
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from skyroute.export import MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL
from skyroute.geo import GeoError, geodetic_to_enu, parse_origin

__all__ = ["QgcImportError", "import_qgc", "import_qgc_text", "qgc_to_scenario"]

#: Frames whose altitude is relative to home (3: GLOBAL_RELATIVE_ALT, 6: its INT form,
#: 10 / 11: terrain frames, taken as relative since we have no terrain).
_RELATIVE_FRAMES = {3, 6, 10, 11}
_ABSOLUTE_FRAMES = {MAV_FRAME_GLOBAL, 5}


class QgcImportError(GeoError):
    """A ``.plan`` that is malformed or lacks what a scenario needs; names the field."""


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


def qgc_to_scenario(doc: Any, name: str = "qgc-import", margin_m: float = 20.0) -> dict[str, Any]:
    """The scenario dict (scenario-file structure, local coordinates) of a parsed ``.plan``."""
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
    home = _checked(
        [_num(c, f"mission.plannedHomePosition[{i}]") for i, c in enumerate(home_raw)],
        "mission.plannedHomePosition",
    )
    items = mission.get("items")
    if not isinstance(items, list):
        raise QgcImportError("mission.items: missing or not a list", "mission.items")

    wps: list[tuple[float, float, float]] = []
    for i, it in enumerate(items):
        f = f"mission.items[{i}]"
        if not isinstance(it, dict):
            raise QgcImportError(f"{f}: not an object", f)
        if it.get("type") != "SimpleItem" or it.get("command") != MAV_CMD_NAV_WAYPOINT:
            continue  # takeoff, land, survey (ComplexItem) ...: not waypoints
        p = it.get("params")
        if not isinstance(p, list) or len(p) != 7:
            raise QgcImportError(f"{f}.params = {p!r}: must be 7 numbers", f"{f}.params")
        lat, lon = _latlon([p[4], p[5]], f"{f}.params[4:6]")
        alt = _num(p[6], f"{f}.params[6]")
        frame = it.get("frame", 3)
        if frame in _ABSOLUTE_FRAMES:
            amsl = alt
        elif frame in _RELATIVE_FRAMES:
            amsl = home[2] + alt
        else:
            raise QgcImportError(f"{f}.frame = {frame!r}: not a global frame", f"{f}.frame")
        [(x, y, z)] = geodetic_to_enu([[lat, lon, amsl]], home)
        wps.append((x, y, z))
    if len(wps) < 2:
        raise QgcImportError(
            f"mission.items: {len(wps)} NAV_WAYPOINT item(s); start and goal need at least 2",
            "mission.items",
        )

    fence = doc.get("geoFence") or {}
    if not isinstance(fence, dict):
        raise QgcImportError("geoFence: not an object", "geoFence")
    obstacles: list[dict[str, Any]] = []
    comments: list[str] = []
    inclusion_xy: list[list[float]] = []
    for i, f in enumerate(fence.get("polygons") or []):
        field = f"geoFence.polygons[{i}]"
        if not isinstance(f, dict) or not isinstance(f.get("polygon"), list):
            raise QgcImportError(f"{field}.polygon: missing or not a list", f"{field}.polygon")
        ll = [_latlon(v, f"{field}.polygon[{k}]") for k, v in enumerate(f["polygon"])]
        if len(ll) < 3:
            raise QgcImportError(f"{field}.polygon: {len(ll)} vertices, a polygon needs 3", field)
        xy = [[x, y] for x, y, _ in geodetic_to_enu([[a, b, home[2]] for a, b in ll], home)]
        if f.get("inclusion", True):
            inclusion_xy += xy
            comments.append(f"{field}: inclusion fence, used for the world bounds")
            continue
        obstacles.append({"kind": "polygon", "vertices": xy, "_from": field, "_geo": ll})
    circles = []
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
        if f.get("inclusion", True):
            inclusion_xy += [[x - r, y - r], [x + r, y + r]]
            comments.append(f"{field}: inclusion fence, used for the world bounds")
            continue
        circles.append(
            {"kind": "cylinder", "center": [x, y], "radius": r, "_from": field, "_geo": [lat, lon]}
        )
    obstacles += circles

    xs = (
        [p[0] for p in wps]
        + [v[0] for o in obstacles for v in _extent(o)]
        + [p[0] for p in inclusion_xy]
    )
    ys = (
        [p[1] for p in wps]
        + [v[1] for o in obstacles for v in _extent(o)]
        + [p[1] for p in inclusion_xy]
    )
    if inclusion_xy:
        xs, ys = (
            [p[0] for p in inclusion_xy] + [p[0] for p in wps],
            [p[1] for p in inclusion_xy] + [p[1] for p in wps],
        )
        pad = 1.0
    else:
        pad = margin_m
    zs = [p[2] for p in wps]
    top = max(zs) + max(margin_m, 0.25 * max(zs))
    bounds: list[list[float]] = [
        [math.floor(min(xs) - pad), math.ceil(max(xs) + pad)],
        [math.floor(min(ys) - pad), math.ceil(max(ys) + pad)],
        # A waypoint at 0 m relative altitude far from home lies a little below the
        # origin's tangent plane (Earth's curvature, 8 cm at 1 km): keep it in bounds.
        [min(0.0, math.floor(min(zs) - 1.0)) if min(zs) < 0 else 0.0, float(math.ceil(top))],
    ]
    span = max(bounds[0][1] - bounds[0][0], bounds[1][1] - bounds[1][0])
    resolution = max(1.0, round(span / 200.0))
    speed = mission.get("hoverSpeed") or mission.get("cruiseSpeed")
    sc: dict[str, Any] = {
        "name": name,
        "world": {"bounds": bounds, "resolution": resolution, "obstacles": obstacles},
        "mission": {"start": list(wps[0]), "goal": list(wps[-1])},
        "geo": {"origin": list(home)},
        "_comments": comments,
        "_waypoints": len(wps),
    }
    if isinstance(speed, (int, float)) and not isinstance(speed, bool) and speed > 0:
        sc["uav"] = {"v_max": float(speed)}
    return sc


def _extent(o: dict[str, Any]) -> list[list[float]]:
    if o["kind"] == "polygon":
        return list(o["vertices"])
    (x, y), r = o["center"], o["radius"]
    return [[x - r, y - r], [x + r, y + r]]


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        f = float(v)
        if f == int(f) and abs(f) < 1e15:
            return f"{f:.1f}"
        return repr(round(f, 6))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def scenario_toml(sc: dict[str, Any], source: str = "") -> str:
    """A scenario dict from :func:`qgc_to_scenario` as TOML text, with comments."""
    lines = [
        f"# Imported from the QGroundControl plan {source}".rstrip(),
        "# by `skyroute import-qgc`: home -> geo.origin, exclusion geofences -> no-fly",
        f"# obstacles, first / last of {sc['_waypoints']} waypoints -> start / goal.",
    ]
    lines += [f"# {c}" for c in sc.get("_comments", [])]
    lines += [f"name = {_toml_value(sc['name'])}", "", "[world]"]
    w = sc["world"]
    lines.append(f"bounds = {_toml_value(w['bounds'])}")
    lines.append(f"resolution = {_toml_value(w['resolution'])}")
    for o in w["obstacles"]:
        lines += ["", f"[[world.obstacles]]                 # {o['_from']}"]
        lines.append(f"kind = {_toml_value(o['kind'])}")
        if o["kind"] == "polygon":
            lines.append(f"vertices = {_toml_value(o['vertices'])}")
            geo = [[round(a, 8), round(b, 8)] for a, b in o["_geo"]]
            lines.append(f"# vertices_geo = {_toml_value(geo)}")
        else:
            lat, lon = o["_geo"]
            lines.append(
                f"center = {_toml_value(o['center'])}      # lat, lon {lat:.8f}, {lon:.8f}"
            )
            lines.append(f"radius = {_toml_value(o['radius'])}")
    if "uav" in sc:
        lines += ["", "[uav]"] + [f"{k} = {_toml_value(v)}" for k, v in sc["uav"].items()]
    m = sc["mission"]
    lines += [
        "",
        "[mission]",
        f"start = {_toml_value(m['start'])}",
        f"goal = {_toml_value(m['goal'])}",
    ]
    lines += ["", "[geo]", f"origin = {_toml_value(sc['geo']['origin'])}   # the plan's home", ""]
    return "\n".join(lines)


def import_qgc_text(text: str, name: str = "qgc-import", source: str = "") -> str:
    """A QGC ``.plan`` document (its text) as scenario TOML text."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise QgcImportError(
            f"the .plan is not valid JSON: line {e.lineno}: {e.msg}", "<plan>"
        ) from None
    return scenario_toml(qgc_to_scenario(doc, name=name), source)


def import_qgc(path: str | Path) -> str:
    """Reads a QGroundControl ``.plan`` file and returns a scenario as TOML text.

    Raises :class:`QgcImportError` (a :class:`skyroute.ScenarioError`) for a malformed
    file or one without a home position, naming the field.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise QgcImportError(f"{p}: cannot read: {e}", "<plan>") from None
    return import_qgc_text(text, name=p.stem or "qgc-import", source=p.name)
