"""Grid A* speed: ``skyroute.astar`` against tcod's ``Pathfinder`` on the same grids.

The grids follow the recipe of the Rust criterion bench (``crates/skyroute-core/benches``),
drawn with numpy from a seed:

- ``2d``: 1000 x 1000 cells, random circles (radius 4..16 cells) added until 25 % of the
  cells are blocked, corner to corner, 8-connected;
- ``3d``: 128^3 cells, random spheres (radius 4..16) and ground-standing cylinders
  (radius 2.4..9.6, height 20..90 % of the grid), half and half, until 20 % are blocked,
  corner to corner, 26-connected.

Both planners use the same moves. tcod has no corner rule and wants integer costs, so:

- ``corner cutting``: skyroute with ``corner_cutting=True`` against tcod's plain graph;
- ``no corner cutting``: skyroute's default (MovingAI's rule) against a tcod graph with
  one rule per move whose ``condition`` array allows the move only where every cell of
  the box it spans is free (the same rule, built with numpy);
- tcod's edge costs are the lengths 1, sqrt2, sqrt3 scaled by ``--scale`` (1000) and
  rounded; its heuristic is the admissible ``cardinal=1000, diagonal=1414, z=318``.
  tcod's path is optimal for the rounded costs; its exact length (1, sqrt2, sqrt3 per
  step) is recomputed and reported next to skyroute's.

Times are wall-clock, the best of ``--repeat`` runs: ``skyroute`` is the whole
``skyroute.astar(occupancy, ...)`` call (numpy conversion, grid preparation, search,
result); ``tcod`` is graph construction + ``Pathfinder`` + ``path_to``, and
``tcod search`` the ``path_to`` call alone. The ratio is tcod / skyroute.

On the 2D grids ``skyroute.astar(..., algorithm="jps")`` (Jump Point Search) is timed
too, the same whole call; its cost must equal A*'s (1e-9 relative), and ``jps ratio`` is
tcod / jps (``-`` on the 3D grid here; 3D JPS is
timed against A* on the Warframe maps, the ``jps3d`` part below).

``searcher ms`` times the search alone on a grid converted once
(``skyroute.GridSearcher(occ).search(..., algorithm="auto")``: JPS in 2D, A* in 3D), and
``best ratio`` is tcod's whole time over it (tcod's graph is built per run: its own
"convert once" is not a public step).

Two more parts run with ``--movingai DIR`` (default: the repository's ``data/movingai``,
when the package runs from a checkout):

- ``warframe``: every map of ``3d/`` loaded once into a ``GridSearcher``, then
  ``--problems`` seeded problems per map, each a whole ``searcher.search(...)`` call
  (Python included); median, p99 and worst time per map, and every length checked
  against the ``.3dscen`` optimum (half a unit of its last printed digit);
- ``jps3d``: per map, ``--jps-problems`` of those problems (default 3) run with
  ``algorithm="astar"`` and ``algorithm="jps"`` (3D Jump Point Search) on the same
  searcher, one after the other; the total time of each, their ratio (A* / JPS: above 1
  means JPS is faster), and both costs checked against the optimum;
- ``search_many``: the same problems of one map (``--many-map``, default
  ``Complex.3dmap``) run by ``search_many`` with ``threads=1`` and with every core, and
  the speed-up.

Run it as ``python -m skyroute.bench.astar_bench`` (``--quick`` for small grids;
``--json FILE`` writes every row).

>>> rows = run([("2d", 64, 0.25), ("3d", 16, 0.2)], repeat=1)
>>> sorted({r["mode"] for r in rows})
['corner cutting', 'no corner cutting']
>>> all(r["skyroute_length"] <= r["tcod_length"] + 1e-9 for r in rows)
True
>>> [math.isfinite(r["jps_s"]) for r in rows]
[True, True, False, False]
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import skyroute

SQRT = (0.0, 1.0, math.sqrt(2.0), math.sqrt(3.0))


def random_grid(dim: int, n: int, fill: float, seed: int) -> npt.NDArray[np.bool_]:
    """An ``n``-per-axis occupancy grid (``[x, y(, z)]``, True = blocked) of random shapes."""
    rng = np.random.default_rng(seed)
    shape = (n,) * dim
    occ = np.zeros(shape, dtype=bool)
    top = n - 1 if dim == 3 else 0
    scale = n / (1000.0 if dim == 2 else 128.0)
    corners = [np.zeros(dim), np.full(dim, n - 1.0)]
    want = int(fill * occ.size)
    blocked = 0
    while blocked < want:
        r = rng.uniform(4.0, 16.0) * scale
        c = np.array([rng.uniform(0, n), rng.uniform(0, n), rng.uniform(0, top)])[:dim]
        cyl = dim == 3 and rng.random() < 0.5
        h = 0.0
        if cyl:
            r *= 0.6
            h = rng.uniform(0.2, 0.9) * top
        if any(_shape_distance(p, c, r, h if cyl else None) <= 2.0 for p in corners):
            continue
        lo = [max(0, math.ceil(c[k] - r)) for k in range(dim)]
        hi = [min(n - 1, math.floor(c[k] + r)) for k in range(dim)]
        if cyl:
            lo[2], hi[2] = 0, min(n - 1, math.floor(h))
        if any(lo[k] > hi[k] for k in range(dim)):
            continue
        axes = np.ogrid[tuple(slice(lo[k], hi[k] + 1) for k in range(dim))]
        if dim == 2 or not cyl:
            m = sum((a - c[k]) ** 2 for k, a in enumerate(axes)) < r * r
        else:
            m = (
                ((axes[0] - c[0]) ** 2 + (axes[1] - c[1]) ** 2 < r * r)
                & (axes[2] <= h)
                & (axes[2] >= 0)
            )
        box = occ[tuple(slice(lo[k], hi[k] + 1) for k in range(dim))]
        blocked += int(np.count_nonzero(m & ~box))
        box |= m
    return occ


def _shape_distance(
    p: npt.NDArray[np.float64], c: npt.NDArray[np.float64], r: float, height: float | None
) -> float:
    """Signed distance from ``p`` to a ball/disc, or a ground cylinder of ``height``."""
    if height is None:
        return float(np.linalg.norm(p - c)) - r
    dxy = float(np.hypot(p[0] - c[0], p[1] - c[1])) - r
    dz = max(p[2] - height, -p[2])
    if dxy > 0 or dz > 0:
        return math.hypot(max(dxy, 0.0), max(dz, 0.0))
    return max(dxy, dz)


def _moves(dim: int) -> list[tuple[int, ...]]:
    return [d for d in itertools.product((-1, 0, 1), repeat=dim) if any(d)]


def _shifted_free(free: npt.NDArray[np.bool_], e: Sequence[int]) -> npt.NDArray[np.bool_]:
    """``out[p] = free[p + e]`` (False outside the grid)."""
    out = np.zeros_like(free)
    src = tuple(slice(max(k, 0), free.shape[a] + min(k, 0)) for a, k in enumerate(e))
    dst = tuple(slice(max(-k, 0), free.shape[a] + min(-k, 0)) for a, k in enumerate(e))
    out[dst] = free[src]
    return out


def tcod_graph(occ: npt.NDArray[np.bool_], corner_cutting: bool, scale: int = 1000) -> Any:
    """A tcod ``CustomGraph`` with skyroute's moves, rounded costs and corner rule."""
    import tcod.path

    dim = occ.ndim
    free = ~occ
    cost = free.astype(np.int32)
    graph = tcod.path.CustomGraph(occ.shape)
    for d in _moves(dim):
        k = sum(1 for v in d if v)
        c = round(scale * SQRT[k])
        if corner_cutting or k == 1:
            graph.add_edge(d, c, cost=cost)
        else:
            cond = free.copy()
            for e in itertools.product(*[(0, v) if v else (0,) for v in d]):
                if any(e) and tuple(e) != tuple(d):
                    cond &= _shifted_free(free, e)
            graph.add_edge(d, c, cost=cost, condition=cond.astype(np.int8))
    card, diag = round(scale * SQRT[1]), round(scale * SQRT[2])
    if dim == 3:
        graph.set_heuristic(cardinal=card, diagonal=diag, z=round(scale * SQRT[3]) - diag)
    else:
        graph.set_heuristic(cardinal=card, diagonal=diag)
    return graph


