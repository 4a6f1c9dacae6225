"""The force field of a potential-field planner, sampled on a grid for plots
(``skyroute plan --plot plan.png --field``): a quiver of the unit step directions under
the path.

>>> import skyroute
>>> scn = skyroute.load_scenario(skyroute.scenario_path("paper-2d"))
>>> layer = force_field_layer(scn, "apf_improved", n=8)
>>> layer["u"].shape
(8, 8)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skyroute import _core
from skyroute.scenario import Scenario

__all__ = ["force_field_layer", "sample_field"]

APF_PLANNERS = ("apf_classic", "apf_improved", "apf3d_planes", "hybrid")


def sample_field(
    scenario: Scenario, planner: str, points: Any, **params: Any
) -> np.ndarray[Any, np.dtype[np.float64]]:
    """``(N, 5)`` rows ``dx, dy, dz, |F|, |F_att|`` of ``planner``'s field at ``points``."""
    pts = np.asarray(points, dtype=float).reshape(-1, np.shape(points)[-1]).tolist()
    return np.asarray(_core.apf_field(scenario, planner, params, pts), dtype=float).reshape(-1, 5)


def force_field_layer(
    scenario: Scenario, planner: str, n: int = 28, **params: Any
) -> dict[str, Any] | None:
    """A 2D field layer for :func:`skyroute.plot.plot_plan`: an ``n x n`` quiver over the
    world's bounds. ``None`` for a planner without a field (``astar``, ``theta_star``)."""
    if planner not in APF_PLANNERS or scenario.dim != 2:
        return None
    (x0, x1), (y0, y1) = scenario.bounds[0], scenario.bounds[1]
    xs = np.linspace(x0, x1, n)
    ys = np.linspace(y0, y1, n)
    gx, gy = np.meshgrid(xs, ys)
    rows = sample_field(scenario, planner, np.stack([gx.ravel(), gy.ravel()], axis=1), **params)
    u = rows[:, 0].reshape(n, n)
    v = rows[:, 1].reshape(n, n)
    return {"x": xs, "y": ys, "u": u, "v": v, "force": rows[:, 3].reshape(n, n)}
