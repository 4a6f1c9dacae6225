"""skyroute's any-angle search against OMPL's asymptotically optimal sampling planners.

The world: a 128 m cube with about 20 % of its volume filled by random spheres and
vertical cylinders (seeded), a UAV of radius 0.5 m with a 0.5 m margin, flying corner to
corner. skyroute plans it with ``theta_star`` plus the line-of-sight shortcut (when the
planner exists, else ``astar`` plus shortcut); OMPL (PyPI ``ompl``) plans the same
problem with InformedRRT* and BIT* under a 1 s budget, with a state validity checker
that tests the same inflated analytic obstacles (``Scenario.clearance_at``, skyroute's
exact clearance) and the same bounds.
Reported, in the same run: path length, time, and the ratios.

``python -m skyroute.bench.ompl_bench [--seed 1] [--budget 1.0] [--size 128]
[--resolution 1] [--heuristic-weight 1.05]``

>>> from skyroute.bench.ompl_bench import random_world
>>> w = random_world(size=32, fill=0.1, seed=1)
>>> 0.05 < w["fill"] < 0.2 and len(w["obstacles"]) > 0
True
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

import skyroute

__all__ = ["random_world", "run_skyroute", "run_ompl", "main"]

INFLATION = 1.0  # uav radius 0.5 + margin 0.5


def random_world(size: int = 128, fill: float = 0.2, seed: int = 1) -> dict[str, Any]:
    """A seeded world of spheres and vertical cylinders filling about ``fill`` of the
    cube's volume (estimated on a coarse grid, overlaps counted once), with the corners
    (start and goal) kept clear."""
    rng = np.random.default_rng(seed)
    start = np.array([2.0, 2.0, 2.0])
    goal = np.array([size - 2.0, size - 2.0, size - 2.0])
    step = max(1.0, size / 64)
    axis = np.arange(step / 2, size, step)
    gx, gy, gz = np.meshgrid(axis, axis, axis, indexing="ij")
    filled = np.zeros(gx.shape, dtype=bool)
    obstacles: list[dict[str, Any]] = []
    for _ in range(100_000):
        if filled.mean() >= fill:
            break
        r = float(rng.uniform(size / 40, size / 12))
        c = rng.uniform(0, size, 3)
        if rng.random() < 0.5:
            shape = {"kind": "sphere", "center": c.tolist(), "radius": r}
            inside = (gx - c[0]) ** 2 + (gy - c[1]) ** 2 + (gz - c[2]) ** 2 <= r * r
            clear = min(np.linalg.norm(start - c), np.linalg.norm(goal - c)) - r
        else:
            h = float(rng.uniform(size / 4, size))
            c[2] = 0.0
            shape = {"kind": "cylinder", "center": c.tolist(), "radius": r, "height": h}
            inside = ((gx - c[0]) ** 2 + (gy - c[1]) ** 2 <= r * r) & (gz <= h)
            clear = min(np.linalg.norm(start[:2] - c[:2]), np.linalg.norm(goal[:2] - c[:2])) - r
        if clear < INFLATION + 3.0:
            continue
        obstacles.append(shape)
        filled |= inside
    return {
        "size": size,
        "fill": float(filled.mean()),
        "obstacles": obstacles,
        "start": start.tolist(),
        "goal": goal.tolist(),
    }


def _scenario(w: dict[str, Any], resolution: float = 1.0) -> skyroute.Scenario:
    s = w["size"]
    raw = {
        "name": f"ompl-bench-{s}",
        "world": {
            "bounds": [[0, s], [0, s], [0, s]],
            "resolution": resolution,
            "obstacles": w["obstacles"],
        },
        "uav": {"radius": 0.5, "margin": 0.5},
        "mission": {"start": w["start"], "goal": w["goal"]},
        "cost": {"w_threat": 0.0, "w_fuel": 1.0, "fuel_per_m_climb": 0.0},
    }
    return skyroute.loads_scenario(json.dumps(raw), format="json")


def run_skyroute(
    w: dict[str, Any],
    repeats: int = 5,
    resolution: float = 1.0,
    heuristic_weight: float | None = None,
) -> dict[str, Any]:
    """skyroute's any-angle plan with shortcutting on a grid of ``resolution`` metres:
    best-of-``repeats`` time. ``heuristic_weight``: the search's (None: the planner's
    default)."""
    scn = _scenario(w, resolution)
    planner = "theta_star" if "theta_star" in skyroute.PLANNERS else "astar"
    params: dict[str, Any] = {}
    if heuristic_weight is not None:
        params["heuristic_weight"] = heuristic_weight
    times = []
    plan = None
    for _ in range(repeats):
        t = time.perf_counter()
        plan = skyroute.plan(scn, planner, shortcut=True, **params)
        times.append(time.perf_counter() - t)
    assert plan is not None
    weight = "" if heuristic_weight is None else f", w = {heuristic_weight:g}"
    return {
        "planner": f"skyroute {planner}+shortcut, {resolution:g} m grid{weight}",
        "status": plan.status,
        "length": plan.length,
        "time_s": min(times),
        "min_clearance_m": plan.stats.get("min_clearance_m"),
    }


def run_ompl(w: dict[str, Any], planner: str, budget_s: float = 1.0) -> dict[str, Any]:
    """OMPL's ``planner`` (``InformedRRTstar`` or ``BITstar``) on the same problem."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)

    s = w["size"]
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    bounds.setLow(0.0)
    bounds.setHigh(float(s))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    # The same inflated shapes skyroute plans around, by skyroute's exact clearance (about
    # a microsecond a state: OMPL is not slowed by a Python geometry loop).
    clearance = _scenario(w).clearance_at
    ss.setStateValidityChecker(lambda st: clearance(st[0], st[1], st[2]) >= INFLATION)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.25 / s)  # 0.25 m along a motion
    start, goal = space.allocState(), space.allocState()
    for k in range(3):
        start[k] = w["start"][k]
        goal[k] = w["goal"][k]
    ss.setStartAndGoalStates(start, goal)
    obj = ob.PathLengthOptimizationObjective(si)
    ss.setOptimizationObjective(obj)
    ss.setPlanner(getattr(og, planner)(si))
    t = time.perf_counter()
    solved = ss.solve(budget_s)
    elapsed = time.perf_counter() - t
    length = math.nan
    exact = False
    if solved:
        path = ss.getSolutionPath()
        length = float(path.length())
        exact = bool(ss.haveExactSolutionPath())
    return {
        "planner": f"OMPL {planner}",
        "status": "exact" if exact else ("approximate" if solved else "failed"),
        "length": length,
        "time_s": elapsed,
        "min_clearance_m": None,
    }