def exact_length(path: npt.ArrayLike) -> float:
    """Length of a cell path with steps of exact length 1, sqrt2, sqrt3."""
    p = np.asarray(path, dtype=np.int64)
    if len(p) < 2:
        return 0.0
    k = np.count_nonzero(np.diff(p, axis=0), axis=1)
    return float(np.sum(np.sqrt(k)))


def _best(fn: Any, repeat: int) -> tuple[float, Any]:
    best, out = math.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def bench_one(occ: npt.NDArray[np.bool_], corner_cutting: bool, repeat: int) -> dict[str, Any]:
    """Times both planners corner to corner on ``occ``."""
    import tcod.path

    start = (0,) * occ.ndim
    goal = tuple(s - 1 for s in occ.shape)
    t_sky, plan = _best(
        lambda: skyroute.astar(occ, start, goal, corner_cutting=corner_cutting), repeat
    )
    if plan.status != "exact":
        raise RuntimeError(f"skyroute.astar: status {plan.status!r} on a solvable benchmark grid")

    def tcod_all() -> tuple[float, Any]:
        pf = tcod.path.Pathfinder(tcod_graph(occ, corner_cutting))
        pf.add_root(start)
        t = time.perf_counter()
        path = pf.path_to(goal)
        return time.perf_counter() - t, path

    t_tcod, (t_search, path) = _best(tcod_all, repeat)
    searches = [tcod_all()[0] for _ in range(repeat - 1)]
    t_search = min([t_search, *searches])
    if len(path) == 0 or tuple(path[-1]) != goal:
        raise RuntimeError("tcod found no path on a solvable benchmark grid")
    t_jps, jps = math.nan, None
    if occ.ndim == 2:
        t_jps, jps = _best(
            lambda: skyroute.astar(
                occ, start, goal, corner_cutting=corner_cutting, algorithm="jps"
            ),
            repeat,
        )
        if jps.status != "exact" or not math.isclose(
            float(jps.length), float(plan.length), rel_tol=1e-9
        ):
            raise RuntimeError(
                f"skyroute.astar(algorithm='jps'): status {jps.status!r}, length "
                f"{float(jps.length)} against A*'s {float(plan.length)}"
            )
    searcher = skyroute.GridSearcher(occ, corner_cutting=corner_cutting)
    t_best, best = _best(lambda: searcher.search(start, goal), repeat)
    if best.status != "exact" or not math.isclose(
        float(best.length), float(plan.length), rel_tol=1e-9
    ):
        raise RuntimeError(
            f"GridSearcher.search: status {best.status!r}, length {float(best.length)} "
            f"against A*'s {float(plan.length)}"
        )
    return {
        "grid": "x".join(map(str, occ.shape)),
        "searcher_s": t_best,
        "searcher_algorithm": best.planner,
        "best_ratio": t_tcod / t_best,
        "blocked": float(occ.mean()),
        "mode": "corner cutting" if corner_cutting else "no corner cutting",
        "skyroute_s": t_sky,
        "tcod_s": t_tcod,
        "tcod_search_s": t_search,
        "ratio": t_tcod / t_sky,
        "ratio_search": t_search / t_sky,
        "skyroute_length": float(plan.length),
        "tcod_length": exact_length(path),
        "expansions": int(plan.stats.get("expansions", 0)),
        "jps_s": t_jps,
        "jps_ratio": t_tcod / t_jps,
        "jps_length": float(jps.length) if jps is not None else math.nan,
        "jps_expansions": int(jps.stats.get("expansions", 0)) if jps is not None else 0,
    }


