"""The seeded study: every planner on many seeds of a random scenario, side by side.

For each seed the scenario's ``[world.random]`` generator is re-seeded, and every planner
plans the same world. ``astar`` on the same grid is the reference: a planner's path
length is reported relative to the A* optimum of that seed (over the seeds where both
succeed). Reported per scenario and planner:

- ``success``: the share of seeds with status ``exact``;
- ``solvable``: the share where A* on the full map finds a path; ``success_solvable``
  is the success rate over those seeds (the hybrid's claim);
- ``collisions``: paths whose inflated UAV touches an obstacle of the true world
  (``stats.min_clearance_m < 0``), which must be 0;
- ``trap_rate`` and ``trap_C1`` ... ``trap_C5``: seeds that ended in a local minimum,
  by the criterion that fired;
- ``length_ratio``: mean path length / A* length;
- ``escapes``: mean A* escapes per flight (the hybrid);
- ``time_ms_median`` / ``time_ms_mean``: planning time per plan.

Run it from the package (``skyroute study``) or as ``python -m skyroute.bench.study``;
it prints a table and writes ``study.csv`` and ``study.json`` (``--ompl-log FILE``: also
OMPL's benchmark log format, :mod:`skyroute.bench.ompl_log`, which Planner Arena and
``ompl_benchmark_statistics.py`` read). ``--dask ADDRESS`` runs the seeds on a Dask
cluster instead of local threads (the core releases the GIL, so local threads run in
parallel), in batches of seeds per task (``--batch``). On a terminal a progress bar runs
on stderr (tqdm, the ``bench`` extra); Ctrl-C writes the seeds that finished and exits
with status 130.

>>> from skyroute.bench.study import run_study
>>> rows, _ = run_study(["paper-2d"], ["astar"], seeds=2)
>>> rows[0]["planner"], rows[0]["runs"]
('astar', 2)
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import json
import statistics
import sys
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import skyroute
from skyroute.scenario import Scenario
from skyroute.scenario_dict import file_dict

__all__ = [
    "StudyInterrupted",
    "add_subcommands",
    "main",
    "run_batch",
    "run_seed",
    "run_study",
    "summarise",
]

CRITERIA = ("C1", "C2", "C3", "C4", "C5")
REFERENCE = "astar"


def _load(scenario: str) -> Scenario:
    p = Path(scenario)
    if p.suffix in (".toml", ".json") and p.is_file():
        return skyroute.load_scenario(p)
    return skyroute.load_scenario(skyroute.scenario_path(scenario))


def run_seed(
    scenario: str,
    seed: int,
    planners: Sequence[str],
    unknown_range: float | None = None,
) -> list[dict[str, Any]]:
    """Plans one seed of ``scenario`` with the reference A* and every planner.

    Returns one record per planner: status, length, time, clearance, trap criterion,
    escapes, and the A* length of the same seed.
    """
    scn = _load(scenario)
    scn.reseed(seed)
    if unknown_range is not None:
        scn = _with_sensor(scn, unknown_range)
    ref = skyroute.plan(scn, REFERENCE)
    out = []
    for name in planners:
        p = ref if name == REFERENCE else skyroute.plan(scn, name)
        traps = [e.get("criterion") for e in p.events if e.get("kind") == "local_minimum"]
        out.append(
            {
                "scenario": scn.name,
                "seed": seed,
                "planner": name,
                "status": p.status,
                "length": p.length,
                "astar_status": ref.status,
                "astar_length": ref.length,
                "time_s": p.stats["time_s"],
                "min_clearance_m": p.stats.get("min_clearance_m"),
                "trap": traps[0] if traps else None,
                "escapes": p.stats.get("escapes", 0),
                "replans": p.stats.get("replans", 0),
                "exposure": p.cost.get("threat", 0.0),
            }
        )
    return out


def _with_sensor(scn: Scenario, sensor_range: float) -> Scenario:
    """``scn`` flown in an unknown environment: the one round trip of the scenario
    (:func:`skyroute.scenario_dict.file_dict`, so cost, constraints and geo stay) with
    ``uav.sensor_range`` set."""
    doc = file_dict(scn.to_dict())
    doc.setdefault("uav", {})["sensor_range"] = sensor_range
    return skyroute.loads_scenario(json.dumps(doc), format="json")


def summarise(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Aggregates :func:`run_seed` records per scenario and planner."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["scenario"], r["planner"]), []).append(r)
    rows = []
    for (scn, name), rs in groups.items():
        n = len(rs)
        ok = [r for r in rs if r["status"] == "exact"]
        solvable = [r for r in rs if r["astar_status"] == "exact"]
        ok_solvable = [r for r in solvable if r["status"] == "exact"]
        both = [r for r in ok if r["astar_status"] == "exact" and r["astar_length"] > 0]
        times = [1000.0 * r["time_s"] for r in rs]
        clear = [r["min_clearance_m"] for r in rs if r["min_clearance_m"] is not None]
        row: dict[str, Any] = {
            "scenario": scn,
            "planner": name,
            "runs": n,
            "success": len(ok) / n,
            "solvable": len(solvable) / n,
            "success_solvable": len(ok_solvable) / len(solvable) if solvable else float("nan"),
            "collisions": sum(1 for c in clear if c < -1e-6),
            "min_clearance_m": min(clear) if clear else float("nan"),
            "trap_rate": sum(1 for r in rs if r["trap"]) / n,
        }
        for c in CRITERIA:
            row[f"trap_{c}"] = sum(1 for r in rs if r["trap"] == c) / n
        row["length_ratio"] = (
            statistics.fmean(r["length"] / r["astar_length"] for r in both)
            if both
            else float("nan")
        )
        row["escapes"] = statistics.fmean(r["escapes"] for r in rs)
        row["time_ms_median"] = statistics.median(times)
        row["time_ms_mean"] = statistics.fmean(times)
        rows.append(row)
    return rows


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: ``.rows`` and ``.records`` hold what finished (whole seeds,
    in order), so the caller can still write them."""

    def __init__(self, rows: list[dict[str, Any]], records: list[dict[str, Any]]) -> None:
        super().__init__("study interrupted")
        self.rows = rows
        self.records = records


