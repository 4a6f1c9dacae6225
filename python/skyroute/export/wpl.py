"""The MAVLink ``QGC WPL 110`` text that Mission Planner and ArduPilot read: item 0 is
home, in absolute altitude (frame 0); the rest are the mission items of
:mod:`skyroute.export.mission`, relative to home (frame 3). One row an item, tab
separated: index, current, frame, command, param1..4, lat, lon, alt, autocontinue.

>>> plan = {"path": [[0, 0, 5], [10, 0, 5], [20, 5, 8]], "scenario": {"dim": 3}}
>>> text = write_wpl(plan, (47.397742, 8.545594, 488.0), simplify=True)
>>> text.splitlines()[0], len(text.splitlines())
('QGC WPL 110', 7)
>>> [round(c, 3) + 0.0 for c in read_wpl(text)["path"][-1]]
[20.0, 5.0, 8.0]
"""

from __future__ import annotations

from typing import Any

from skyroute.export.datum import to_datum
from skyroute.export.geometry import DEG, ExportError, M, options
from skyroute.export.mission import (
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    altitude_amsl,
    mission_items,
)
from skyroute.geo import geodetic_to_enu, parse_origin

__all__ = ["read_wpl", "write_wpl"]


def write_wpl(plan: dict[str, Any], origin: tuple[float, float, float], **opts: Any) -> str:
    """The plan as ``QGC WPL 110`` text (options: see :func:`skyroute.export.export_plan`)."""
    o = options(opts)
    items = mission_items(plan, origin, o)

    def row(i: int, current: int, frame: int, cmd: int, params: list[Any]) -> str:
        p = [0.0 if v is None else float(v) for v in params]
        cols = [str(i), str(current), str(frame), str(cmd)]
        cols += [f"{v:.6f}" for v in p[:4]]
        cols += [DEG.format(p[4]), DEG.format(p[5]), M.format(p[6]), "1"]
        return "\t".join(cols)

    lines = [
        "QGC WPL 110",
        # Home in absolute altitude: AMSL ([geo] datum converted).
        row(
            0,
            1,
            MAV_FRAME_GLOBAL,
            MAV_CMD_NAV_WAYPOINT,
            [0, 0, 0, 0, origin[0], origin[1], origin[2] + to_datum(plan, origin, "amsl")[0]],
        ),
    ]
    for k, it in enumerate(items, start=1):
        lines.append(row(k, 0, it["frame"], it["command"], it["params"]))
    return "\n".join(lines) + "\n"


def read_wpl(text: str) -> dict[str, Any]:
    """A ``QGC WPL 110`` file back: ``home``, ``items`` (commands after home), ``path``
    (the NAV_WAYPOINTs after home, local ``[x, y, z]``, altitudes by their frame as
    :mod:`skyroute.export.mission` says), ``takeoff`` (local ``[x, y]``)."""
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
    for k, r in enumerate(rows[1:], start=1):
        frame, cmd = int(r[2]), int(r[3])
        commands.append(cmd)
        if cmd == MAV_CMD_NAV_TAKEOFF:
            takeoff = list(geodetic_to_enu([[float(r[8]), float(r[9])]], home)[0][:2])
        if cmd == MAV_CMD_NAV_WAYPOINT:
            alt = altitude_amsl(frame, float(r[10]), home[2])
            if alt is None:
                raise ExportError(f"item {k}: frame = {frame}: not a global frame", f"item {k}")
            path.append(list(geodetic_to_enu([[float(r[8]), float(r[9]), alt]], home)[0]))
    return {"home": home, "items": commands, "path": path, "takeoff": takeoff}
