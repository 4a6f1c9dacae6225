"""The online session's numbers (issue 15): replan time, insert time, flights over seeded
paper-3d worlds, the trap gallery and a 10 km flight's memory.

- ``replan``: every replan of the flights below (paper-3d worlds, 15 m sensor range,
  160 x 120 depth camera at 10 Hz), timed in the core: p50 / p95 / max over all calls,
  and the same over the calls that searched (the rest kept their path);
- ``insert_points``: 10,000 points in a 15 m ball around the sensor (uniform directions,
  range 2 .. 15 m) with ray clearing, into a session on the paper-3d bounds; the whole
  ``Session.insert_points`` call from Python (numpy in), best and p95 of ``--repeat``;
- ``insert_depth``: a 160 x 120 depth image rendered from the paper-3d truth, the whole
  ``Session.insert_depth`` call;
- ``fly``: ``--worlds`` seeded paper-3d worlds in each follow mode of ``--modes``
  (``astar``, ``hybrid``); a world is *solvable* when A* on the known world reaches the
  goal; per world the flight's outcome, collisions (the body against the truth) and
  length against the known-world optimum (Theta* on the full map, any-angle, verified:
  the shortest path skyroute finds knowing everything). Each world is flown
  ``--timing-runs`` times (the flights are deterministic) and per replan call the least
  of its times is kept too (``least_*``): on a shared machine a call's wall time also
  holds the time the OS gave other processes;
- ``traps``: the U, a long wall, a goal inside an obstacle, the narrow gap (at the
  world's 1 m cells, which close it, and at 0.5 m): the session's status, the flight's
  status, ticks and searches (a flight that held still ends after two seconds: no
  endless replanning);
- ``memory``: a 10 km flight through random cylinders; the peak resident memory of the
  process that flew it and the map's own peak.

Run it as ``python -m skyroute.bench.session_bench`` (``--worlds 1000``; ``--quick`` for a
smoke run; ``--inserts-only`` for the two insert tables alone); it prints the tables and
writes ``bench-out/session.json``. The core's ``session_insert`` bench
(``cargo bench -p skyroute-core --bench session_insert``) times the same inserts without
Python, with the map's changes and the field's updated cells per scan.

>>> r = insert_points_bench(repeat=1, n=100)
>>> r["points"], r["best_ms"] > 0
(100, True)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

import skyroute
from skyroute import _core
from skyroute.fly import fly
from skyroute.session import Session, intrinsics_from_fov, look_along

__all__ = [
    "fly_bench",
    "insert_depth_bench",
    "insert_points_bench",
    "main",
    "memory_bench",
    "trap_bench",
]

LONG_WALL = """
name = "long_wall"
[world]
bounds = [[0, 60], [0, 100], [0, 20]]
resolution = 1.0
obstacles = [{ kind = "box", min = [28, 10, 0], max = [30, 95, 20] }]
[uav]
radius = 0.5
margin = 0.5
[mission]
start = [5, 50, 8]
goal = [55, 50, 8]
"""

GOAL_IN_OBSTACLE = """
name = "goal_in_obstacle"
[world]
bounds = [[0, 60], [0, 60], [0, 20]]
resolution = 1.0
obstacles = [{ kind = "box", min = [40, 25, 0], max = [50, 35, 12] }]
[uav]
radius = 0.5
margin = 0.5
[mission]
start = [5, 30, 8]
goal = [55, 30, 8]
"""

TEN_KM = """
name = "ten_km"
[world]
bounds = [[0, 10000], [0, 60], [0, 40]]
resolution = 1.0
[world.random]
seed = 3
count = 600
kind = "cylinder"
radius = [1, 4]
height = [10, 40]
keep_clear = 3.0
[uav]
radius = 0.5
margin = 0.5
[mission]
start = [5, 30, 10]
goal = [9995, 30, 10]
"""


def _pct(v: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(v), q)) if v else math.nan


def insert_points_bench(repeat: int = 50, n: int = 10_000, seed: int = 1) -> dict[str, Any]:
    """``Session.insert_points`` of ``n`` points within 15 m, ``repeat`` clouds: the
    whole call with the distance field updated (the default), and with
    ``defer_field=True`` the map's insert alone, then the field's update."""
    scn = skyroute.load_scenario(skyroute.scenario_path("paper-3d"))
    rng = np.random.default_rng(seed)
    origin = np.array([30.0, 30.0, 20.0])
    clouds = []
    for _ in range(repeat):
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        clouds.append(origin + d * rng.uniform(2.0, 15.0, size=(n, 1)))
    eager, lazy = Session(scn), Session(scn, defer_field=True)
    t_all, t_map, t_field = [], [], []
    for pts in clouds:
        t = time.perf_counter()
        eager.insert_points(pts, origin, 15.0)
        t_all.append((time.perf_counter() - t) * 1e3)
        t = time.perf_counter()
        lazy.insert_points(pts, origin, 15.0)
        t_map.append((time.perf_counter() - t) * 1e3)
        t = time.perf_counter()
        lazy.update_field()
        t_field.append((time.perf_counter() - t) * 1e3)
    return {
        "points": n,
        "repeat": repeat,
        "best_ms": min(t_all),
        "p50_ms": _pct(t_all, 50),
        "p95_ms": _pct(t_all, 95),
        "map_only_p50_ms": _pct(t_map, 50),
        "map_only_p95_ms": _pct(t_map, 95),
        "field_p50_ms": _pct(t_field, 50),
        "field_p95_ms": _pct(t_field, 95),
    }


def insert_depth_bench(repeat: int = 50) -> dict[str, Any]:
    """``Session.insert_depth`` of a 160 x 120 image of the paper-3d truth, from poses
    along the straight start-goal line: the whole call, and with ``defer_field=True``
    the map's insert alone, then the field's update."""
    scn = skyroute.load_scenario(skyroute.scenario_path("paper-3d"))
    eager, lazy = Session(scn), Session(scn, defer_field=True)
    fx, fy, cx, cy = intrinsics_from_fov(160, 120, 90, 60)
    a, b = np.array(scn.start, dtype=float), np.array(scn.goal, dtype=float)
    a[2] = b[2] = 10.0
    t_all, t_map, t_field, returns = [], [], [], []
    for i in range(repeat):
        p = a + (b - a) * (i / max(repeat - 1, 1)) * 0.5
        pose = look_along(p, b - a)
        depth = _core.render_depth(scn, pose, 160, 120, 90.0, 60.0, 15.0)
        returns.append(float(np.isfinite(depth).mean()))
        t = time.perf_counter()
        eager.insert_depth(depth, pose, fx, fy, cx, cy, 15.0)
        t_all.append((time.perf_counter() - t) * 1e3)
        t = time.perf_counter()
        lazy.insert_depth(depth, pose, fx, fy, cx, cy, 15.0)
        t_map.append((time.perf_counter() - t) * 1e3)
        t = time.perf_counter()
        lazy.update_field()
        t_field.append((time.perf_counter() - t) * 1e3)
    return {
        "image": "160x120",
        "repeat": repeat,
        "returns": float(np.mean(returns)),
        "best_ms": min(t_all),
        "p50_ms": _pct(t_all, 50),
        "p95_ms": _pct(t_all, 95),
        "map_only_p50_ms": _pct(t_map, 50),
        "map_only_p95_ms": _pct(t_map, 95),
        "field_p50_ms": _pct(t_field, 50),
        "field_p95_ms": _pct(t_field, 95),
    }


def _one_world(seed: int, mode: str = "astar", runs: int = 1) -> dict[str, Any]:
    scn = skyroute.load_scenario(skyroute.scenario_path("paper-3d"))
    scn.reseed(seed)
    ref = skyroute.plan(scn, "astar")
    opt = skyroute.plan(scn, "theta_star")
    flights = [fly(scn, mode=mode) for _ in range(max(runs, 1))]
    f = flights[0]
    # The flights are deterministic: per call, the least of the runs' times is the call's
    # own cost, without the time the OS gave other processes on a shared machine.
    same = all(g.searched == f.searched for g in flights)
    least = np.min([g.replan_s for g in flights], axis=0).tolist() if same else f.replan_s
    return {
        "seed": seed,
        "solvable": ref.ok,
        "optimum_m": opt.length if opt.ok else (ref.length if ref.ok else math.nan),
        "status": f.plan.status,
        "session_status": f.status,
        "reached": f.reached,
        "collisions": f.collisions,
        "min_clearance_m": f.plan.stats.get("min_clearance_m"),
        "length_m": f.plan.length,
        "flight_time_s": f.flight_time_s,
        "replan_s": f.replan_s,
        "replan_least_s": least,
        "searched": f.searched,
    }


def fly_bench(
    worlds: int, first_seed: int = 1, workers: int = 2, mode: str = "astar", runs: int = 1
) -> dict[str, Any]:
    """Flies ``worlds`` seeded paper-3d worlds in follow ``mode``; the summary and the
    replan times (of one run, and per call the least of ``runs`` runs)."""
    with ThreadPoolExecutor(max_workers=workers) as ex:
        runs_ = list(
            ex.map(lambda s: _one_world(s, mode, runs), range(first_seed, first_seed + worlds))
        )
    solvable = [r for r in runs_ if r["solvable"]]
    reached = [r for r in solvable if r["reached"]]
    ratios = [r["length_m"] / r["optimum_m"] for r in reached if r["optimum_m"] > 0]
    replan = [t * 1e3 for r in runs_ for t in r["replan_s"]]
    least = [t * 1e3 for r in runs_ for t in r["replan_least_s"]]

    def searched_of(key: str) -> list[float]:
        return [t * 1e3 for r in runs_ for t, s in zip(r[key], r["searched"], strict=True) if s]

    searched, searched_least = searched_of("replan_s"), searched_of("replan_least_s")
    failed = [
        {k: r[k] for k in ("seed", "status", "session_status", "collisions")}
        for r in solvable
        if not r["reached"] or r["collisions"]
    ]
    return {
        "mode": mode,
        "worlds": worlds,
        "solvable": len(solvable),
        "reached_of_solvable": len(reached),
        "success_of_solvable": len(reached) / len(solvable) if solvable else math.nan,
        "collisions": sum(r["collisions"] for r in runs_),
        "exact_plans": sum(r["status"] == "exact" for r in runs_),
        "length_ratio_mean": float(np.mean(ratios)) if ratios else math.nan,
        "length_ratio_p95": _pct(ratios, 95),
        "length_ratio_max": max(ratios) if ratios else math.nan,
        "within_1_15": sum(x <= 1.15 for x in ratios) / len(ratios) if ratios else math.nan,
        "flight_time_s_mean": float(np.mean([r["flight_time_s"] for r in reached]))
        if reached
        else math.nan,
        "replan_calls": len(replan),
        "replan_ms_p50": _pct(replan, 50),
        "replan_ms_p95": _pct(replan, 95),
        "replan_ms_max": max(replan) if replan else math.nan,
        "searched_calls": len(searched),
        "searched_ms_p50": _pct(searched, 50),
        "searched_ms_p95": _pct(searched, 95),
        "timing_runs": runs,
        "least_replan_ms_p95": _pct(least, 95),
        "least_searched_ms_p95": _pct(searched_least, 95),
        "least_searched_ms_max": max(searched_least) if searched_least else math.nan,
        "failed": failed,
    }


def trap_bench(modes: tuple[str, ...] = ("astar", "hybrid")) -> list[dict[str, Any]]:
    """The trap gallery in each follow mode: each flight's statuses, ticks and searches."""
    cases: list[tuple[str, Any, dict[str, Any]]] = [
        ("U (u_trap_3d)", skyroute.scenario_path("traps/u_trap_3d"), {}),
        ("long wall", skyroute.loads_scenario(LONG_WALL), {}),
        (
            "goal in obstacle",
            skyroute.loads_scenario(GOAL_IN_OBSTACLE),
            {"goal": [45.0, 30.0, 6.0]},
        ),
        ("narrow gap, 1 m cells", skyroute.scenario_path("traps/narrow_gap_3d"), {}),
        (
            "narrow gap, 0.5 m cells",
            skyroute.scenario_path("traps/narrow_gap_3d"),
            {"resolution_m": 0.5},
        ),
    ]
    rows = []
    for mode, (name, scn, kw) in [(m, c) for m in modes for c in cases]:
        f = fly(scn, mode=mode, **kw)
        rows.append(
            {
                "trap": name,
                "mode": mode,
                "session_status": f.status,
                "status": f.plan.status,
                "reached": f.reached,
                "collisions": f.collisions,
                "ticks": len(f.replan_s),
                "searches": int(sum(f.searched)),
                "flight_time_s": f.flight_time_s,
                "length_m": f.plan.length,
            }
        )
    return rows