def run_batch(
    tasks: Sequence[tuple[str, int]], planners: Sequence[str], unknown_range: float | None = None
) -> list[list[dict[str, Any]]]:
    """:func:`run_seed` for each ``(scenario, seed)`` of ``tasks``: one Dask task runs a
    batch, so the scheduler's per-task overhead is paid once per batch, not per seed."""
    return [run_seed(s, seed, planners, unknown_range) for s, seed in tasks]


def _progress(total: int, enabled: bool | None) -> Any:
    """A progress bar on stderr (tqdm) when stderr is a terminal (``enabled=None``), or
    as told; a no-op otherwise."""
    if enabled is None:
        enabled = sys.stderr.isatty() and importlib.util.find_spec("tqdm") is not None
    if not enabled:
        return _NoBar()
    from skyroute._extras import require

    tqdm = require("tqdm", "bench", "--progress").tqdm
    return tqdm(total=total, unit="seed", file=sys.stderr, dynamic_ncols=True)


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def run_study(
    scenarios: Sequence[str],
    planners: Sequence[str],
    seeds: int = 1000,
    first_seed: int = 1,
    workers: int = 2,
    dask_address: str | None = None,
    unknown_range: float | None = None,
    *,
    progress: bool | None = False,
    batch: int | None = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Runs the study; returns (summary rows, per-seed records), the records in task
    order (scenario, then seed) however they ran.

    ``workers`` local threads (the core releases the GIL), or the Dask scheduler at
    ``dask_address``, which gets the seeds in batches of ``batch`` (default: about four
    batches per worker thread). ``progress``: a progress bar on stderr (``None``: when it
    is a terminal). Ctrl-C raises :class:`StudyInterrupted` with the seeds that finished.
    """
    unknown = [p for p in planners if p not in skyroute.PLANNERS]
    if unknown:
        raise skyroute.UnknownPlannerError(
            f"unknown planner(s) {', '.join(unknown)} (choose from {', '.join(skyroute.PLANNERS)})",
            field="planners",
            value=",".join(unknown),
        )
    if batch is not None and batch < 1:
        raise skyroute.ParameterError(
            f"batch = {batch}: must be >= 1", field="batch", value=str(batch)
        )
    tasks = [(s, seed) for s in scenarios for seed in range(first_seed, first_seed + seeds)]
    done: list[list[dict[str, Any]] | None] = [None] * len(tasks)
    bar = _progress(len(tasks), progress)

    def finished() -> list[dict[str, Any]]:
        # Whole seeds, in task order, up to the first one not finished.
        out: list[dict[str, Any]] = []
        for res in done:
            if res is None:
                break
            out.extend(res)
        return out

    try:
        if dask_address:
            _run_on_dask(dask_address, tasks, planners, unknown_range, batch, done, bar)
        else:
            with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
                futures = [
                    pool.submit(run_seed, s, seed, planners, unknown_range) for s, seed in tasks
                ]
                try:
                    for i, f in enumerate(futures):
                        done[i] = f.result()
                        bar.update(1)
                except KeyboardInterrupt:
                    pool.shutdown(wait=True, cancel_futures=True)
                    raise
    except KeyboardInterrupt:
        records = finished()
        raise StudyInterrupted(summarise(records), records) from None
    finally:
        bar.close()
    records = finished()
    return summarise(records), records


def _run_on_dask(
    address: str,
    tasks: Sequence[tuple[str, int]],
    planners: Sequence[str],
    unknown_range: float | None,
    batch: int | None,
    done: list[list[dict[str, Any]] | None],
    bar: Any,
) -> None:
    from skyroute._extras import require

    distributed = require("dask.distributed", "dask", "--dask")
    with distributed.Client(address) as client:
        threads = max(1, sum(client.nthreads().values()))
        size = batch or max(1, -(-len(tasks) // (4 * threads)))
        starts = list(range(0, len(tasks), size))
        futures = client.map(
            run_batch,
            [tasks[i : i + size] for i in starts],
            planners=list(planners),
            unknown_range=unknown_range,
            pure=False,
        )
        index = {f.key: i for f, i in zip(futures, starts, strict=True)}
        try:
            for f in distributed.as_completed(futures):
                res = f.result()
                first = index[f.key]
                for k, r in enumerate(res):
                    done[first + k] = r
                bar.update(len(res))
        except KeyboardInterrupt:
            client.cancel(futures)
            raise


COLUMNS = [
    ("scenario", "{}"),
    ("planner", "{}"),
    ("runs", "{}"),
    ("success", "{:.1%}"),
    ("success_solvable", "{:.1%}"),
    ("collisions", "{}"),
    ("trap_rate", "{:.1%}"),
    ("trap_C1", "{:.1%}"),
    ("trap_C2", "{:.1%}"),
    ("trap_C3", "{:.1%}"),
    ("trap_C4", "{:.1%}"),
    ("trap_C5", "{:.1%}"),
    ("length_ratio", "{:.3f}"),
    ("escapes", "{:.2f}"),
    ("time_ms_median", "{:.3f}"),
]


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """A Markdown table of the summary rows."""
    head = "| " + " | ".join(c for c, _ in COLUMNS) + " |"
    sep = "|" + "|".join("---" for _ in COLUMNS) + "|"
    lines = [head, sep]
    for r in rows:
        lines.append("| " + " | ".join(f.format(r[c]) for c, f in COLUMNS) + " |")
    return "\n".join(lines)


def write_outputs(
    rows: Sequence[dict[str, Any]], records: Sequence[dict[str, Any]], out_dir: Path
) -> None:
    """Writes ``study.csv`` (summary), ``study-seeds.csv`` (per seed) and ``study.json``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, data in (("study.csv", rows), ("study-seeds.csv", records)):
        if not data:
            continue
        with open(out_dir / name, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(data[0].keys()))
            w.writeheader()
            w.writerows(data)
    (out_dir / "study.json").write_text(json.dumps({"summary": rows, "seeds": records}, indent=1))


def add_subcommands(sub: Any) -> None:
    """Registers ``skyroute study`` on an argparse subparsers object."""
    p = sub.add_parser(
        "study",
        help="run every planner over many seeds of a random scenario",
        description=__doc__.split("\n\n")[0] if __doc__ else None,
    )
    _arguments(p)
    p.set_defaults(func=_run)


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scenario",
        action="append",
        help="shipped scenario name, or a file with [world.random] (repeatable; "
        "default: paper-2d and paper-3d)",
    )
    p.add_argument("--planners", default=None, help="comma-separated planners (default: all)")
    p.add_argument("--seeds", type=int, default=1000, help="seeds per scenario (default 1000)")
    p.add_argument("--first-seed", type=int, default=1, help="first seed (default 1)")
    p.add_argument("--workers", type=int, default=2, help="local threads (default 2)")
    p.add_argument("--dask", metavar="ADDRESS", default=None, help="run on this Dask scheduler")
    p.add_argument(
        "--batch",
        type=int,
        metavar="N",
        default=None,
        help="seeds per Dask task (default: about four tasks per worker thread)",
    )
    p.add_argument(
        "--ompl-log",
        type=Path,
        metavar="FILE",
        default=None,
        help="also write the runs in OMPL's benchmark log format (one file per scenario: "
        "FILE-<scenario> when there are several), for Planner Arena and "
        "ompl_benchmark_statistics.py",
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="a progress bar on stderr (default: when stderr is a terminal)",
    )
    p.add_argument(
        "--unknown",
        type=float,
        metavar="RANGE",
        default=None,
        help="unknown environment: fly with this sensor range (m)",
    )
    p.add_argument(
        "--out-dir", type=Path, default=Path("bench-out/study"), help="where CSV/JSON go"
    )


