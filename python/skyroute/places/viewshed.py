"""What a masked radar sees over the terrain: the viewshed at a height above the ground,
and a plot of it shaded under a plan's path (issue #10, section 3).

The planners use the core's exact line of sight (``crates/skyroute-core/src/
line_of_sight.rs``); this is an independent brute force for pictures and checks: each
sight line is sampled every quarter of the height grid's spacing against the bilinear
ground, vectorised over all points.

>>> import numpy as np
>>> from skyroute.places.report import TerrainReport
>>> h = np.zeros((11, 3)); h[5, :] = 50.0          # a 50 m wall at x = 50, along y
>>> t = TerrainReport(["ridge"], 10.0, (11, 3), 0, 0.0, 50.0, h, (0.0, 0.0))
>>> eye = np.array([0.0, 10.0, 10.0])
>>> visible(t, eye, np.array([[30.0, 10.0, 5.0], [90.0, 10.0, 5.0], [90.0, 10.0, 200.0]])).tolist()
[True, False, True]
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from skyroute.places.report import TerrainReport

__all__ = ["plot_viewshed", "viewshed", "visible"]


def visible(
    terrain: TerrainReport, eye: npt.ArrayLike, points: npt.ArrayLike, chunk: int = 4096
) -> npt.NDArray[np.bool_]:
    """True for each ``(N, 3)`` point whose sight line from ``eye`` stays on or above the
    bilinear ground at samples a quarter of the grid spacing apart."""
    e = np.asarray(eye, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    out = np.empty(len(p), dtype=bool)
    step = 0.25 * terrain.resolution
    for s in range(0, len(p), chunk):
        q = p[s : s + chunk]
        k = max(2, int(np.ceil(np.max(np.linalg.norm(q - e, axis=1), initial=0.0) / step)) + 1)
        t = np.linspace(0.0, 1.0, k)[None, :, None]
        ray = e[None, None, :] + t * (q[:, None, :] - e[None, None, :])
        ground = terrain.height_at(ray[..., :2].reshape(-1, 2)).reshape(ray.shape[:2])
        out[s : s + chunk] = np.all(ray[..., 2] >= ground - 1e-9, axis=1)
    return out


def viewshed(
    terrain: TerrainReport, eye: npt.ArrayLike, agl_m: float
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """``(xs, ys, seen[ix, iy])``: which nodes of the height grid the antenna at ``eye``
    sees at ``agl_m`` above the ground."""
    nx, ny = terrain.heights.shape
    xs = terrain.origin[0] + terrain.resolution * np.arange(nx, dtype=np.float64)
    ys = terrain.origin[1] + terrain.resolution * np.arange(ny, dtype=np.float64)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel(), terrain.heights.ravel() + agl_m])
    seen: npt.NDArray[np.bool_] = visible(terrain, eye, pts).reshape(nx, ny)
    return np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64), seen


def plot_viewshed(
    scenario: Any,
    plan: Any,
    threat: int = 0,
    agl_m: float | None = None,
    terrain: TerrainReport | None = None,
    ax: Any = None,
) -> Any:
    """A top view: the terrain's contours, the area a masked threat does not see at
    ``agl_m`` above the ground shaded (default: the path's median height above the
    ground), and the path, red where the threat sees it and green where it is hidden.
    ``terrain``: the height grid (default: the scenario's resolved DEM). Returns the
    matplotlib figure (the ``plot`` extra)."""
    from skyroute._extras import require

    plt = require("matplotlib.pyplot", "plot", "plot_viewshed")
    t = terrain or (scenario.places.terrain if scenario.places is not None else None)
    if t is None:
        raise ValueError("plot_viewshed needs a terrain: the scenario has none (pass terrain=)")
    th = scenario.threats[threat]
    c = th["center"]
    eye = np.array(
        [c[0], c[1], float(t.height_at([c[:2]])[0]) + float(th.get("mast_height", 10.0))]
    )
    path = np.asarray(plan.path, dtype=np.float64)
    if agl_m is None:
        agl_m = float(np.median(path[:, 2] - t.height_at(path[:, :2]))) if len(path) else 10.0
    xs, ys, seen = viewshed(t, eye, agl_m)
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 6 * (ys[-1] - ys[0]) / max(xs[-1] - xs[0], 1e-9)))
    else:
        fig = ax.figure
    ax.contourf(xs, ys, (~seen).T.astype(float), levels=[0.5, 1.5], colors=["0.75"])
    ax.contour(xs, ys, t.heights.T, levels=12, colors="0.45", linewidths=0.5)
    if len(path) > 1:
        d = np.linspace(0, 1, 20)[:, None]
        dense = np.vstack([a + d * (b - a) for a, b in zip(path[:-1], path[1:], strict=True)])
        vis = visible(t, eye, dense)
        ax.plot(path[:, 0], path[:, 1], "k-", lw=0.8)
        ax.scatter(dense[vis, 0], dense[vis, 1], s=4, c="tab:red", label="seen")
        ax.scatter(dense[~vis, 0], dense[~vis, 1], s=4, c="tab:green", label="hidden")
    ax.plot([c[0]], [c[1]], "^", c="tab:orange", ms=9, label="radar")
    ax.set_aspect("equal")
    ax.set_title(f"viewshed at {agl_m:.0f} m above the ground (grey: hidden)")
    ax.legend(loc="lower right", fontsize=8)
    return fig