def _memory_child() -> None:
    import resource

    scn = skyroute.loads_scenario(TEN_KM)
    f = fly(scn, max_time_s=3000.0)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(
        json.dumps(
            {
                "distance_km": 10.0,
                "reached": f.reached,
                "collisions": f.collisions,
                "length_m": f.plan.length,
                "ticks": len(f.replan_s),
                "peak_rss_mb": rss / 1e6,
                "peak_map_mb": f.peak_map_bytes / 1e6,
                "replan_ms_p95": _pct([t * 1e3 for t in f.replan_s], 95),
            }
        )
    )


def memory_bench() -> dict[str, Any]:
    """The 10 km flight in a child process (its peak RSS is the flight's alone)."""
    out = subprocess.run(
        [sys.executable, "-m", "skyroute.bench.session_bench", "--memory-child"],
        capture_output=True,
        text=True,
        check=True,
        env=os.environ | {"PYTHONUNBUFFERED": "1"},
    )
    result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def _table(rows: list[dict[str, Any]]) -> str:
    keys = list(rows[0])
    width = {k: max(len(k), *(len(_fmt(r[k])) for r in rows)) for k in keys}
    head = "  ".join(k.ljust(width[k]) for k in keys)
    return "\n".join([head] + ["  ".join(_fmt(r[k]).ljust(width[k]) for k in keys) for r in rows])


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main(argv: list[str] | None = None) -> int:
    """Runs the benchmark; prints the tables, writes ``--out`` (JSON)."""
    p = argparse.ArgumentParser(prog="python -m skyroute.bench.session_bench")
    p.add_argument("--worlds", type=int, default=200, help="seeded paper-3d worlds (200)")
    p.add_argument("--workers", type=int, default=2, help="threads for the flights (2)")
    p.add_argument(
        "--modes", default="astar,hybrid", help="follow modes flown, comma-separated (astar,hybrid)"
    )
    p.add_argument(
        "--timing-runs",
        type=int,
        default=3,
        help="flights per world for the replan times: per call the least (3)",
    )
    p.add_argument("--repeat", type=int, default=50, help="inserts timed (50)")
    p.add_argument("--quick", action="store_true", help="a smoke run: 5 worlds, no 10 km")
    p.add_argument(
        "--inserts-only",
        action="store_true",
        help="time insert_points and insert_depth only (map and field parts), no flights",
    )
    p.add_argument("--no-memory", action="store_true", help="skip the 10 km flight")
    p.add_argument("--out", type=Path, default=Path("bench-out/session.json"))
    p.add_argument("--memory-child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.memory_child:
        _memory_child()
        return 0
    worlds = 5 if args.quick else args.worlds
    result: dict[str, Any] = {}
    t0 = time.perf_counter()
    result["insert_points"] = insert_points_bench(args.repeat)
    result["insert_depth"] = insert_depth_bench(args.repeat)
    print(_table([result["insert_points"]]), end="\n\n")
    print(_table([result["insert_depth"]]), end="\n\n")
    if args.inserts_only:
        result["wall_s"] = time.perf_counter() - t0
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
        print(f"wrote {args.out} ({result['wall_s']:.0f} s)")
        return 0
    rows = []
    for mode in [m.strip() for m in args.modes.split(",") if m.strip()]:
        fb = fly_bench(worlds, workers=args.workers, mode=mode, runs=args.timing_runs)
        result["fly" if mode == "astar" else f"fly_{mode}"] = fb
        rows.append({k: v for k, v in fb.items() if k != "failed"})
        if fb["failed"]:
            print(f"failed ({mode}):", fb["failed"], end="\n\n")
    # One column per mode: the rows are long.
    print(_table([{"what": k, **{r["mode"]: r[k] for r in rows}} for k in rows[0]]), end="\n\n")
    result["traps"] = trap_bench(tuple(r["mode"] for r in rows))
    print(_table(result["traps"]), end="\n\n")
    if not (args.quick or args.no_memory):
        result["memory"] = memory_bench()
        print(_table([result["memory"]]), end="\n\n")
    result["wall_s"] = time.perf_counter() - t0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.out} ({result['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