def run(
    cases: Sequence[tuple[str, int, float]], repeat: int = 3, seed: int = 1
) -> list[dict[str, Any]]:
    """Benchmarks each ``(dim, n, fill)`` case in both corner modes."""
    rows = []
    for i, (dim, n, fill) in enumerate(cases):
        occ = random_grid(2 if dim == "2d" else 3, n, fill, seed + i)
        for cut in (True, False):
            rows.append(bench_one(occ, cut, repeat))
    return rows


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    head = (
        f"{'grid':>12} {'blocked':>7} {'mode':>18} {'skyroute ms':>11} {'tcod ms':>9} "
        f"{'(search)':>9} {'ratio':>7} {'(search)':>8} {'skyroute len':>13} {'tcod len':>11} "
        f"{'jps ms':>8} {'jps ratio':>9} {'searcher ms':>11} {'best ratio':>10}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['grid']:>12} {100 * r['blocked']:6.1f}% {r['mode']:>18} "
            f"{1e3 * r['skyroute_s']:11.2f} {1e3 * r['tcod_s']:9.1f} "
            f"{1e3 * r['tcod_search_s']:9.1f} "
            f"{r['ratio']:6.1f}x {r['ratio_search']:7.1f}x "
            f"{r['skyroute_length']:13.4f} {r['tcod_length']:11.4f} "
            + (
                f"{1e3 * r['jps_s']:8.2f} {r['jps_ratio']:8.1f}x"
                if math.isfinite(r["jps_s"])
                else f"{'-':>8} {'-':>9}"
            )
            + f" {1e3 * r['searcher_s']:11.3f} {r['best_ratio']:9.1f}x"
        )
    return "\n".join(lines)


