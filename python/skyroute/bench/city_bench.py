"""Kilometre scale (issue 11): planning over seeded cities of box buildings, the dense
grid against the sparse lattice (``grid = "dense" | "sparse"``), beside OMPL's
InformedRRT* when ``ompl`` is installed.

The cities: ``[world.random] kind = "city"`` (uniform footprints 10-40 m, heights
10-120 m above the ground, scattered), the altitude band 10-150 m above the ground, a UAV
inflation of 1.5 m, start at one corner at 20 m, goal at the opposite corner at 30 m;
the 20 km city stands on a DEM (smooth hills up to 40 m, 100 m spacing). ``theta_star``
plans each; every row's plan is verified exact by the core (``post::verify``).

Each case runs in its own subprocess, so its peak memory is that process's high-water
mark (``VmHWM``: the interpreter and the loaded scenario included; ``base_mb`` is the
peak before planning, after the scenario has once been converted to the Python dict a
plan carries, so ``peak_mb - base_mb`` is the planning's own). ``core_s`` is the core's
plan time (``stats.time_s``: the search and the final verification); ``time_s`` the
wall time of ``skyroute.plan``, which also converts the plan and its resolved scenario
(every building) to Python.

``python -m skyroute.bench.city_bench [--quick] [--json out.json] [--growth] [--plot PNG]``

- the table: the 20 km / 20,000-building city with its DEM at 5 m (sparse, and dense
  unless ``--quick``), the sparse plan at 2 m (the finest feasible here), and the 5 km /
  3,000-building city at 5 m and 2 m, dense and sparse; OMPL InformedRRT* (10 s,
  ``--ompl-budget``) on both cities when ``ompl`` imports;
- ``--growth``: the edge sweep (1, 2, 5, 10, 20, 50 km at 50 buildings per km², no DEM),
  sparse, time and peak memory, plotted with ``--plot``.

>>> s = city_scenario(1.0, 50, 5.0, dem=True)
>>> s["world"]["random"]["count"], len(s["world"]["terrain"]["heights"])
(50, 11)
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
from collections.abc import Sequence
from typing import Any

__all__ = ["city_scenario", "dem_height", "run_case", "run_isolated", "run_ompl", "main"]

INFLATION = 1.5  # uav radius 1.0 + margin 0.5
H_MIN, H_MAX = 10.0, 150.0
DEM_RES = 100.0
DENSITY_PER_KM2 = 50.0  # 20,000 buildings on 20 km x 20 km


def dem_height(x: float, y: float, edge_m: float) -> float:
    """The benchmark's smooth terrain at a DEM node: hills up to 40 m, 0 at the origin."""
    return 20.0 * (1.0 - math.cos(2 * math.pi * x / 7300.0) * math.cos(2 * math.pi * y / 5100.0))


def _bilinear(heights: list[list[float]], res: float, x: float, y: float) -> float:
    nx, ny = len(heights), len(heights[0])
    fx = min(max(x / res, 0.0), nx - 1.0)
    fy = min(max(y / res, 0.0), ny - 1.0)
    ix, iy = min(int(fx), nx - 2), min(int(fy), ny - 2)
    tx, ty = fx - ix, fy - iy
    h = heights
    return (
        (1 - tx) * (1 - ty) * h[ix][iy]
        + tx * (1 - ty) * h[ix + 1][iy]
        + (1 - tx) * ty * h[ix][iy + 1]
        + tx * ty * h[ix + 1][iy + 1]
    )


def city_scenario(
    edge_km: float, count: int, resolution: float, *, dem: bool = False, seed: int = 1
) -> dict[str, Any]:
    """The scenario dict of one benchmark city (JSON-ready)."""
    edge = edge_km * 1000.0
    world: dict[str, Any] = {
        "bounds": [[0, edge], [0, edge], [0, 300]],
        "resolution": resolution,
        "random": {
            "kind": "city",
            "seed": seed,
            "count": count,
            "footprint": [10, 40],
            "height": [10, 120],
            "layout": "scattered",
            "keep_clear": 5,
        },
    }
    start, goal = [5.0, 5.0, 20.0], [edge - 5.0, edge - 5.0, 30.0]
    if dem:
        n = int(round(edge / DEM_RES)) + 1
        heights = [
            [round(dem_height(i * DEM_RES, j * DEM_RES, edge), 3) for j in range(n)]
            for i in range(n)
        ]
        world["terrain"] = {"resolution": DEM_RES, "heights": heights}
        start[2] = round(_bilinear(heights, DEM_RES, start[0], start[1]) + 20.0, 3)
        goal[2] = round(_bilinear(heights, DEM_RES, goal[0], goal[1]) + 30.0, 3)
    return {
        "name": f"city-{edge_km:g}km-{count}",
        "world": world,
        "uav": {"radius": 1.0, "margin": 0.5},
        "constraints": {"h_min": H_MIN, "h_max": H_MAX},
        "mission": {"start": start, "goal": goal},
        "planner": {"name": "theta_star"},
    }


