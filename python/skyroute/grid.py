"""Occupancy grids and the MovingAI benchmark files, and grid search on a bare grid:
:class:`GridSearcher` (a grid converted once for many queries) and :func:`astar` (one
query).

An occupancy grid is a numpy array indexed ``[x, y]`` or ``[x, y, z]``; non-zero (True)
is blocked. Cell ``(x, y)`` of a MovingAI map is element ``[x, y]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from skyroute import _core
from skyroute.plan import Plan

__all__ = [
    "Grid",
    "GridSearcher",
    "MovingAIProblem",
    "astar",
    "load_movingai",
    "load_movingai_scenarios",
]


@dataclass(frozen=True)
class Grid:
    """A 2D or 3D occupancy grid (``occupancy[x, y(, z)]``, True = blocked)."""

    occupancy: npt.NDArray[np.bool_]
    source: str | None = None

    @property
    def dim(self) -> int:
        """2 or 3."""
        return int(self.occupancy.ndim)

    @property
    def shape(self) -> tuple[int, ...]:
        """Cells per axis, ``(nx, ny)`` or ``(nx, ny, nz)``."""
        return tuple(int(n) for n in self.occupancy.shape)

    def blocked(self, cell: Sequence[int]) -> bool:
        """True when ``cell`` is blocked."""
        return bool(self.occupancy[tuple(cell)])

    def __repr__(self) -> str:
        frac = float(self.occupancy.mean()) if self.occupancy.size else 0.0
        return f"Grid(shape={self.shape}, blocked={frac:.1%}, source={self.source!r})"


@dataclass(frozen=True)
class MovingAIProblem:
    """One benchmark problem: start and goal cells and the optimal path length."""

    start: tuple[int, ...]
    goal: tuple[int, ...]
    optimal: float
    bucket: int = 0


def load_movingai(path: str | Path, *, max_memory_mb: float | None = None) -> Grid:
    """Loads a MovingAI ``.map`` (2D) or ``.3dmap`` (3D) file.

    The header is checked against the file's size, and the grid it asks for against
    ``max_memory_mb`` (default: a quarter of the machine's physical memory), before
    anything is allocated: a corrupt or oversized file raises
    :class:`skyroute.ScenarioSyntaxError`, :class:`skyroute.MemoryBudgetError` or
    :class:`skyroute.FileError`.

    >>> import pathlib, tempfile, skyroute
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "tiny.map"
    >>> _ = p.write_text("type octile\\nheight 2\\nwidth 3\\nmap\\n.@.\\n...\\n")
    >>> g = skyroute.load_movingai(p)
    >>> g.shape, bool(g.occupancy[1, 0]), bool(g.occupancy[1, 1])
    ((3, 2), True, False)
    """
    p = Path(path)
    return Grid(_core.load_movingai(p, max_memory_mb=max_memory_mb), source=str(p))


def load_movingai_scenarios(path: str | Path) -> list[MovingAIProblem]:
    """Loads a MovingAI ``.scen`` (2D) or ``.3dscen`` (3D) file.

    >>> import pathlib, tempfile, skyroute
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "tiny.map.scen"
    >>> _ = p.write_text("version 1\\n0\\ttiny.map\\t3\\t2\\t0\\t0\\t2\\t1\\t2.41421356\\n")
    >>> problems = skyroute.load_movingai_scenarios(p)
    >>> problems[0].start, problems[0].goal, round(problems[0].optimal, 3)
    ((0, 0), (2, 1), 2.414)
    """
    return [
        MovingAIProblem(
            start=tuple(d["start"]),
            goal=tuple(d["goal"]),
            optimal=float(d["optimal"]),
            bucket=int(d["bucket"]),
        )
        for d in _core.load_movingai_scenarios(Path(path))
    ]


class GridSearcher:
    """A grid converted once for many searches, with its search buffers kept between them.

    ``occupancy`` is a :class:`Grid` or a 2D/3D numpy array of any bool, integer or float
    dtype indexed ``[x, y(, z)]`` (non-zero = blocked), in C or Fortran order (read in its
    own memory order, with no per-search copy; any other layout is made contiguous
    once). ``corner_cutting`` is the corner rule of every search: without it (MovingAI's
    rule) a diagonal move needs every cell of the box it spans free.

    ``costs``, optional, is an array of the occupancy's shape of per-cell multipliers
    >= 1, the convention tcod's users know: a move into a cell costs its length (1,
    sqrt2, sqrt3) times the cell's multiplier (the search's cost is
    ``plan.stats["search_cost"]``, ``plan.length`` stays the path's length). Jump Point
    Search runs only where the costs are uniform.

    Everything is checked before the array is read: a ``costs`` array of another shape
    raises :class:`skyroute.ShapeError`, a multiplier below 1 or not finite
    :class:`skyroute.InvalidValueError` naming ``costs`` and the cell, and a grid whose
    map, costs and search buffers need more than ``max_memory_mb`` (default: a quarter of
    the physical memory) :class:`skyroute.MemoryBudgetError`.

    >>> import numpy as np, skyroute
    >>> occ = np.zeros((10, 10), dtype=np.uint8); occ[5, :8] = 1
    >>> s = skyroute.GridSearcher(occ)
    >>> plan = s.search((0, 0), (9, 0))
    >>> plan.status, plan.planner, plan.cells[0].tolist(), plan.cells[-1].tolist()
    ('exact', 'jps', [0, 0], [9, 0])
    >>> [p.status for p in s.search_many([((0, 0), (9, 0)), ((0, 0), (0, 9))])]
    ['exact', 'exact']
    """

    def __init__(
        self,
        occupancy: npt.ArrayLike | Grid,
        corner_cutting: bool = False,
        costs: npt.ArrayLike | None = None,
        *,
        max_memory_mb: float | None = None,
    ) -> None:
        occ = occupancy.occupancy if isinstance(occupancy, Grid) else occupancy
        self._inner = _core.GridSearcher(
            occ, corner_cutting=corner_cutting, costs=costs, max_memory_mb=max_memory_mb
        )

    @property
    def shape(self) -> tuple[int, ...]:
        """Cells per axis."""
        return tuple(self._inner.shape)

    @property
    def corner_cutting(self) -> bool:
        """The corner rule of every search."""
        return self._inner.corner_cutting

    @property
    def uniform(self) -> bool:
        """True when every move costs its length times one multiplier (no costs, or all
        equal): Jump Point Search applies."""
        return self._inner.uniform

    def resolve(self, algorithm: str = "auto") -> str:
        """The algorithm ``algorithm`` runs on this grid: ``"jps"`` or ``"astar"``."""
        return self._inner.resolve(algorithm)

    def search(
        self,
        start: Sequence[int],
        goal: Sequence[int],
        algorithm: str = "auto",
        *,
        heuristic_weight: float = 1.0,
        max_expansions: int | None = None,
        deadline_s: float | None = None,
    ) -> Plan:
        """One search from ``start`` to ``goal`` (cell indices).

        ``algorithm``: ``"auto"`` (Jump Point Search where it applies: uniform costs;
        A* elsewhere), ``"astar"`` or ``"jps"``; every one returns an optimal path (with
        ``heuristic_weight`` 1). The plan's ``path`` is the cell-by-cell path as floats,
        ``cells`` the same as integer indices, ``stats["expansions"]`` the nodes (JPS:
        jump points) expanded. ``length`` is the path's length; with ``costs``, the
        search's cost (length times multipliers) is ``stats["search_cost"]``.
        A budget that runs out gives status ``"timeout"``; no path, ``"infeasible"``.
        An unknown ``algorithm`` raises :class:`skyroute.InvalidValueError`; a start or
        goal of the wrong type TypeError, a negative or out-of-range index, or a blocked
        cell, :class:`skyroute.EndpointError`, each naming the argument.
        """
        d = self._inner.search(
            start,
            goal,
            algorithm=algorithm,
            heuristic_weight=heuristic_weight,
            max_expansions=max_expansions,
            deadline_s=deadline_s,
        )
        return Plan(d)

    def search_many(
        self,
        pairs: Sequence[tuple[Sequence[int], Sequence[int]]],
        algorithm: str = "auto",
        *,
        heuristic_weight: float = 1.0,
        max_expansions: int | None = None,
        deadline_s: float | None = None,
        threads: int | None = None,
    ) -> list[Plan]:
        """Many searches, ``pairs`` of ``(start, goal)``, in parallel on all cores (at
        most ``threads`` workers, and no more than the memory budget has search buffers
        for) with the GIL released; the plans in the order of ``pairs``. Every pair is
        checked before any search runs (errors name ``pairs[i].start`` or
        ``pairs[i].goal``); a blocked endpoint raises the first such error.
        ``deadline_s`` and ``max_expansions`` bound each search."""
        return [
            Plan(d)
            for d in self._inner.search_many(
                pairs,
                algorithm=algorithm,
                heuristic_weight=heuristic_weight,
                max_expansions=max_expansions,
                deadline_s=deadline_s,
                threads=threads,
            )
        ]

    def __repr__(self) -> str:
        return (
            f"GridSearcher(shape={self.shape}, corner_cutting={self.corner_cutting}, "
            f"uniform={self.uniform})"
        )


def astar(
    occupancy: npt.ArrayLike | Grid,
    start: Sequence[int],
    goal: Sequence[int],
    *,
    corner_cutting: bool = False,
    heuristic_weight: float = 1.0,
    max_expansions: int | None = None,
    deadline_s: float | None = None,
    algorithm: str = "astar",
    max_memory_mb: float | None = None,
) -> Plan:
    """Grid A* between two cells of an occupancy grid (8-/26-connected, octile metric).

    ``occupancy`` is a :class:`Grid` or a 2D/3D numpy array of bool or uint8 indexed
    ``[x, y(, z)]`` (non-zero = blocked); ``start`` and ``goal`` are cell indices. The
    path is in cell coordinates. Without ``corner_cutting`` a diagonal move may not pass
    a blocked cell. A budget that runs out gives status ``"timeout"``; no path,
    ``"infeasible"``.

    ``algorithm="jps"`` runs Jump Point Search (2D, and 26-connected 3D with canonical
    ordering): the same optimal cost as
    ``"astar"`` (ties may pick another path of equal length), the full cell-by-cell path,
    usually far faster on open grids; ``expansions`` then counts jump points.

    Arguments are checked before the array is converted: ``start`` or ``goal`` of the
    wrong type raise TypeError naming the argument, indices outside the array an
    :class:`skyroute.EndpointError`, and an array whose search would need more than
    ``max_memory_mb`` (default: a quarter of the physical memory) a
    :class:`skyroute.MemoryBudgetError`.

    >>> import numpy as np, skyroute
    >>> occ = np.zeros((10, 10), dtype=bool); occ[5, :8] = True
    >>> plan = skyroute.astar(occ, (0, 0), (9, 0))
    >>> plan.status, plan.path[0].tolist(), plan.path[-1].tolist()
    ('exact', [0.0, 0.0], [9.0, 0.0])
    """
    occ = occupancy.occupancy if isinstance(occupancy, Grid) else occupancy
    result: dict[str, Any] = _core.astar(
        occ,
        start,
        goal,
        corner_cutting=corner_cutting,
        heuristic_weight=heuristic_weight,
        max_expansions=max_expansions,
        deadline_s=deadline_s,
        algorithm=algorithm,
        max_memory_mb=max_memory_mb,
    )
    return Plan(result)