def default_movingai() -> Path | None:
    """The repository's ``data/movingai`` when the package runs from a checkout."""
    d = Path(__file__).resolve().parents[3] / "data" / "movingai"
    return d if (d / "3d").is_dir() else None


def _sample(n_all: int, n: int, seed: int) -> list[int]:
    rng = np.random.default_rng(seed)
    return sorted(rng.choice(n_all, size=min(n, n_all), replace=False).tolist())


def warframe(
    root: Path, problems: int = 300, seed: int = 1, maps: Sequence[str] | None = None
) -> list[dict[str, Any]]:
    """Times ``problems`` seeded queries on each Warframe map, the map loaded once."""
    rows = []
    names = maps or sorted(p.name for p in (root / "3d").glob("*.3dmap"))
    for name in names:
        grid = skyroute.load_movingai(root / "3d" / name)
        probs = skyroute.load_movingai_scenarios(root / "3d" / f"{name}.3dscen")
        pick = [probs[i] for i in _sample(len(probs), problems, seed)]
        t = time.perf_counter()
        searcher = skyroute.GridSearcher(grid)
        t_load = time.perf_counter() - t
        times, bad = [], 0
        for p in pick:
            t = time.perf_counter()
            plan = searcher.search(p.start, p.goal)
            times.append(time.perf_counter() - t)
            # Half a unit of the 8th decimal the file prints, and its own float sums.
            if plan.status != "exact" or abs(plan.length - p.optimal) > 5e-9 + 1e-9 * p.optimal:
                bad += 1
        ts = np.asarray(times)
        rows.append(
            {
                "map": name,
                "shape": "x".join(map(str, grid.shape)),
                "problems": len(pick),
                "algorithm": searcher.resolve("auto"),
                "load_s": t_load,
                "median_s": float(np.median(ts)),
                "p99_s": float(np.percentile(ts, 99)),
                "max_s": float(ts.max()),
                "not_optimal": bad,
            }
        )
    return rows


def jps3d_vs_astar(
    root: Path, problems: int = 3, seed: int = 1, maps: Sequence[str] | None = None
) -> list[dict[str, Any]]:
    """A* against 3D Jump Point Search on the same Warframe problems, map loaded once."""
    rows = []
    names = maps or sorted(p.name for p in (root / "3d").glob("*.3dmap"))
    for name in names:
        grid = skyroute.load_movingai(root / "3d" / name)
        probs = skyroute.load_movingai_scenarios(root / "3d" / f"{name}.3dscen")
        pick = [probs[i] for i in _sample(len(probs), problems, seed)]
        searcher = skyroute.GridSearcher(grid)
        total = {"astar": 0.0, "jps": 0.0}
        exp = {"astar": 0, "jps": 0}
        bad = 0
        for p in pick:
            for alg in ("astar", "jps"):
                t = time.perf_counter()
                plan = searcher.search(p.start, p.goal, algorithm=alg)
                total[alg] += time.perf_counter() - t
                exp[alg] += int(plan.stats.get("expansions", 0))
                if plan.status != "exact" or abs(plan.length - p.optimal) > 5e-9 + 1e-9 * p.optimal:
                    bad += 1
        rows.append(
            {
                "map": name,
                "problems": len(pick),
                "astar_s": total["astar"],
                "jps_s": total["jps"],
                "astar_over_jps": total["astar"] / total["jps"],
                "astar_expansions": exp["astar"],
                "jps_expansions": exp["jps"],
                "not_optimal": bad,
            }
        )
    return rows


def format_jps3d(rows: Sequence[dict[str, Any]]) -> str:
    head = (
        f"{'map':>14} {'problems':>8} {'A* ms':>9} {'JPS ms':>10} {'A*/JPS':>7} "
        f"{'A* exp':>10} {'JPS exp':>10} {'not optimal':>11}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['map']:>14} {r['problems']:8d} {1e3 * r['astar_s']:9.1f} "
            f"{1e3 * r['jps_s']:10.1f} {r['astar_over_jps']:6.3f}x "
            f"{r['astar_expansions']:10d} {r['jps_expansions']:10d} {r['not_optimal']:11d}"
        )
    return "\n".join(lines)