def _maxrss_mb() -> float:
    """This process's peak resident memory, MB: ``VmHWM`` on Linux (reset by ``exec``,
    where ``ru_maxrss`` carries the parent's peak over a fork), else ``ru_maxrss``."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1e3
    except OSError:
        pass
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1e3 if sys.platform != "darwin" else r / 1e6


def run_case(case: dict[str, Any]) -> dict[str, Any]:
    """One plan in this process: the case's city, planner and grid."""
    import skyroute

    raw = city_scenario(case["edge_km"], case["count"], case["res"], dem=case.get("dem", False))
    scn = skyroute.loads_scenario(json.dumps(raw), format="json")
    # The plan returns the resolved scenario (every building) as Python objects: made
    # once here, so `base_mb` holds it and `peak_mb - base_mb` is the planning itself.
    resolved = scn.to_dict()
    del resolved
    base = _maxrss_mb()
    params: dict[str, Any] = {"grid": case["grid"]}
    if case.get("heuristic_weight"):
        params["heuristic_weight"] = case["heuristic_weight"]
    if case.get("shortcut"):
        params["shortcut"] = True
    t = time.perf_counter()
    plan = skyroute.plan(
        scn,
        case.get("planner", "theta_star"),
        deadline_s=case.get("deadline_s"),
        max_memory_mb=case.get("max_memory_mb"),
        **params,
    )
    elapsed = time.perf_counter() - t
    return {
        **case,
        "status": plan.status,
        "length": plan.length,
        "time_s": elapsed,
        "core_s": plan.stats.get("time_s"),
        "search_s": plan.stats.get("search_time_s"),
        "expansions": plan.stats.get("expansions"),
        "min_clearance_m": plan.stats.get("min_clearance_m"),
        "base_mb": base,
        "peak_mb": _maxrss_mb(),
    }


