"""Online planning: :class:`Session`, fed by point clouds and depth images as the UAV
flies, answering :meth:`Session.replan` with a :class:`~skyroute.Plan` from where the UAV
is to the goal on what it has seen (``docs/session.md``).

The map is a sparse log-odds occupancy map (OctoMap's update: points mark their cells
occupied, the rays to them mark cells free, so obstacles that move away clear), with an
incrementally updated distance field; a replan keeps the last path while it is clear and
searches (A*, on a window around the UAV) only when it must, within its deadline.

>>> import numpy as np, skyroute
>>> scn = skyroute.loads_scenario('''
... [world]
... bounds = [[0, 40], [0, 20], [0, 10]]
... [mission]
... start = [2, 10, 5]
... goal = [38, 10, 5]
... ''')
>>> s = skyroute.Session(scn)
>>> wall = np.array([[20.5, y + 0.5, z + 0.5] for y in range(4, 17) for z in range(10)])
>>> s.insert_points(wall, origin=[2, 10, 5], max_range=30)
>>> plan = s.replan([2, 10, 5])
>>> plan.status, s.status, 36 < plan.length < 40
('exact', 'tracking', True)
>>> float(s.clearance([[20.5, 10.5, 5.5]])[0])
0.0
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from skyroute import _core
from skyroute.plan import Plan
from skyroute.scenario import Scenario, load_scenario

__all__ = ["SESSION_STATUSES", "Session", "intrinsics_from_fov", "look_along"]

#: Every value of :attr:`Session.status`.
SESSION_STATUSES = (
    "idle",
    "tracking",
    "reached",
    "goal_blocked",
    "unreachable",
    "start_blocked",
    "timeout",
)


def look_along(position: Sequence[float], forward: Sequence[float]) -> npt.NDArray[np.float64]:
    """The 4 x 4 camera-to-world pose of a level camera at ``position`` looking along
    ``forward`` (optical frame: x right, y down, z forward).

    >>> look_along([0, 0, 5], [1, 0, 0])[:3, 2].tolist()  # the optical axis
    [1.0, 0.0, 0.0]
    """
    z = np.asarray(forward, dtype=np.float64)
    n = float(np.linalg.norm(z))
    if not (np.isfinite(n) and n > 0):
        raise ValueError(f"forward = {list(forward)}: must be a non-zero finite vector")
    z = z / n
    up = np.array([0.0, 1.0, 0.0]) if abs(z[2]) > 0.999 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = x, y, z
    m[:3, 3] = np.asarray(position, dtype=np.float64)
    return m


def intrinsics_from_fov(
    width: int, height: int, hfov_deg: float, vfov_deg: float
) -> tuple[float, float, float, float]:
    """``(fx, fy, cx, cy)`` of a ``width`` x ``height`` image spanning ``hfov_deg`` x
    ``vfov_deg``, principal point at the centre.

    >>> [round(v, 3) for v in intrinsics_from_fov(160, 120, 90, 60)]
    [80.0, 103.923, 80.0, 60.0]
    """
    fx = width / 2 / np.tan(np.radians(hfov_deg) / 2)
    fy = height / 2 / np.tan(np.radians(vfov_deg) / 2)
    return float(fx), float(fy), width / 2, height / 2


class Session:
    """An online planning session over ``scenario``'s bounds, UAV (its inflation and
    sensor range) and goal. Nothing is known at first: the scenario's obstacles are the
    truth a simulator renders, not prior knowledge.

    Keyword arguments are the session's parameters (``docs/session.md``):
    ``resolution_m``, ``sensor_range_m``, ``window_m``, ``deadline_s`` (default 0.05),
    ``max_expansions``, ``improve_every`` (10), ``hysteresis`` (0.05),
    ``hysteresis_m`` (1.0), ``goal_tolerance_m``, ``max_distance_m`` (4.0),
    ``max_blocks`` (20000), ``keep_radius_m``, ``defer_field`` (False: each insert
    updates the distance field; True: the next replan or :meth:`clearance` does, once
    for all the scans since), ``mode`` (``"astar"``: fly the window A*; ``"hybrid"``:
    the hybrid planner's potential field with A* escapes). An unknown name is a
    :class:`~skyroute.ParameterError`.
    """

    def __init__(self, scenario: Scenario | str, **params: Any) -> None:
        scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        self.scenario = scn
        self._s = _core.Session(scn, params or None)

    def insert_points(
        self,
        points: npt.ArrayLike,
        origin: npt.ArrayLike,
        max_range: float | None = None,
    ) -> None:
        """Inserts an ``(N, 3)`` array of points in the world frame measured from the
        sensor at ``origin``; rays longer than ``max_range`` (default: the sensor range)
        only clear up to it. A NaN names ``points[i]``; an origin outside the bounds
        names ``origin`` (:class:`~skyroute.InvalidValueError`); a wrong shape is a
        :class:`~skyroute.ShapeError` naming ``points``."""
        self._s.insert_points(_array(points), _point(origin), max_range)

    def insert_depth(
        self,
        depth: npt.NDArray[Any],
        pose: npt.ArrayLike,
        fx: float,
        fy: float,
        cx: float,
        cy: float,
        max_range: float | None = None,
    ) -> None:
        """Inserts an ``(H, W)`` float32/float64 depth image (metres along the optical
        axis; 0 or NaN: no measurement; inf or beyond ``max_range``: no return) taken
        from ``pose``, a 4 x 4 camera-to-world matrix (:func:`look_along`), with pinhole
        intrinsics in pixels (:func:`intrinsics_from_fov`). Errors name the argument:
        ``depth`` (dtype, shape), ``pose`` (not a rotation, outside the bounds), ``fx``,
        ``fy`` (<= 0), ``cx``, ``cy``, ``max_range``."""
        self._s.insert_depth(depth, np.asarray(pose, dtype=np.float64), fx, fy, cx, cy, max_range)

    def replan(self, position: Sequence[float], velocity: Sequence[float] | None = None) -> Plan:
        """The plan from ``position`` to the goal on what is known (see
        :attr:`status` for what it means): status ``exact`` (to the goal),
        ``approximate`` (to the nearest clear or reachable point), ``timeout`` (the
        best path so far, within ``deadline_s``) or ``infeasible``."""
        vel = None if velocity is None else _point(velocity)
        return Plan(self._s.replan(_point(position), vel), scenario=None)

    def clearance(self, points: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The known map's clearance at each point of an ``(N, 3)`` array: the distance
        to the centre of the nearest occupied cell, capped at ``max_distance_m``."""
        return self._s.clearance(_array(points))

    def update_field(self) -> None:
        """Brings the distance field up to date now (with ``defer_field=True``, inserts
        leave it to the next replan or clearance query)."""
        self._s.update_field()

    def set_goal(self, goal: npt.ArrayLike) -> None:
        """Sets a new goal (the kept path is dropped)."""
        self._s.set_goal(_point(goal))

    @property
    def status(self) -> str:
        """The last replan's status, one of :data:`SESSION_STATUSES`: ``tracking`` (a
        path to the goal), ``reached``, ``goal_blocked`` (the goal is inside a known
        obstacle's clearance: the path ends at the nearest clear point),
        ``unreachable`` (no path: it ends at the nearest reachable point; the answer
        stands, with no new search, until the map changes), ``start_blocked`` (the UAV
        is inside a newly seen obstacle's clearance: the path leaves it), ``timeout``."""
        return self._s.status

    def occupied(self) -> npt.NDArray[np.float64]:
        """The centres of the occupied cells, an ``(N, 3)`` array."""
        return self._s.occupied()

    def stats(self) -> Mapping[str, Any]:
        """Counters (replans, searches, kept, adopted, expansions, scans, points) and
        sizes (map_version, blocks, memory_bytes, resolution_m, clear_m)."""
        return self._s.stats()


def _array(points: npt.ArrayLike) -> Any:
    """``points`` as a float array when it is a list; arrays pass as they are (their
    dtype and shape are checked by the core, which names the argument)."""
    if isinstance(points, np.ndarray):
        return points
    return np.asarray(points, dtype=np.float64)


def _point(p: npt.ArrayLike) -> list[float]:
    """A point argument as a list of floats (its length is checked by the core)."""
    return [float(v) for v in np.asarray(p, dtype=np.float64).ravel()]
