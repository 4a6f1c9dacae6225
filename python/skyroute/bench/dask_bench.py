"""The study on a real Dask cluster against the local single-process run, in one run:

    python -m skyroute.bench.dask_bench --seeds 1000 [--workers 2] [--json out.json]

It starts a scheduler and ``--workers`` worker processes (one thread each) on loopback
(``dask scheduler`` / ``dask worker``, the ``dask`` extra), runs ``skyroute study`` on
them (seeds batched per task) and then locally in one thread, checks that both give the
same records (all but the wall-clock times) and prints both times and the speed-up.
Not a test: the number depends on the machine (measure it on an idle one). Records are
compared without their wall-clock times:

>>> _strip([{"seed": 1, "status": "exact", "time_s": 0.01}])
[{'seed': 1, 'status': 'exact'}]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from skyroute.bench import study


def _strip(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k != "time_s"} for r in records]


def _cluster(port: int, workers: int) -> list[subprocess.Popen[bytes]]:
    """A scheduler on 127.0.0.1:``port`` and ``workers`` single-threaded workers."""
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    procs = [
        subprocess.Popen(
            [*dask, "--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    worker = [sys.executable, "-m", "distributed.cli.dask_worker", f"tcp://127.0.0.1:{port}"]
    for _ in range(workers):
        procs.append(
            subprocess.Popen(
                [*worker, "--nthreads", "1", "--nworkers", "1", "--dashboard-address", ":0"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
    return procs


def _wait_for(address: str, workers: int, timeout_s: float = 60.0) -> None:
    from distributed import Client

    t0 = time.monotonic()
    while True:
        try:
            with Client(address, timeout=5) as c:
                c.wait_for_workers(workers, timeout=max(1.0, timeout_s - (time.monotonic() - t0)))
                return
        except OSError:
            if time.monotonic() - t0 > timeout_s:
                raise
            time.sleep(0.5)


def run(
    seeds: int, workers: int, scenario: str, planners: Sequence[str], port: int
) -> dict[str, Any]:
    """Both runs; the result dict the bench prints."""
    address = f"tcp://127.0.0.1:{port}"
    procs = _cluster(port, workers)
    try:
        _wait_for(address, workers)
        t0 = time.perf_counter()
        _, remote = study.run_study([scenario], planners, seeds=seeds, dask_address=address)
        dask_s = time.perf_counter() - t0
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
    t0 = time.perf_counter()
    _, local = study.run_study([scenario], planners, seeds=seeds, workers=1)
    local_s = time.perf_counter() - t0
    return {
        "scenario": scenario,
        "planners": list(planners),
        "seeds": seeds,
        "dask_workers": workers,
        "dask_s": dask_s,
        "local_one_thread_s": local_s,
        "speedup": local_s / dask_s,
        "identical_records": _strip(remote) == _strip(local),
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m skyroute.bench.dask_bench", description=__doc__)
    ap.add_argument("--seeds", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scenario", default="paper-2d")
    ap.add_argument("--planners", default="astar,theta_star,apf_improved,hybrid")
    ap.add_argument("--port", type=int, default=8797)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    out = run(args.seeds, args.workers, args.scenario, args.planners.split(","), args.port)
    print(
        f"{out['seeds']} seeds of {out['scenario']} x {len(out['planners'])} planners: "
        f"Dask ({out['dask_workers']} workers) {out['dask_s']:.2f} s, "
        f"local one thread {out['local_one_thread_s']:.2f} s, speed-up {out['speedup']:.2f}x, "
        f"identical records: {out['identical_records']}"
    )
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return 0 if out["identical_records"] else 1


if __name__ == "__main__":
    sys.exit(main())
