"""Which obstacles become 2D geofences, and the inclusion fence of the world bounds.

A flight controller's exclusion fence is 2D: PX4 and ArduPilot refuse a mission with a
waypoint inside one, and stop (or return) a vehicle that enters one at any altitude. A
plan may fly over a hemisphere or under an airspace, so an obstacle is written as a fence
only when the plan cannot pass it vertically: when it covers the whole altitude range
the plan may use, from the world's floor (or below) to ``h_max`` (or the world's top)
and beyond. Every other obstacle is left out, and :func:`fence_selection` says why, for
the export's report.

>>> sc = {"dim": 3, "bounds": [[0, 50], [0, 50], [0, 30]], "constraints": {"h_max": 20.0},
...       "obstacles": [{"kind": "hemisphere", "center": [10, 10, 0], "radius": 5},
...                     {"kind": "polygon", "vertices": [[30, 30], [40, 30], [40, 40]]},
...                     {"kind": "box", "min": [0, 40, 0], "max": [5, 45, 25]}]}
>>> sel = fence_selection({"scenario": sc})
>>> sel.fenced, sel.left_out
([1, 2], [(0, 'top z = 5 m is below h_max = 20 m (flown over)')])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from skyroute.export.geometry import dim_of, scenario_of

__all__ = ["FenceSelection", "bounds_fence_ring", "fence_selection", "vertical_extent"]


def vertical_extent(ob: dict[str, Any], world_z: tuple[float, float]) -> tuple[float, float]:
    """The lowest and highest z of an obstacle dict (``-inf`` / ``inf`` for a shape
    unbounded that way; a 2D-style centre stands on the world's floor).

    >>> vertical_extent({"kind": "cylinder", "center": [0, 0, 2], "radius": 1, "height": 5},
    ...                 (0.0, 30.0))
    (2.0, 7.0)
    """
    kind = ob.get("kind")
    c = ob.get("center") or [0.0, 0.0]
    cz = float(c[2]) if len(c) > 2 else world_z[0]
    r = float(ob.get("radius") or 0.0)
    if kind == "circle":
        return -math.inf, math.inf
    if kind == "sphere":
        return cz - r, cz + r
    if kind == "hemisphere":
        return cz, cz + r
    if kind == "cylinder":
        h = ob.get("height")
        return cz, cz + float(h) if h is not None else math.inf
    if kind == "box":
        lo, hi = ob.get("min") or [0, 0], ob.get("max") or [0, 0]
        return (
            (float(lo[2]), float(hi[2])) if len(lo) > 2 and len(hi) > 2 else (-math.inf, math.inf)
        )
    if kind == "polygon":
        h = ob.get("height")
        return -math.inf, float(h) if h is not None else math.inf
    if kind == "slab":
        return float(ob.get("floor", -math.inf)), float(ob.get("ceiling", math.inf))
    return math.inf, -math.inf


@dataclass
class FenceSelection:
    """The obstacles written as exclusion fences (indices into the scenario's
    ``obstacles``) and those left out, each with the reason."""

    fenced: list[int] = field(default_factory=list)
    left_out: list[tuple[int, str]] = field(default_factory=list)

    def lines(self) -> list[str]:
        """The report's lines: one per obstacle left out."""
        return [f"not a geofence: obstacles[{i}]: {why}" for i, why in self.left_out]


def fence_selection(plan: dict[str, Any]) -> FenceSelection:
    """Which of the plan's obstacles cover the altitude range it may fly in (the module
    doc): the world's floor up to ``constraints.h_max``, else the world's top."""
    sc = scenario_of(plan)
    obstacles = sc.get("obstacles") or []
    sel = FenceSelection()
    if dim_of(plan) == 2:
        sel.fenced = list(range(len(obstacles)))
        return sel
    b = sc.get("bounds") or [[0, 0], [0, 0], [0, 0]]
    world_z = (float(b[2][0]), float(b[2][1])) if len(b) > 2 else (0.0, 0.0)
    cons = sc.get("constraints") or {}
    top = float(cons["h_max"]) if cons.get("h_max") is not None else world_z[1]
    top = min(top, world_z[1])
    for i, ob in enumerate(obstacles):
        lo, hi = vertical_extent(ob, world_z)
        if hi < top:
            sel.left_out.append((i, f"top z = {hi:g} m is below h_max = {top:g} m (flown over)"))
        elif lo > world_z[0]:
            sel.left_out.append(
                (
                    i,
                    f"bottom z = {lo:g} m is above the world's floor z = {world_z[0]:g} m "
                    "(flown under)",
                )
            )
        else:
            sel.fenced.append(i)
    return sel


def bounds_fence_ring(
    bounds: Sequence[Sequence[float]], points: Sequence[Sequence[float]], margin_m: float
) -> list[list[float]]:
    """The inclusion fence: the world's bounds (never inset), grown where needed so that
    every point of ``points`` (home, takeoff, landing) lies at least ``margin_m`` inside.

    >>> bounds_fence_ring([[0, 100], [0, 50]], [[0, 10], [100, 50]], 5.0)
    [[-5.0, 0.0], [105.0, 0.0], [105.0, 55.0], [-5.0, 55.0]]
    """
    x0, x1 = float(bounds[0][0]), float(bounds[0][1])
    y0, y1 = float(bounds[1][0]), float(bounds[1][1])
    for p in points:
        x0, x1 = min(x0, p[0] - margin_m), max(x1, p[0] + margin_m)
        y0, y1 = min(y0, p[1] - margin_m), max(y1, p[1] + margin_m)
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
