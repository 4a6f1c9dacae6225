"""Plots write non-empty PNGs on the Agg backend, for 2D, 3D and grid plans."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

import skyroute
from skyroute.plot import plot_plan

matplotlib.use("Agg")

ALL_SHAPES_3D = """
name = "all-shapes"
[world]
bounds = [[0, 60], [0, 60], [0, 40]]
[[world.obstacles]]
kind = "hemisphere"
center = [20, 25, 0]
radius = 8
[[world.obstacles]]
kind = "sphere"
center = [45, 30, 20]
radius = 5
[[world.obstacles]]
kind = "cylinder"
center = [40, 12]
radius = 4
height = 30
[[world.obstacles]]
kind = "box"
min = [30, 40, 0]
max = [36, 50, 25]
[[world.obstacles]]
kind = "polygon"
vertices = [[5, 40], [15, 40], [10, 52]]
height = 20
[[world.obstacles]]
kind = "circle"
center = [52, 52]
radius = 3
[[world.threats]]
kind = "radar"
center = [45, 45, 0]
radius = 15
[[world.threats]]
kind = "sam"
center = [15, 10]
radius = 8
[mission]
start = [1, 1, 1]
goal = [58, 30, 10]
"""


def _png(path: Path) -> None:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_2d_plan(paper_2d: skyroute.Scenario, tmp_path: Path) -> None:
    fig = plot_plan(skyroute.plan(paper_2d), path=tmp_path / "p.png")
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    _png(tmp_path / "p.png")


def test_3d_plan_with_every_shape(tmp_path: Path) -> None:
    plan = skyroute.plan(skyroute.loads_scenario(ALL_SHAPES_3D))
    plan.events.append({"step": 3, "kind": "local_minimum", "position": [10.0, 10.0, 5.0]})
    for view, n_axes in (("both", 2), ("3d", 1), ("top", 1)):
        out = tmp_path / f"{view}.png"
        fig = plot_plan(plan, path=out, view=view)
        assert len(fig.axes) == n_axes
        _png(out)
    with pytest.raises(ValueError, match="view"):
        plot_plan(plan, view="side")


def test_into_given_axes(paper_2d: skyroute.Scenario, tmp_path: Path) -> None:
    fig = Figure()
    ax = fig.add_subplot()
    assert plot_plan(skyroute.plan(paper_2d), ax=ax) is fig
    fig.savefig(tmp_path / "ax.png")
    _png(tmp_path / "ax.png")


def test_field_hook(paper_2d: skyroute.Scenario, tmp_path: Path) -> None:
    plan = skyroute.plan(paper_2d)
    x = np.linspace(0, 120, 25)
    y = np.linspace(0, 120, 25)
    xx, yy = np.meshgrid(x, y)
    value = np.hypot(xx - 100, yy - 100)
    plot_plan(plan, path=tmp_path / "value.png", field={"x": x, "y": y, "value": value})
    _png(tmp_path / "value.png")
    u, v = -(xx - 100), -(yy - 100)
    plot_plan(plan, path=tmp_path / "force.png", field={"x": x, "y": y, "u": u, "v": v})
    _png(tmp_path / "force.png")
    calls = []
    plot_plan(plan, field=lambda ax, p: calls.append((ax, p)))
    assert len(calls) == 1 and calls[0][1] is plan


def test_grid_plan_with_occupancy(tmp_path: Path) -> None:
    occ = np.zeros((30, 20), dtype=bool)
    occ[15, :15] = True
    plan = skyroute.astar(occ, (0, 0), (29, 0))
    plot_plan(plan, path=tmp_path / "grid.png", occupancy=occ)
    _png(tmp_path / "grid.png")


def test_plan_read_back_from_json(paper_3d: skyroute.Scenario, tmp_path: Path) -> None:
    plan = skyroute.Plan.from_json(skyroute.plan(paper_3d).to_json())
    plot_plan(plan, path=tmp_path / "back.png")
    _png(tmp_path / "back.png")


def test_empty_plan(tmp_path: Path) -> None:
    plan = skyroute.Plan.from_dict({"status": "infeasible", "planner": "astar", "path": []})
    plot_plan(plan, path=tmp_path / "empty.png")
    assert (tmp_path / "empty.png").stat().st_size > 0