def _seeds(text: str) -> list[int]:
    """``"3"``, ``"1-10"`` or ``"1,4,7"``."""
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b) + 1)) if b else [int(a)]
    return out


def run_seed(
    w: dict[str, Any],
    resolutions: Sequence[float],
    budget: float,
    weights: Sequence[float | None] = (None,),
) -> list[dict[str, Any]]:
    """skyroute at each resolution and heuristic weight, then OMPL (when installed), on
    one world; each row gets ``ratio`` (length / best exact OMPL length) and ``speedup``
    (budget / time)."""
    rows = [
        run_skyroute(w, resolution=r, heuristic_weight=hw) for r in resolutions for hw in weights
    ]
    ours = len(rows)
    try:
        rows += [run_ompl(w, name, budget) for name in ("InformedRRTstar", "BITstar")]
    except ImportError:
        print("OMPL is not installed (pip install ompl): skyroute only")
    best = min((r["length"] for r in rows[ours:] if r["status"] == "exact"), default=math.nan)
    for r in rows:
        r["ratio"] = r["length"] / best if best == best else math.nan
        r["speedup"] = budget / r["time_s"] if r["time_s"] > 0 else math.nan
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m skyroute.bench.ompl_bench", description=__doc__)
    p.add_argument("--seed", default="1", help="world seed: 3, 1-10 or 1,4,7 (default 1)")
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--fill", type=float, default=0.2)
    p.add_argument("--budget", type=float, default=1.0, help="OMPL time budget (s)")
    p.add_argument(
        "--resolution",
        type=float,
        action="append",
        help="skyroute grid resolution in metres (repeatable; default 1, 2 and 4)",
    )
    p.add_argument(
        "--heuristic-weight",
        type=float,
        action="append",
        help="skyroute's search heuristic weight (repeatable; default the planner's own)",
    )
    p.add_argument("--json", help="write every row to this JSON file")
    a = p.parse_args(argv)
    resolutions = a.resolution or [1.0, 2.0, 4.0]
    weights: list[float | None] = list(a.heuristic_weight or [None])
    every: list[dict[str, Any]] = []
    for seed in _seeds(a.seed):
        w = random_world(a.size, a.fill, seed)
        print(
            f"world {a.size}^3, {len(w['obstacles'])} obstacles, fill {w['fill']:.1%}, seed {seed}"
        )
        rows = run_seed(w, resolutions, a.budget, weights)
        print(
            "| planner | status | length (m) | time (s) | length / best OMPL | OMPL budget / time |"
        )
        print("|---|---|---|---|---|---|")
        for r in rows:
            print(
                f"| {r['planner']} | {r['status']} | {r['length']:.2f} | {r['time_s']:.4f} "
                f"| {r['ratio']:.4f} | {r['speedup']:.0f}x |"
            )
            every.append({"seed": seed, **r})
    if len(_seeds(a.seed)) > 1:
        print("\nover all seeds: worst length / best OMPL, worst and median speed-up")
        for name in dict.fromkeys(r["planner"] for r in every):
            mine = [r for r in every if r["planner"] == name]
            sp = sorted(r["speedup"] for r in mine)
            exact = sum(r["status"] == "exact" for r in mine)
            print(
                f"  {name}: {max(r['ratio'] for r in mine):.4f}, "
                f"{sp[0]:.0f}x, {sp[len(sp) // 2]:.0f}x ({exact}/{len(mine)} exact)"
            )
    if a.json:
        with open(a.json, "w") as f:
            json.dump(every, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
