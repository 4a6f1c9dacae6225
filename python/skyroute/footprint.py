"""The ground footprint of an obstacle or threat: the one outline that the plots, the
animation, the exports and the viewer data draw.

A shape dict uses the scenario-file keys (``kind``, ``center``, ``radius``, ``min``,
``max``, ``vertices``), as in a plan's resolved scenario. Round shapes (circle, sphere,
hemisphere, cylinder, and the radar and SAM threats) have a circular footprint; boxes and
polygons a polygonal one, written counter-clockwise. The viewer, which edits shapes live in
the page, draws with its own TypeScript copy (``web/src/map2d.ts``); a browser test holds
it equal to :func:`ring` on every kind.

>>> footprint({"kind": "box", "min": [0, 0, 0], "max": [2, 1, 3]})
('polygon', [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]])
>>> footprint({"kind": "cylinder", "center": [5, 6, 0], "radius": 2, "height": 9})
('circle', ([5.0, 6.0], 2.0))
>>> len(ring({"kind": "sphere", "center": [0, 0, 0], "radius": 1}, segments=8))
8
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

__all__ = ["ROUND_KINDS", "circle_ring", "footprint", "ring"]

#: The kinds whose footprint is the circle of ``center`` and ``radius``.
ROUND_KINDS = ("circle", "sphere", "hemisphere", "cylinder", "radar", "sam")


def footprint(shape: dict[str, Any]) -> tuple[str, Any]:
    """The ground footprint of an obstacle or threat dict (scenario-file keys):
    ``("circle", (center_xy, radius))`` for round shapes, ``("polygon", [[x, y], ...])``
    for polygons and boxes (counter-clockwise), ``("none", None)`` otherwise."""
    kind = shape.get("kind", "")
    if kind in ROUND_KINDS and "center" in shape:
        c = shape["center"]
        r = float(shape.get("radius", 0.0))
        return "circle", ([float(c[0]), float(c[1])], r)
    if kind == "box" and "min" in shape and "max" in shape:
        lo, hi = [float(v) for v in shape["min"]], [float(v) for v in shape["max"]]
        return "polygon", [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]]
    if kind in ("polygon", "slab") and shape.get("vertices"):
        vs = [[float(v[0]), float(v[1])] for v in shape["vertices"]]
        area = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(vs, vs[1:] + vs[:1], strict=True))
        return "polygon", vs if area >= 0 else vs[::-1]
    return "none", None


def circle_ring(center: Sequence[float], radius: float, segments: int = 64) -> list[list[float]]:
    """``segments`` points on the circle, counter-clockwise from the +x axis.

    >>> [[round(c, 9) for c in p] for p in circle_ring([1, 1], 1, segments=4)]
    [[2.0, 1.0], [1.0, 2.0], [0.0, 1.0], [1.0, 0.0]]
    """
    return [
        [
            center[0] + radius * math.cos(2 * math.pi * k / segments),
            center[1] + radius * math.sin(2 * math.pi * k / segments),
        ]
        for k in range(segments)
    ]


def ring(shape: dict[str, Any], segments: int = 64) -> list[list[float]] | None:
    """The footprint as one counter-clockwise ring of ``[x, y]`` points (a circle as
    ``segments`` of them; no closing vertex), or None for a shape without one."""
    kind, fp = footprint(shape)
    if kind == "circle":
        return circle_ring(fp[0], fp[1], segments)
    if kind == "polygon":
        return [list(map(float, v)) for v in fp]
    return None
