"""Plots of plans with matplotlib (no pyplot, so it works on any backend, Agg included).

:func:`plot_plan` draws a top view (obstacles as patches, threats shaded, start and goal,
the path coloured by the planner that produced each stretch, trap events) and, for 3D
plans, a 3D view with the obstacles as surfaces.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from skyroute._extras import require

require("matplotlib", "plot", "plots")  # a one-line error naming the extra, not a traceback

from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Patch, Polygon  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402

from skyroute.footprint import footprint  # noqa: E402
from skyroute.plan import Plan  # noqa: E402

__all__ = ["SOURCE_COLORS", "FieldLayer", "footprint_patch", "plot_plan"]

#: Colour of each path source (the planner that produced a vertex).
SOURCE_COLORS: dict[str, str] = {
    "apf": "tab:blue",
    "astar": "tab:orange",
    "theta_star": "tab:olive",
    "smooth": "tab:green",
    "approach": "tab:purple",
}
_OBSTACLE: dict[str, Any] = {"facecolor": "0.55", "edgecolor": "0.25", "alpha": 0.85}
_THREAT = {"radar": "tab:red", "sam": "darkorange"}

#: A field under a 2D path: a callable ``field(ax, plan)`` that draws it, or a mapping
#: with ``x`` and ``y`` (1D grid coordinates) and either ``value`` (a potential, shape
#: ``(len(y), len(x))``, drawn as filled contours) or ``u`` and ``v`` (a force, drawn as
#: arrows).
FieldLayer = Callable[[Axes, Plan], Any] | Mapping[str, Any]


def _field(ax: Axes, plan: Plan, field: FieldLayer) -> None:
    if callable(field):
        field(ax, plan)
        return
    x = np.asarray(field["x"], dtype=float)
    y = np.asarray(field["y"], dtype=float)
    if "value" in field:
        cs = ax.contourf(x, y, np.asarray(field["value"], dtype=float), levels=30, cmap="viridis")
        ax.figure.colorbar(cs, ax=ax, shrink=0.8, label=str(field.get("label", "potential")))
    if "u" in field and "v" in field:
        ax.quiver(x, y, np.asarray(field["u"]), np.asarray(field["v"]), color="0.3", alpha=0.7)


def _coloured_segments(plan: Plan) -> list[tuple[str, npt.NDArray[np.float64]]]:
    """The path cut into runs of one source: ``[(source, points), ...]``."""
    pts = plan.path
    src = plan.source if len(plan.source) == len(pts) else ["astar"] * len(pts)
    runs: list[tuple[str, npt.NDArray[np.float64]]] = []
    start = 0
    for i in range(1, len(pts) + 1):
        if i == len(pts) or src[i] != src[start]:
            # Each run includes the first vertex of the next so the line stays connected.
            runs.append((src[start], pts[start : min(i + 1, len(pts))]))
            start = i
    return runs


def _top(
    ax: Axes,
    plan: Plan,
    occupancy: npt.ArrayLike | None,
    field: FieldLayer | None,
) -> None:
    scn = plan.scenario or {}
    if occupancy is not None:
        occ = np.asarray(occupancy, dtype=bool)
        top = occ.any(axis=2) if occ.ndim == 3 else occ
        ax.imshow(top.T, origin="lower", cmap="Greys", interpolation="nearest", alpha=0.8)
    if field is not None:
        _field(ax, plan, field)
    for t in scn.get("threats", []):
        c, r = t["center"], float(t["radius"])
        colour = _THREAT.get(t.get("kind", "radar"), "tab:red")
        for k, frac in enumerate((1.0, 0.75, 0.5, 0.25)):
            ax.add_patch(Circle((c[0], c[1]), r * frac, color=colour, alpha=0.08 + 0.04 * k, lw=0))
        ax.add_patch(Circle((c[0], c[1]), r, fill=False, ec=colour, ls="--", lw=0.8))
    for o in scn.get("obstacles", []):
        patch = footprint_patch(o, _OBSTACLE)
        if patch is not None:
            ax.add_patch(patch)
    for src, pts in _coloured_segments(plan):
        ax.add_collection(
            LineCollection([pts[:, :2]], colors=SOURCE_COLORS.get(src, "k"), linewidths=2.0)
        )
    _endpoints(ax, plan, scn, 2)
    _events(ax, plan, 2)
    if "bounds" in scn:
        b = scn["bounds"]
        ax.set_xlim(b[0][0], b[0][1])
        ax.set_ylim(b[1][0], b[1][1])
    elif len(plan.path):
        ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    _legend(ax, plan)


def footprint_patch(shape: dict[str, Any], style: dict[str, Any]) -> Patch | None:
    """A matplotlib patch of a shape's ground footprint (:func:`skyroute.footprint.footprint`):
    a circle or a polygon drawn with ``style``, None for a shape without a footprint.

    >>> footprint_patch({"kind": "box", "min": [0, 0], "max": [2, 1]}, {}).get_xy().shape
    (5, 2)
    """
    kind, fp = footprint(shape)
    if kind == "circle":
        return Circle((fp[0][0], fp[0][1]), fp[1], **style)
    if kind == "polygon":
        return Polygon(np.asarray(fp, dtype=float), closed=True, **style)
    return None


def _endpoints(ax: Any, plan: Plan, scn: Mapping[str, Any], dim: int) -> None:
    pts = plan.path
    start = scn.get("start", pts[0].tolist() if len(pts) else None)
    goal = scn.get("goal", pts[-1].tolist() if len(pts) else None)
    for p, style in ((start, {"marker": "o", "c": "tab:green"}), (goal, {"marker": "*", "c": "r"})):
        if p is None:
            continue
        coords = [[float(p[k]) if k < len(p) else 0.0] for k in range(dim)]
        ax.scatter(*coords, s=90, zorder=5, edgecolors="k", clip_on=False, **style)


def _event_style(kind: str) -> tuple[str, str, str]:
    """Marker, colour and legend label of an event kind: traps stand out."""
    if kind in ("local_minimum", "trap"):
        return "x", "m", "trap"
    if kind == "collision":
        return "X", "r", "collision"
    return "d", "0.3", "other events"


#: Event kinds not drawn: sensing happens at most steps of an unknown flight, and would
#: bury the traps and escapes under markers (the animation shows what was sensed).
_UNDRAWN_EVENTS = ("sensed_obstacle", "sensed_voxels", "search_time")


def _events(ax: Any, plan: Plan, dim: int) -> None:
    for e in plan.events:
        pos = e.get("position")
        if pos is None or e.get("kind") in _UNDRAWN_EVENTS:
            continue
        marker, colour, _ = _event_style(str(e.get("kind", "")))
        coords = [[float(pos[k]) if k < len(pos) else 0.0] for k in range(dim)]
        big = marker != "d"
        ax.scatter(*coords, marker=marker, s=80 if big else 30, c=colour, zorder=7 if big else 6)


def _legend(ax: Any, plan: Plan) -> None:
    seen = dict.fromkeys(s for s, _ in _coloured_segments(plan))
    handles: list[Any] = [Patch(color=SOURCE_COLORS.get(s, "k"), label=s) for s in seen]
    styles = {
        _event_style(str(e.get("kind", "")))
        for e in plan.events
        if e.get("position") is not None and e.get("kind") not in _UNDRAWN_EVENTS
    }
    for marker, colour, label in sorted(styles, key=lambda m: m[2] != "trap"):
        handles.append(Line2D([], [], ls="", marker=marker, color=colour, label=label))
    if handles:
        ax.legend(handles=handles, loc="upper left", fontsize="small")


def _sphere_surface(
    c: Sequence[float], r: float, half: bool
) -> tuple[npt.NDArray[np.float64], ...]:
    u = np.linspace(0, 2 * np.pi, 24)
    v = np.linspace(0, np.pi / 2 if half else np.pi, 12)
    x = c[0] + r * np.outer(np.cos(u), np.sin(v))
    y = c[1] + r * np.outer(np.sin(u), np.sin(v))
    z = c[2] + r * np.outer(np.ones_like(u), np.cos(v))
    return x, y, z


def _prism_faces(ring: npt.NDArray[np.float64], z0: float, z1: float) -> list[list[list[float]]]:
    faces = []
    n = len(ring)
    for i in range(n):
        a, b = ring[i], ring[(i + 1) % n]
        faces.append([[a[0], a[1], z0], [b[0], b[1], z0], [b[0], b[1], z1], [a[0], a[1], z1]])
    faces.append([[p[0], p[1], z1] for p in ring])
    faces.append([[p[0], p[1], z0] for p in ring])
    return faces


def _three_d(ax: Any, plan: Plan) -> None:
    scn = plan.scenario or {}
    bounds = scn.get("bounds", [[0, 1], [0, 1], [0, 1]])
    zlo, zhi = float(bounds[2][0]), float(bounds[2][1])
    style = {"color": "0.6", "alpha": 0.35, "linewidth": 0}
    for o in scn.get("obstacles", []):
        kind = o.get("kind")
        if kind in ("sphere", "hemisphere"):
            ax.plot_surface(
                *_sphere_surface(o["center"], float(o["radius"]), kind == "hemisphere"), **style
            )
        elif kind in ("cylinder", "circle"):
            c, r = o["center"], float(o["radius"])
            z0 = float(c[2]) if kind == "cylinder" and len(c) > 2 else zlo
            z1 = z0 + float(o["height"]) if kind == "cylinder" else zhi
            u = np.linspace(0, 2 * np.pi, 24)
            zz = np.array([z0, z1])
            x = c[0] + r * np.outer(np.cos(u), np.ones_like(zz))
            y = c[1] + r * np.outer(np.sin(u), np.ones_like(zz))
            ax.plot_surface(x, y, np.outer(np.ones_like(u), zz), **style)
        elif kind == "box":
            lo, hi = o["min"], o["max"]
            faces = _prism_faces(np.asarray(footprint(o)[1]), float(lo[2]), float(hi[2]))
            ax.add_collection3d(
                Poly3DCollection(faces, facecolor="0.6", alpha=0.35, edgecolor="0.3")
            )
        elif kind == "polygon":
            top = zlo + float(o["height"]) if o.get("height") is not None else zhi
            faces = _prism_faces(np.asarray(footprint(o)[1]), zlo, top)
            ax.add_collection3d(
                Poly3DCollection(faces, facecolor="0.6", alpha=0.3, edgecolor="0.3")
            )
        elif kind == "slab":  # an airspace between its floor and its ceiling
            lo, hi = max(float(o["floor"]), zlo), min(float(o["ceiling"]), zhi)
            faces = _prism_faces(np.asarray(footprint(o)[1]), lo, hi)
            ax.add_collection3d(
                Poly3DCollection(faces, facecolor="tab:purple", alpha=0.15, edgecolor="indigo")
            )
    for t in scn.get("threats", []):
        c = list(t["center"]) + [zlo] * (3 - len(t["center"]))
        x, y, z = _sphere_surface(c, float(t["radius"]), True)
        ax.plot_wireframe(x, y, z, color=_THREAT.get(t.get("kind", "radar"), "r"), alpha=0.15)
    for src, pts in _coloured_segments(plan):
        p3 = pts if pts.shape[1] == 3 else np.column_stack([pts, np.zeros(len(pts))])
        ax.add_collection3d(
            Line3DCollection([p3], colors=SOURCE_COLORS.get(src, "k"), linewidths=2.0)
        )
    _endpoints(ax, plan, scn, 3)
    _events(ax, plan, 3)
    if "bounds" in scn:
        ax.set_xlim(bounds[0][0], bounds[0][1])
        ax.set_ylim(bounds[1][0], bounds[1][1])
        ax.set_zlim(zlo, zhi)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    _legend(ax, plan)


def plot_plan(
    plan: Plan,
    ax: Axes | None = None,
    path: str | Path | None = None,
    *,
    view: str | None = None,
    field: FieldLayer | None = None,
    occupancy: npt.ArrayLike | None = None,
    title: str | None = None,
) -> Figure:
    """Plots a plan and returns the figure; with ``path``, also saves it (PNG, SVG, PDF).

    ``view`` is ``"top"``, ``"3d"`` or ``"both"`` (default: ``"top"`` for 2D plans,
    ``"both"`` for 3D plans); with ``ax``, the plan is drawn into it (a 3D axes gives the
    3D view). ``field`` draws a potential or force field under a 2D path (see
    :data:`FieldLayer`); ``occupancy`` draws a grid (``[x, y(, z)]``, True = blocked)
    under the path, e.g. for :func:`skyroute.astar` plans.

    >>> import tempfile, pathlib, skyroute
    >>> from skyroute.plot import plot_plan
    >>> plan = skyroute.plan(skyroute.load_scenario(skyroute.scenario_path("paper-2d")))
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "plan.png"
    >>> fig = plot_plan(plan, path=out)
    >>> out.stat().st_size > 0
    True
    """
    fig: Any
    if ax is not None:
        fig = ax.figure
        if getattr(ax, "name", "") == "3d":
            _three_d(ax, plan)
        else:
            _top(ax, plan, occupancy, field)
    else:
        mode = view or ("both" if plan.dim == 3 else "top")
        if mode not in ("top", "3d", "both"):
            raise ValueError(f"view must be 'top', '3d' or 'both', not {view!r}")
        fig = Figure(figsize=(13, 6) if mode == "both" else (7, 6.5), layout="constrained")
        if mode in ("3d", "both"):
            _three_d(fig.add_subplot(1, 2 if mode == "both" else 1, 1, projection="3d"), plan)
        if mode in ("top", "both"):
            _top(
                fig.add_subplot(1, 2, 2) if mode == "both" else fig.add_subplot(),
                plan,
                occupancy,
                field,
            )
    name = (plan.scenario or {}).get("name", "")
    heading = title or f"{name} — {plan.planner}: {plan.status}, {plan.length:.1f} m".lstrip(" —")
    fig.suptitle(heading)
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
