"""``skyroute.GridSearcher``: a grid converted once for many searches; any numeric dtype in
C or Fortran order, per-cell costs, ``search_many`` in order, ``algorithm="auto"``, and
typed errors naming the argument."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import skyroute


def _random_occ(shape: tuple[int, ...], fill: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    occ = rng.random(shape) < fill
    occ[(0,) * len(shape)] = False
    occ[tuple(s - 1 for s in shape)] = False
    return occ


@pytest.mark.parametrize(
    "dtype", [bool, np.uint8, np.int8, np.int16, np.uint32, np.int64, np.float32, np.float64]
)
@pytest.mark.parametrize("order", ["C", "F"])
def test_any_dtype_and_order_gives_the_same_plan(dtype: type, order: str) -> None:
    occ = _random_occ((30, 20), 0.3, 1)
    ref = skyroute.GridSearcher(occ).search((0, 0), (29, 19), algorithm="astar")
    arr = np.asarray(occ.astype(dtype) * 3, order=order)
    plan = skyroute.GridSearcher(arr).search((0, 0), (29, 19), algorithm="astar")
    assert plan.status == ref.status
    assert plan.length == pytest.approx(ref.length, rel=1e-12)
    assert plan.cells is not None and plan.cells.dtype == np.int64
    assert np.array_equal(plan.cells, plan.path.astype(np.int64))
    for c in plan.cells:
        assert not occ[tuple(c)]


def test_strided_views_and_3d_fortran() -> None:
    occ = _random_occ((16, 12, 10), 0.25, 2)
    ref = skyroute.GridSearcher(occ).search((0, 0, 0), (15, 11, 9), algorithm="astar")
    f = skyroute.GridSearcher(np.asfortranarray(occ)).search((0, 0, 0), (15, 11, 9), "astar")
    assert f.length == pytest.approx(ref.length, rel=1e-12)
    big = np.ones((32, 12, 10), dtype=bool)
    big[::2] = occ
    view = skyroute.GridSearcher(big[::2]).search((0, 0, 0), (15, 11, 9), "astar")
    assert view.length == pytest.approx(ref.length, rel=1e-12)


def test_auto_picks_jps_in_2d_with_the_astar_cost() -> None:
    occ = _random_occ((60, 60), 0.3, 3)
    s = skyroute.GridSearcher(occ)
    assert s.resolve("auto") == "jps" and s.uniform
    a, j = s.search((0, 0), (59, 59), "astar"), s.search((0, 0), (59, 59))
    assert j.planner == "jps" and a.planner == "astar"
    assert a.status == j.status
    if a.ok:
        assert j.length == pytest.approx(a.length, rel=1e-9)


def test_search_many_is_in_order_and_equals_search() -> None:
    occ = _random_occ((50, 40), 0.25, 4)
    s = skyroute.GridSearcher(occ)
    rng = np.random.default_rng(5)
    free = np.argwhere(~occ)
    pairs = [(tuple(free[i]), tuple(free[j])) for i, j in rng.integers(0, len(free), (40, 2))]
    one = [s.search(a, b, "astar") for a, b in pairs]
    many = s.search_many(pairs, "astar")
    assert len(many) == len(pairs)
    for p, q, (a, b) in zip(one, many, pairs, strict=True):
        assert p.status == q.status
        assert q.cells is not None and tuple(q.cells[0]) == tuple(a)
        if p.ok:
            assert tuple(q.cells[-1]) == tuple(b)
            assert q.length == pytest.approx(p.length, rel=1e-12)
    assert s.search_many([], "astar") == []
    assert len(s.search_many(pairs[:3], threads=1)) == 3


def test_costs_are_tcod_multipliers() -> None:
    occ = np.zeros((5, 3), dtype=bool)
    costs = np.ones((5, 3))
    costs[1:4, 0] = 10.0  # an expensive row: the path goes around it
    s = skyroute.GridSearcher(occ, costs=costs)
    assert not s.uniform and s.resolve("auto") == "astar"
    p = s.search((0, 0), (4, 0))
    assert p.ok and all(c[1] >= 1 for c in p.cells[1:-1])
    assert p.stats["search_cost"] == pytest.approx(2 * math.sqrt(2) + 2)
    flat = skyroute.GridSearcher(occ, costs=np.full((5, 3), 1, dtype=np.int32))
    assert flat.uniform and flat.resolve() == "jps"
    assert flat.search((0, 0), (4, 0)).stats["search_cost"] == pytest.approx(4.0)
    twice = skyroute.GridSearcher(occ, costs=np.full((5, 3), 2.0))
    assert twice.search((0, 0), (4, 0)).stats["search_cost"] == pytest.approx(8.0)
    with pytest.raises(skyroute.InvalidValueError, match="needs uniform costs"):
        s.search((0, 0), (4, 0), "jps")


@pytest.mark.parametrize(
    ("costs", "err"),
    [
        (np.ones((4, 3)), skyroute.ShapeError),
        (np.ones((5,)), skyroute.ShapeError),
        (np.full((5, 3), 0.5), skyroute.InvalidValueError),
        (np.full((5, 3), np.nan), skyroute.InvalidValueError),
        (np.full((5, 3), np.inf), skyroute.InvalidValueError),
        (np.zeros((5, 3), dtype=np.int64), skyroute.InvalidValueError),
        (np.full((5, 3), "x"), skyroute.ShapeError),
        ("costs", skyroute.ShapeError),
    ],
)
def test_bad_costs_name_the_argument(costs: object, err: type) -> None:
    with pytest.raises(err) as e:
        skyroute.GridSearcher(np.zeros((5, 3), dtype=bool), costs=costs)  # type: ignore[arg-type]
    assert e.value.field == "costs"


def test_bad_endpoints_and_algorithm_name_the_argument() -> None:
    s = skyroute.GridSearcher(np.zeros((6, 6), dtype=np.uint8))
    with pytest.raises(skyroute.EndpointError, match="start"):
        s.search((-1, 0), (5, 5))
    with pytest.raises(skyroute.EndpointError, match="goal"):
        s.search((0, 0), (6, 5))
    with pytest.raises(TypeError, match="^start"):
        s.search((0.5, 0), (5, 5))  # type: ignore[arg-type]
    with pytest.raises(skyroute.InvalidValueError) as e:
        s.search((0, 0), (5, 5), algorithm="bfs")
    assert e.value.field == "algorithm"
    with pytest.raises(skyroute.EndpointError) as e2:
        s.search_many([((0, 0), (5, 5)), ((0, 0), (9, 9))])
    assert e2.value.field == "pairs[1].goal"
    with pytest.raises(skyroute.ShapeError) as e3:
        s.search_many([((0, 0), (5, 5), (1, 1))])  # type: ignore[list-item]
    assert e3.value.field == "pairs[0]"
    with pytest.raises(skyroute.ShapeError) as e4:
        skyroute.GridSearcher(np.zeros((4, 4), dtype=complex))
    assert e4.value.field == "occupancy"


def test_memory_is_checked_before_the_array_is_read() -> None:
    view = np.broadcast_to(np.zeros(1, dtype=bool), (2**20, 2**20))
    with pytest.raises(skyroute.MemoryBudgetError) as e:
        skyroute.GridSearcher(view)
    assert e.value.field == "occupancy"
    with pytest.raises(skyroute.MemoryBudgetError):
        skyroute.GridSearcher(np.zeros((100, 100), dtype=bool), max_memory_mb=0.01)


def test_astar_is_a_one_shot_searcher(movingai_dir: Path) -> None:
    grid = skyroute.load_movingai(movingai_dir / "3d" / "Simple.3dmap")
    probs = skyroute.load_movingai_scenarios(movingai_dir / "3d" / "Simple.3dmap.3dscen")[::500]
    s = skyroute.GridSearcher(grid)
    for p in probs:
        a = skyroute.astar(grid, p.start, p.goal)
        b = s.search(p.start, p.goal)
        assert a.ok and b.ok
        assert a.length == pytest.approx(p.optimal, abs=1e-6)
        assert b.length == pytest.approx(p.optimal, abs=1e-6)


def test_jps_in_3d_matches_astar_under_both_corner_rules() -> None:
    # 3D Jump Point Search by name: A*'s optimal length on random 3D grids, both corner
    # rules; "auto" stays A* in 3D (JPS measured slower there, docs/planners/grid_search.md).
    for seed in range(6):
        occ = _random_occ((14, 11, 9), 0.3, 40 + seed)
        occ[0, 0, 0] = occ[13, 10, 8] = False
        for cut in (False, True):
            s = skyroute.GridSearcher(occ, corner_cutting=cut)
            assert s.resolve("auto") == "astar" and s.resolve("jps") == "jps"
            a = s.search((0, 0, 0), (13, 10, 8), "astar")
            j = s.search((0, 0, 0), (13, 10, 8), "jps")
            assert j.planner == "jps" and a.status == j.status
            if a.ok:
                assert j.length == pytest.approx(a.length, rel=1e-9)
                steps = np.abs(np.diff(j.cells, axis=0))
                assert steps.max() == 1 and steps.sum(axis=1).min() >= 1
                assert not occ[tuple(j.cells.T)].any()
            many = s.search_many([((0, 0, 0), (13, 10, 8))] * 3, algorithm="jps")
            assert [p.length for p in many] == [j.length] * 3
