"""``skyroute.astar(..., algorithm="jps")``: Jump Point Search through the Python API."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import skyroute


def _valid(occ: np.ndarray, path: np.ndarray, corner_cutting: bool) -> float:
    """Checks the path's moves against the grid and returns its length."""
    cells = path.astype(int)
    assert not occ[tuple(cells.T)].any()
    length = 0.0
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        d = b - a
        assert np.abs(d).max() == 1
        if d[0] and d[1]:
            if not corner_cutting:
                assert not occ[b[0], a[1]] and not occ[a[0], b[1]]
            length += math.sqrt(2.0)
        else:
            length += 1.0
    return length


@pytest.mark.parametrize("corner_cutting", [False, True])
@pytest.mark.parametrize("fill", [0.1, 0.3, 0.45])
def test_jps_matches_astar(fill: float, corner_cutting: bool) -> None:
    rng = np.random.default_rng(int(fill * 100) + corner_cutting)
    for _ in range(10):
        occ = rng.random((40, 30)) < fill
        start, goal = (0, 0), (39, 29)
        occ[start] = occ[goal] = False
        a = skyroute.astar(occ, start, goal, corner_cutting=corner_cutting)
        j = skyroute.astar(occ, start, goal, corner_cutting=corner_cutting, algorithm="jps")
        assert j.status == a.status
        if a.status == "exact":
            assert j.length == pytest.approx(a.length, rel=1e-9)
            assert j.path[0].tolist() == [0.0, 0.0] and j.path[-1].tolist() == [39.0, 29.0]
            assert _valid(occ, j.path, corner_cutting) == pytest.approx(a.length, rel=1e-9)


def test_jps_default_is_astar_and_budget() -> None:
    occ = np.zeros((50, 50), dtype=bool)
    occ[25, 5:] = True
    a = skyroute.astar(occ, (0, 49), (49, 49))
    d = skyroute.astar(occ, (0, 49), (49, 49), algorithm="astar")
    j = skyroute.astar(occ, (0, 49), (49, 49), algorithm="jps")
    assert a.length == d.length == pytest.approx(j.length)
    assert j.stats["expansions"] < a.stats["expansions"]
    t = skyroute.astar(occ, (0, 49), (49, 49), algorithm="jps", max_expansions=1)
    assert t.status == "timeout"
    occ[:, 20] = True
    n = skyroute.astar(occ, (0, 0), (49, 49), algorithm="jps")
    assert n.status == "infeasible"


def test_jps_bad_algorithm_names_the_field_and_3d_runs_3d_jps() -> None:
    occ = np.zeros((5, 5), dtype=bool)
    with pytest.raises(skyroute.InvalidValueError, match="algorithm"):
        skyroute.astar(occ, (0, 0), (4, 4), algorithm="dijkstra")
    plan = skyroute.astar(np.zeros((4, 4, 4), dtype=bool), (0, 0, 0), (3, 3, 3), algorithm="jps")
    assert plan.planner == "jps" and plan.status == "exact"
    assert plan.length == pytest.approx(3 * math.sqrt(3), rel=1e-12)


def test_jps_matches_the_published_optimal_2d(movingai_dir: Path) -> None:
    grid = skyroute.load_movingai(movingai_dir / "2d" / "Berlin_0_256.map")
    problems = skyroute.load_movingai_scenarios(movingai_dir / "2d" / "Berlin_0_256.map.scen")
    for p in problems[:: max(1, len(problems) // 25)]:
        plan = skyroute.astar(grid, p.start, p.goal, algorithm="jps")
        assert plan.status == "exact", p
        assert math.isclose(plan.length, p.optimal, rel_tol=1e-5, abs_tol=1e-4), p