def _run(args: argparse.Namespace) -> int:
    if args.seeds < 1:
        raise skyroute.ParameterError(
            f"--seeds = {args.seeds}: must be >= 1", field="--seeds", value=str(args.seeds)
        )
    planners = args.planners.split(",") if args.planners else list(skyroute.PLANNERS)
    scenarios = args.scenario or ["paper-2d", "paper-3d"]
    t0 = time.perf_counter()
    status = 0
    try:
        rows, records = run_study(
            scenarios,
            planners,
            args.seeds,
            args.first_seed,
            args.workers,
            args.dask,
            args.unknown,
            progress=args.progress,
            batch=args.batch,
        )
    except StudyInterrupted as stop:
        rows, records, status = stop.rows, stop.records, 130
        seeds_done = len({(r["scenario"], r["seed"]) for r in records})
        print(f"interrupted: writing the {seeds_done} seeds that finished", file=sys.stderr)
    total_s = time.perf_counter() - t0
    print(format_table(rows))
    write_outputs(rows, records, args.out_dir)
    names = [str(args.out_dir / n) for n in ("study.csv", "study-seeds.csv", "study.json")]
    if args.ompl_log is not None:
        from skyroute.bench.ompl_log import write_logs

        setups = {}
        for name in scenarios:
            scn = _load(name)
            setups[scn.name] = json.dumps(scn.to_dict(), sort_keys=True)
        logs = write_logs(
            args.ompl_log,
            records,
            setups,
            total_s=total_s,
            seeds=args.seeds,
            first_seed=args.first_seed,
            unknown_range=args.unknown,
        )
        names += [str(p) for p in logs]
    print(f"wrote {', '.join(names)}", file=sys.stderr)  # a message: the table is the data
    return status


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m skyroute.bench.study", description=__doc__)
    _arguments(p)
    return _run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