def search_many_speedup(
    root: Path, map_name: str, problems: int = 300, seed: int = 1, repeat: int = 3
) -> dict[str, Any]:
    """``search_many`` on one core against every core, the same problems."""
    grid = skyroute.load_movingai(root / "3d" / map_name)
    probs = skyroute.load_movingai_scenarios(root / "3d" / f"{map_name}.3dscen")
    pairs = [(probs[i].start, probs[i].goal) for i in _sample(len(probs), problems, seed)]
    searcher = skyroute.GridSearcher(grid)
    cores = os.cpu_count() or 1
    searcher.search_many(pairs[:cores], threads=cores)  # both sides' buffers exist
    t1, one = _best(lambda: searcher.search_many(pairs, threads=1), repeat)
    tn, many = _best(lambda: searcher.search_many(pairs, threads=cores), repeat)
    same = all(
        a.status == b.status and a.length == b.length for a, b in zip(one, many, strict=True)
    )
    return {
        "map": map_name,
        "problems": len(pairs),
        "cores": cores,
        "one_core_s": t1,
        "all_cores_s": tn,
        "speedup": t1 / tn,
        "identical": same,
    }


def format_warframe(rows: Sequence[dict[str, Any]]) -> str:
    head = (
        f"{'map':>14} {'shape':>14} {'problems':>8} {'alg':>5} {'load ms':>8} "
        f"{'median ms':>9} {'p99 ms':>8} {'max ms':>8} {'not optimal':>11}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['map']:>14} {r['shape']:>14} {r['problems']:8d} {r['algorithm']:>5} "
            f"{1e3 * r['load_s']:8.1f} {1e3 * r['median_s']:9.3f} {1e3 * r['p99_s']:8.2f} "
            f"{1e3 * r['max_s']:8.2f} {r['not_optimal']:11d}"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m skyroute.bench.astar_bench", description=__doc__.split("\n")[0]
    )
    ap.add_argument(
        "--repeat", type=int, default=3, help="runs per timing; the best is kept (default 3)"
    )
    ap.add_argument("--seed", type=int, default=1, help="seed of the first grid (default 1)")
    ap.add_argument(
        "--quick", action="store_true", help="small grids (200^2, 48^3) for a smoke run"
    )
    ap.add_argument(
        "--movingai",
        type=Path,
        default=default_movingai(),
        help="the MovingAI folder with 3d/*.3dmap (default: the repository's data/movingai)",
    )
    ap.add_argument(
        "--problems", type=int, default=300, help="Warframe problems per map (default 300)"
    )
    ap.add_argument(
        "--many-map",
        default="Complex.3dmap",
        help="the map of the search_many run (default Complex.3dmap)",
    )
    ap.add_argument(
        "--jps-problems",
        type=int,
        default=3,
        help="Warframe problems per map for A* against 3D JPS (default 3; 0 skips it)",
    )
    ap.add_argument(
        "--jps-maps",
        nargs="+",
        help="the maps of the A* / 3D JPS table (default: every map; 3D JPS takes about a "
        "minute per A1 problem)",
    )
    ap.add_argument("--json", type=Path, help="also write every row to this JSON file")
    args = ap.parse_args(argv)
    cases = (
        [("2d", 200, 0.25), ("3d", 48, 0.2)]
        if args.quick
        else [("2d", 1000, 0.25), ("3d", 128, 0.2)]
    )
    rows = run(cases, repeat=max(1, args.repeat), seed=args.seed)
    print(format_table(rows))
    out: dict[str, Any] = {"grids": rows}
    if args.movingai is not None:
        n = 20 if args.quick else max(1, args.problems)
        maps = ["Simple.3dmap", "Complex.3dmap"] if args.quick else None
        wf = warframe(args.movingai, problems=n, seed=args.seed, maps=maps)
        print()
        print(format_warframe(wf))
        sm = search_many_speedup(
            args.movingai, args.many_map, problems=n, seed=args.seed, repeat=max(1, args.repeat)
        )
        print()
        print(
            f"search_many on {sm['map']}: {sm['problems']} problems, 1 core "
            f"{1e3 * sm['one_core_s']:.1f} ms, {sm['cores']} cores "
            f"{1e3 * sm['all_cores_s']:.1f} ms: {sm['speedup']:.2f}x"
            + ("" if sm["identical"] else " (RESULTS DIFFER)")
        )
        out["warframe"] = wf
        if args.jps_problems > 0:
            jr = jps3d_vs_astar(
                args.movingai,
                problems=args.jps_problems,
                seed=args.seed,
                maps=args.jps_maps or maps,
            )
            print()
            print(format_jps3d(jr))
            out["jps3d"] = jr
        out["search_many"] = sm
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
