"""The A* speed benchmark against tcod: its grids, its tcod graph and its table."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

import skyroute
from skyroute.bench import astar_bench


def test_docstring_examples() -> None:
    result = doctest.testmod(
        astar_bench, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    )
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize(("dim", "n", "fill"), [(2, 80, 0.25), (3, 20, 0.2)])
def test_random_grid_is_seeded_and_filled(dim: int, n: int, fill: float) -> None:
    a = astar_bench.random_grid(dim, n, fill, seed=4)
    b = astar_bench.random_grid(dim, n, fill, seed=4)
    assert a.shape == (n,) * dim and a.dtype == bool
    assert np.array_equal(a, b)
    assert fill <= a.mean() < fill + 0.1
    assert not a[(0,) * dim] and not a[(n - 1,) * dim]


@pytest.mark.parametrize("corner_cutting", [True, False])
@pytest.mark.parametrize("dim", [2, 3])
def test_tcod_graph_matches_skyroute(dim: int, corner_cutting: bool) -> None:
    """tcod with the scaled costs and the same corner rule finds a path of the same exact
    length as skyroute's optimum (within the rounding of the scaled costs)."""
    import tcod.path

    occ = astar_bench.random_grid(dim, 40 if dim == 2 else 14, 0.25, seed=9)
    start, goal = (0,) * dim, tuple(s - 1 for s in occ.shape)
    plan = skyroute.astar(occ, start, goal, corner_cutting=corner_cutting)
    pf = tcod.path.Pathfinder(astar_bench.tcod_graph(occ, corner_cutting))
    pf.add_root(start)
    path = pf.path_to(goal)
    assert tuple(path[-1]) == goal
    assert not occ[tuple(np.asarray(path).T)].any()
    if not corner_cutting:
        # Every diagonal step of tcod's path passes skyroute's corner rule.
        for a, b in zip(path[:-1], path[1:], strict=True):
            for e in np.ndindex(*([2] * dim)):
                cell = tuple(int(a[k] + e[k] * (b[k] - a[k])) for k in range(dim))
                assert not occ[cell]
    assert plan.status == "exact"
    length = astar_bench.exact_length(path)
    assert plan.length <= length + 1e-9
    assert length <= plan.length * (1 + 1e-3)


def test_exact_length() -> None:
    assert astar_bench.exact_length([[0, 0], [1, 1], [2, 1]]) == pytest.approx(1 + 2**0.5)
    assert astar_bench.exact_length([[0, 0, 0], [1, 1, 1]]) == pytest.approx(3**0.5)
    assert astar_bench.exact_length([[3, 3]]) == 0.0


def test_main_prints_the_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert astar_bench.main(["--quick", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "skyroute ms" in out and "tcod ms" in out
    assert out.count("corner cutting") == 4  # two grids x two modes
