"""MAVLink mission items, shared by the QGroundControl ``.plan`` and the ``QGC WPL 110``
formats: the commands and frames, the items a plan becomes, and what a frame says about
an item's altitude.

Altitude frames (``MAV_FRAME``), as the readers interpret them:

- ``0`` GLOBAL and ``5`` GLOBAL_INT: the altitude is above mean sea level;
- ``3`` GLOBAL_RELATIVE_ALT and ``6`` its INT form: above the home position;
- ``10`` GLOBAL_TERRAIN_ALT and ``11`` its INT form: above the terrain; with no terrain
  model in a mission file, skyroute reads them as above home;
- any other frame (local or mission frames) is not a global position: a reader rejects
  the item, naming it.

The writers put home (WPL item 0) in frame 0 and every other item in the frame that
``altitude_frame`` names: ``"relative"`` (frame 3, above home: the default), ``"amsl"``
(frame 0) or ``"terrain"`` (frame 10, above the ground under each item, from the DEM the
plan was made over: the ``terrain`` option, a callable of ``(N, 2)`` local points).

What a flight controller needs beyond the waypoints (PX4's mission feasibility checks,
ArduPilot's mission rules):

- a ``MAV_CMD_DO_CHANGE_SPEED`` (178) item before each leg whose planned speed differs
  from the last one set: the leg's peak speed of the time parameterisation (a trapezoid
  from the speed at its start to the speed at its end under ``a_max``, capped at
  ``v_max``), so that the planned speeds are flown;
- the acceptance radius (``NAV_WAYPOINT`` param 2) from the plan's clearance: a vehicle
  that turns within ``R`` of a corner stays within ``R`` of the planned legs, so ``R`` is
  half the clearance the plan keeps beyond the UAV's body radius
  (``stats.min_clearance_m``, which is beyond the inflation, plus ``uav.margin``), between
  0.1 m and ``acceptance_max_m``
  (default 2 m); 0 would mean "the autopilot's default" to PX4;
- a plan that did not reach its goal (status other than ``exact``) is refused
  (:class:`IncompletePlanError`) unless ``allow_incomplete=True``; then the mission ends
  with a hold (``NAV_LOITER_UNLIM``, ``end="hold"``) or a return to launch, never a
  landing where the planner stopped.

>>> altitude_amsl(3, 20.0, 488.0), altitude_amsl(0, 508.0, 488.0), altitude_amsl(1, 5.0, 0.0)
(508.0, 508.0, None)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from skyroute.export.geometry import (
    ExportError,
    geodetic,
    plan_origin,
    scenario_of,
    simplify_path,
    vec3,
    waypoints,
)

__all__ = [
    "ABSOLUTE_FRAMES",
    "ALTITUDE_FRAMES",
    "IncompletePlanError",
    "MAV_CMD_DO_CHANGE_SPEED",
    "MAV_CMD_NAV_LOITER_UNLIM",
    "MAV_FRAME_GLOBAL_TERRAIN_ALT",
    "acceptance_radius",
    "check_complete",
    "leg_speeds",
    "terrain_of_scenario",
    "FIRMWARE",
    "MAV_CMD_NAV_LAND",
    "MAV_CMD_NAV_RETURN_TO_LAUNCH",
    "MAV_CMD_NAV_TAKEOFF",
    "MAV_CMD_NAV_WAYPOINT",
    "MAV_FRAME_GLOBAL",
    "MAV_FRAME_GLOBAL_RELATIVE_ALT",
    "RELATIVE_FRAMES",
    "altitude_amsl",
    "mission_items",
    "mission_waypoints",
]

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_UNLIM = 17
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_GLOBAL_TERRAIN_ALT = 10  # altitude above the terrain
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_FRAME_GLOBAL = 0  # absolute (AMSL) altitude
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3  # altitude relative to home
MAV_TYPE_QUADROTOR = 2
FIRMWARE = {"px4": 12, "ardupilot": 3, "apm": 3}  # MAV_AUTOPILOT_PX4 / _ARDUPILOTMEGA

#: Frames whose altitude is above mean sea level: GLOBAL and GLOBAL_INT.
ABSOLUTE_FRAMES = frozenset({MAV_FRAME_GLOBAL, 5})
#: Frames whose altitude is taken as above home: GLOBAL_RELATIVE_ALT and its INT form,
#: and the terrain frames 10 / 11 (no terrain model in a mission file).
RELATIVE_FRAMES = frozenset({MAV_FRAME_GLOBAL_RELATIVE_ALT, 6, 10, 11})


#: ``altitude_frame`` option -> MAV_FRAME of the mission items.
ALTITUDE_FRAMES = {
    "relative": MAV_FRAME_GLOBAL_RELATIVE_ALT,
    "amsl": MAV_FRAME_GLOBAL,
    "terrain": MAV_FRAME_GLOBAL_TERRAIN_ALT,
}


class IncompletePlanError(ExportError):
    """The plan did not reach its goal (its ``status`` is not ``exact``): a flight
    controller would fly it to where the planner stopped. ``.status`` names it."""

    def __init__(self, status: str) -> None:
        super().__init__(
            f"status = {status!r}: the plan does not reach its goal; refusing to export it "
            "(allow_incomplete=True / --allow-incomplete exports it, ending with a hold or "
            "RTL)",
            "status",
            status,
        )
        self.status = status


def check_complete(plan: dict[str, Any], allow_incomplete: bool) -> bool:
    """True when the plan reached its goal; False when it did not and
    ``allow_incomplete``; else :class:`IncompletePlanError`.

    >>> check_complete({"status": "exact"}, False), check_complete({"status": "timeout"}, True)
    (True, False)
    """
    status = str(plan.get("status", "exact"))
    if status == "exact":
        return True
    if allow_incomplete:
        return False
    raise IncompletePlanError(status)


def acceptance_radius(plan: dict[str, Any], max_m: float = 2.0) -> float:
    """The waypoint acceptance radius (module doc): half the clearance beyond the UAV's
    body radius (``stats.min_clearance_m`` is beyond its inflation, radius + margin),
    within ``[0.1, max_m]``; ``max_m`` when the plan has no clearance (an empty world).

    >>> uav = {"uav": {"radius": 1.0, "margin": 1.0}}
    >>> acceptance_radius({"stats": {"min_clearance_m": 1.0}, "scenario": uav})
    1.0
    >>> acceptance_radius({"stats": {"min_clearance_m": -0.95}, "scenario": uav})
    0.1
    """
    c = (plan.get("stats") or {}).get("min_clearance_m")
    if c is None or not math.isfinite(float(c)):
        return float(max_m)
    margin = float((scenario_of(plan).get("uav") or {}).get("margin") or 0.0)
    return float(min(max(0.5 * (float(c) + margin), 0.1), max_m))


def terrain_of_scenario(path: str) -> Callable[[Any], Any]:
    """The terrain heights of a scenario file, as the ``terrain`` option of the
    ``altitude_frame = "terrain"`` export: a callable of ``(N, 2)`` local points, bilinear
    as the core samples it (a DEM resolved by :mod:`skyroute.places`, or inline
    ``[world.terrain] heights``). An :class:`ExportError` when the scenario has none."""
    import numpy as np

    import skyroute
    from skyroute.places.report import TerrainReport

    scn = skyroute.load_scenario(path)
    rep = scn.places.terrain if getattr(scn, "places", None) is not None else None
    if rep is None:
        import tomllib

        with open(path, "rb") as fp:
            raw = tomllib.load(fp)
        t = (raw.get("world") or {}).get("terrain") or {}
        b = (raw.get("world") or {}).get("bounds") or [[0, 0], [0, 0]]
        if not isinstance(t.get("heights"), list):
            raise ExportError(
                f"{path}: the scenario has no terrain (world.terrain): the terrain frame needs one",
                "terrain",
            )
        h = np.asarray(t["heights"], dtype=np.float64)
        rep = TerrainReport(
            [path],
            float(t.get("resolution", 1.0)),
            h.shape,
            0,
            float(h.min()),
            float(h.max()),
            h,
            (float(b[0][0]), float(b[1][0])),
        )
    return rep.height_at


def leg_speeds(plan: dict[str, Any], simplify: bool, altitude_m: float) -> list[float] | None:
    """The planned peak speed of each leg between the export's waypoints, or None when
    the plan has no timing: per leg of the plan's waypoints, the trapezoid from the
    speed at its start to the speed at its end under ``a_max``, capped at ``v_max``
    (``plan["timing"]``); an export leg that merges collinear legs flies the slowest.

    >>> plan = {"waypoints": [[0, 0, 5], [100, 0, 5], [100, 4, 5]], "scenario": {"dim": 3,
    ...         "uav": {"v_max": 10.0, "a_max": 2.0}}, "timing": {"speeds": [0, 0, 0]}}
    >>> [round(v, 3) for v in leg_speeds(plan, True, 10.0)]
    [10.0, 2.828]
    """
    timing = plan.get("timing")
    wps = plan.get("waypoints")
    if not isinstance(timing, dict) or not isinstance(wps, list):
        return None
    speeds = timing.get("speeds")
    if not isinstance(speeds, list) or len(speeds) != len(wps) or len(wps) < 2:
        return None
    uav = scenario_of(plan).get("uav") or {}
    v_max = float(uav.get("v_max") or timing.get("max_speed") or 5.0)
    a_max = float(uav.get("a_max") or 1e9)
    pts = [vec3(p, altitude_m) for p in wps]
    peaks = []
    for i in range(len(pts) - 1):
        ln = math.dist(pts[i], pts[i + 1])
        v0, v1 = float(speeds[i]), float(speeds[i + 1])
        peaks.append(min(v_max, math.sqrt(max(0.0, a_max * ln + 0.5 * (v0 * v0 + v1 * v1)))))
    keep = simplify_path(pts) if simplify else list(range(len(pts)))
    return [min(peaks[a:b]) for a, b in zip(keep, keep[1:], strict=False)]


def altitude_amsl(frame: Any, alt: float, home_alt: float) -> float | None:
    """The altitude above mean sea level of an item's ``alt`` in ``frame`` (see the module
    docstring), or None when ``frame`` is not a global frame."""
    if frame in ABSOLUTE_FRAMES:
        return alt
    if frame in RELATIVE_FRAMES:
        return home_alt + alt
    return None


#: QGroundControl's ``AltitudeMode`` of an item in each frame (its ``AltMode`` enum:
#: 1 relative, 2 absolute, 4 terrain frame).
QGC_ALTITUDE_MODE = {MAV_FRAME_GLOBAL_RELATIVE_ALT: 1, MAV_FRAME_GLOBAL: 2, 10: 4}


def _item(seq: int, command: int, frame: int, params: list[Any], rel_alt: float) -> dict[str, Any]:
    return {
        "AMSLAltAboveTerrain": None,
        "Altitude": rel_alt,
        "AltitudeMode": QGC_ALTITUDE_MODE[frame],
        "autoContinue": True,
        "command": command,
        "doJumpId": seq,
        "frame": frame,
        "params": params,
        "type": "SimpleItem",
    }


def _do_item(seq: int, command: int, params: list[Any]) -> dict[str, Any]:
    """A DO_ command item (no position: frame 2, MAV_FRAME_MISSION, as QGroundControl
    writes them)."""
    return {
        "autoContinue": True,
        "command": command,
        "doJumpId": seq,
        "frame": 2,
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
    geo = geodetic(wps, origin)
    rel = [alt - origin[2] for _, _, alt in geo]
    takeoff = float(max(2.5, rel[0]) if takeoff_alt_m is None else takeoff_alt_m)
    # "below" means by more than a curvature or rounding difference
    skipped = bool(skip_ground_start and len(wps) > 1 and rel[0] < takeoff - 0.5)
    if skipped:
        return wps[1:], geo, rel, takeoff, True
    return wps, geo, rel, takeoff, False


def mission_waypoints(plan: dict[str, Any], **opts: Any) -> list[list[float]]:
    """The local ``[x, y, z]`` points that the ``qgc`` and ``wpl`` exports write as
    NAV_WAYPOINT items, for the same options as :func:`skyroute.export.export_plan`: the
    plan's path vertices (see :func:`skyroute.export.waypoints`), less a start below the
    takeoff altitude, which the takeoff item stands for.

    >>> plan = {"path": [[0, 0, 0], [10, 0, 10], [20, 0, 10]], "scenario": {"dim": 3}}
    >>> mission_waypoints(plan, origin=[47.4, 8.5, 400.0])
    [[10.0, 0.0, 10.0], [20.0, 0.0, 10.0]]
    """
    origin = plan_origin(plan, opts.get("origin"))
    wps, *_ = _mission_plan(
        plan,
        origin,
        simplify=opts.get("simplify", True),
        altitude_m=opts.get("altitude_m", 10.0),
        takeoff_alt_m=opts.get("takeoff_alt_m"),
        skip_ground_start=opts.get("skip_ground_start", True),
    )
    return wps


def mission_items(
    plan: dict[str, Any], origin: tuple[float, float, float], opts: dict[str, Any]
) -> list[dict[str, Any]]:
    """The mission items (without home) of the export options shared by the QGC and WPL
    formats: a takeoff, one NAV_WAYPOINT per waypoint (each leg after a DO_CHANGE_SPEED
    when its planned speed changes), a land, an RTL or a hold; in the frame that
    ``altitude_frame`` names (module doc). A plan that did not reach its goal is refused
    unless ``allow_incomplete``, and then never ends with a landing."""
    complete = check_complete(plan, bool(opts.get("allow_incomplete", False)))
    wps, geo, rel, takeoff_alt_m, skipped = _mission_plan(
        plan,
        origin,
        simplify=opts["simplify"],
        altitude_m=opts["altitude_m"],
        takeoff_alt_m=opts.get("takeoff_alt_m"),
        skip_ground_start=opts.get("skip_ground_start", True),
    )
    end = opts["end"]
    if end not in ("land", "rtl", "hold"):
        raise ExportError(f"end = {end!r}: must be 'land', 'rtl' or 'hold'", "end", str(end))
    if not complete and end == "land":
        end = "rtl"  # never land where the planner stopped
    name = str(opts.get("altitude_frame", "relative")).lower()
    if name not in ALTITUDE_FRAMES:
        raise ExportError(
            f"altitude_frame = {name!r}: must be one of {', '.join(ALTITUDE_FRAMES)}",
            "altitude_frame",
            name,
        )
    frame = ALTITUDE_FRAMES[name]
    first = 1 if skipped else 0
    all_wps = [
        vec3(p, opts["altitude_m"])
        for p in waypoints(plan, simplify=opts["simplify"], altitude_m=opts["altitude_m"])
    ]
    if frame == MAV_FRAME_GLOBAL:
        from skyroute.export.datum import to_datum

        amsl = to_datum(plan, origin, "amsl")[0]  # [geo] datum -> AMSL
        alts = [alt + amsl for _, _, alt in geo]
    elif frame == MAV_FRAME_GLOBAL_TERRAIN_ALT:
        terrain: Callable[[Any], Any] | None = opts.get("terrain")
        if terrain is None:
            raise ExportError(
                "altitude_frame = 'terrain' needs the terrain heights of the plan's scenario "
                "(terrain=..., --scenario FILE on the command line)",
                "terrain",
            )
        ground = [float(h) for h in terrain([[p[0], p[1]] for p in all_wps])]
        alts = [p[2] - g for p, g in zip(all_wps, ground, strict=True)]
    else:
        alts = list(rel)
    # The takeoff climbs above home; in the other frames its altitude is converted.
    lat0, lon0, _ = geo[0]
    if frame == MAV_FRAME_GLOBAL:
        takeoff_alt = takeoff_alt_m + origin[2] + amsl
    elif frame == MAV_FRAME_GLOBAL_TERRAIN_ALT:
        takeoff_alt = takeoff_alt_m - (rel[0] - alts[0])
    else:
        takeoff_alt = takeoff_alt_m
    items: list[dict[str, Any]] = []
    items.append(
        _item(1, MAV_CMD_NAV_TAKEOFF, frame, [0, 0, 0, None, lat0, lon0, takeoff_alt], takeoff_alt)
    )
    radius = acceptance_radius(plan, float(opts.get("acceptance_max_m", 2.0)))
    speeds = (
        leg_speeds(plan, opts["simplify"], opts["altitude_m"]) if opts.get("speeds", True) else None
    )
    current: float | None = None
    n = len(geo)
    for k in range(first, n):
        lat, lon, _ = geo[k]
        if speeds is not None and k >= 1 and abs(speeds[k - 1] - (current or -1.0)) > 0.05:
            current = speeds[k - 1]
            # param1 speed type 1 = ground speed, param2 m/s, param3 throttle -1 = no change
            items.append(
                _do_item(
                    len(items) + 1, MAV_CMD_DO_CHANGE_SPEED, [1, round(current, 3), -1, 0, 0, 0, 0]
                )
            )
        items.append(
            _item(
                len(items) + 1,
                MAV_CMD_NAV_WAYPOINT,
                frame,
                [0, radius, 0, None, lat, lon, alts[k]],
                alts[k],
            )
        )
    if end == "land":
        lat, lon, _ = geo[-1]
        items.append(
            _item(len(items) + 1, MAV_CMD_NAV_LAND, frame, [0, 0, 0, None, lat, lon, 0], 0)
        )
    elif end == "rtl":
        items.append(
            _item(len(items) + 1, MAV_CMD_NAV_RETURN_TO_LAUNCH, frame, [0, 0, 0, 0, 0, 0, 0], 0)
        )
    else:  # hold: loiter at the last waypoint until the operator takes over
        lat, lon, _ = geo[-1]
        items.append(
            _item(
                len(items) + 1,
                MAV_CMD_NAV_LOITER_UNLIM,
                frame,
                [0, 0, 0, None, lat, lon, alts[-1]],
                alts[-1],
            )
        )
    return items