def run_isolated(case: dict[str, Any], timeout_s: float = 600.0) -> dict[str, Any]:
    """:func:`run_case` in a fresh subprocess (its own peak memory); a failure is a row
    with status ``error`` and the message."""
    cmd = [sys.executable, "-m", "skyroute.bench.city_bench", "--case", json.dumps(case)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return {**case, "status": "error", "error": f"over {timeout_s:g} s"}
    if out.returncode != 0:
        msg = (out.stderr.strip().splitlines() or ["?"])[-1]
        return {**case, "status": "error", "error": msg}
    row: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    return row


class _BoxIndex:
    """The city's inflated boxes in a uniform x-y bucket grid: the exact clearance of the
    boxes (Euclidean distance to the nearest box minus the inflation), the same inflated
    shapes skyroute plans around, at a few microseconds a state."""

    def __init__(self, boxes: list[tuple[list[float], list[float]]], cell: float = 100.0) -> None:
        import numpy as np

        self.np = np
        self.cell = cell
        buckets: dict[tuple[int, int], list[int]] = {}
        for i, (lo, hi) in enumerate(boxes):
            for cx in range(int((lo[0] - INFLATION) // cell), int((hi[0] + INFLATION) // cell) + 1):
                for cy in range(
                    int((lo[1] - INFLATION) // cell), int((hi[1] + INFLATION) // cell) + 1
                ):
                    buckets.setdefault((cx, cy), []).append(i)
        lo_all = np.array([b[0] for b in boxes])
        hi_all = np.array([b[1] for b in boxes])
        self.cells = {k: (lo_all[v], hi_all[v]) for k, v in buckets.items()}

    def valid(self, x: float, y: float, z: float) -> bool:
        got = self.cells.get((int(x // self.cell), int(y // self.cell)))
        if got is None:
            return True
        lo, hi = got
        p = self.np.array([x, y, z])
        e = self.np.maximum(self.np.maximum(lo - p, p - hi), 0.0)
        return bool(((e * e).sum(axis=1) >= INFLATION * INFLATION).all())


def run_ompl(case: dict[str, Any], budget_s: float = 10.0) -> dict[str, Any]:
    """OMPL InformedRRT* on the case's city: the same inflated boxes (exact box
    clearance, :class:`_BoxIndex`), the same band over the same terrain, the same
    bounds, path length as the objective, ``budget_s`` seconds."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    import skyroute

    ou.setLogLevel(ou.LOG_WARN)
    raw = city_scenario(case["edge_km"], case["count"], case["res"], dem=case.get("dem", False))
    scn = skyroute.loads_scenario(json.dumps(raw), format="json")
    d = scn.to_dict()
    boxes = [(o["min"], o["max"]) for o in d["obstacles"]]
    index = _BoxIndex(boxes)
    terrain = raw["world"].get("terrain")
    edge = case["edge_km"] * 1000.0

    def ground(x: float, y: float) -> float:
        return _bilinear(terrain["heights"], DEM_RES, x, y) if terrain else 0.0

    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for k, (a, b) in enumerate([(0.0, edge), (0.0, edge), (0.0, H_MAX)]):
        bounds.setLow(k, a)
        bounds.setHigh(k, b)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(
        lambda st: st[2] >= ground(st[0], st[1]) + H_MIN and index.valid(st[0], st[1], st[2])
    )
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(1.0 / edge)  # 1 m along a motion
    start, goal = space.allocState(), space.allocState()
    for k in range(3):
        start[k] = raw["mission"]["start"][k]
        goal[k] = raw["mission"]["goal"][k]
    ss.setStartAndGoalStates(start, goal)
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    ss.setPlanner(og.InformedRRTstar(si))
    t = time.perf_counter()
    solved = ss.solve(budget_s)
    elapsed = time.perf_counter() - t
    length = math.nan
    exact = False
    if solved:
        length = float(ss.getSolutionPath().length())
        exact = bool(ss.haveExactSolutionPath())
    return {
        **case,
        "planner": "OMPL InformedRRT*",
        "grid": "-",
        "res": math.nan,
        "status": "exact" if exact else ("approximate" if solved else "failed"),
        "length": length,
        "time_s": elapsed,
        "peak_mb": _maxrss_mb(),
    }


def _fmt(r: dict[str, Any]) -> str:
    world = f"{r['edge_km']:g} km, {r['count']:,} buildings" + (", DEM" if r.get("dem") else "")
    res = "-" if r.get("res") != r.get("res") else f"{r['res']:g} m"
    if r["status"] == "error":
        return (
            f"| {world} | {res} | {r.get('planner', 'theta_star')} | {r['grid']} "
            f"| error: {r['error']} | | | | |"
        )
    peak = f"{r['peak_mb']:.0f} MB" if r.get("peak_mb") else "-"
    core = f"{r['core_s']:.3f} s" if r.get("core_s") is not None else "-"
    return (
        f"| {world} | {res} | {r.get('planner', 'theta_star')} | {r['grid']} | {r['status']} "
        f"| {core} | {r['time_s']:.3f} s | {peak} | {r['length']:.1f} m |"
    )


HEADER = (
    "| world | resolution | planner | grid | status | plan (core) | wall (Python) "
    "| peak memory | length |\n"
    "|---|---|---|---|---|---|---|---|---|"
)


def table_cases(quick: bool) -> list[dict[str, Any]]:
    """The issue's table: the 20 km city with its DEM, the 5 km city at 5 m and 2 m."""
    big = {"edge_km": 20.0, "count": 20_000, "dem": True}
    small = {"edge_km": 5.0, "count": 3_000, "dem": False}
    cases = [
        {**big, "res": 5.0, "grid": "sparse"},
        {**big, "res": 2.0, "grid": "sparse"},
        {**small, "res": 5.0, "grid": "sparse"},
        {**small, "res": 2.0, "grid": "sparse"},
    ]
    if not quick:
        # The dense grid's budget estimate counts every node (calloc'd pages are touched
        # only where the search goes): lifted, so the dense rows run and show their real
        # peak.
        dense = {"grid": "dense", "max_memory_mb": 1e6}
        cases += [
            {**big, "res": 5.0, **dense},
            {**small, "res": 5.0, **dense},
            {**small, "res": 2.0, **dense},
        ]
    return cases


GROWTH_KM = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0)


def growth_cases(res: float = 5.0) -> list[dict[str, Any]]:
    """The edge sweep at a fixed building density, sparse."""
    return [
        {
            "edge_km": e,
            "count": int(DENSITY_PER_KM2 * e * e),
            "res": res,
            "grid": "sparse",
            "dem": False,
        }
        for e in GROWTH_KM
    ]


def read_core_rows(path: str) -> list[dict[str, Any]]:
    """The JSON lines of ``cargo bench -p skyroute-core --bench city_scale`` (the same
    sweep in the core alone, with the planning's own peak memory)."""
    with open(path) as f:
        return [json.loads(line) for line in f if line.startswith("{")]


def plot_growth(
    rows: list[dict[str, Any]], path: str, core: list[dict[str, Any]] | None = None
) -> None:
    """Time and peak memory against the world's edge, beside the route length and the
    area (both scaled to meet the 1 km point). With ``core`` (:func:`read_core_rows`),
    the memory is the core's planning peak, else the process's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] != "error"]
    e = [r["edge_km"] for r in ok]
    t = [r["core_s"] for r in ok]
    s = [r["search_s"] for r in ok]
    m = [r["peak_mb"] for r in ok]
    em = e
    mem_label = "peak memory of the process (MB)"
    if core:
        em = [r["edge_km"] for r in core]
        m = [max(r["plan_mb"], 0.1) for r in core]
        mem_label = "peak memory of the planning, core (MB)"
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.loglog(e, s, "s-", label="of it the search")
    for ax, xs, y, label in ((a, e, t, "plan time in the core (s)"), (b, em, m, mem_label)):
        ax.loglog(xs, y, "o-", label="sparse theta_star")
        y0 = max(y[0], 1e-9)
        line = [y0 * x / xs[0] for x in xs]
        area = [y0 * (x / xs[0]) ** 2 for x in xs]
        ax.loglog(xs, line, "--", color="grey", label="∝ edge (route length)")
        ax.loglog(xs, area, ":", color="grey", label="∝ edge² (area)")
        ax.set_xticks(xs)
        ax.set_xticklabels([f"{x:g}" for x in xs])
        ax.tick_params(axis="x", which="minor", labelbottom=False)
        ax.set_xlabel("world edge (km), 50 buildings per km²")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle("skyroute on the sparse lattice: corner to corner over a city, 5 m lattice")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m skyroute.bench.city_bench", description=__doc__)
    p.add_argument("--case", help=argparse.SUPPRESS)
    p.add_argument("--quick", action="store_true", help="skip the dense rows (seconds and GB each)")
    p.add_argument("--growth", action="store_true", help="run the edge sweep too")
    p.add_argument("--no-table", action="store_true", help="skip the table")
    p.add_argument("--plot", help="write the growth plot (PNG) here")
    p.add_argument(
        "--core-json",
        help="the output of `cargo bench -p skyroute-core --bench city_scale`: plot its memory",
    )
    p.add_argument("--ompl-budget", type=float, default=10.0, help="OMPL time budget (s)")
    p.add_argument("--no-ompl", action="store_true")
    p.add_argument("--json", help="write every row to this JSON file")
    a = p.parse_args(argv)
    if a.case:
        print(json.dumps(run_case(json.loads(a.case))))
        return 0
    rows: list[dict[str, Any]] = []
    if not a.no_table:
        print(HEADER)
        for case in table_cases(a.quick):
            r = run_isolated(case)
            rows.append(r)
            print(_fmt(r), flush=True)
        if not a.no_ompl:
            for case in (
                {"edge_km": 5.0, "count": 3_000, "dem": False, "res": 5.0},
                {"edge_km": 20.0, "count": 20_000, "dem": True, "res": 5.0},
            ):
                try:
                    r = run_ompl(case, a.ompl_budget)
                except ImportError:
                    print("| OMPL is not installed (pip install ompl): no OMPL rows |")
                    break
                rows.append(r)
                print(_fmt(r), flush=True)
    if a.growth:
        print("\ngrowth, sparse theta_star at 5 m, 50 buildings per km²:")
        print(
            "| edge | buildings | status | plan (core) | search | wall (Python) | expansions "
            "| peak memory | of it planning | length |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|")
        growth = []
        for case in growth_cases():
            r = run_isolated(case)
            r["sweep"] = "growth"
            growth.append(r)
            rows.append(r)
            if r["status"] == "error":
                print(f"| {r['edge_km']:g} km | {r['count']:,} | error: {r['error']} |")
                continue
            print(
                f"| {r['edge_km']:g} km | {r['count']:,} | {r['status']} | {r['core_s']:.3f} s "
                f"| {r['search_s']:.3f} s | {r['time_s']:.3f} s | {r['expansions']:,} "
                f"| {r['peak_mb']:.0f} MB "
                f"| {r['peak_mb'] - r['base_mb']:.0f} MB | {r['length']:.0f} m |",
                flush=True,
            )
        if a.plot:
            plot_growth(growth, a.plot, read_core_rows(a.core_json) if a.core_json else None)
            print(f"plot: {a.plot}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
