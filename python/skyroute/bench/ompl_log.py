"""The study's runs in OMPL's benchmark log format, so that Planner Arena and OMPL's
``ompl_benchmark_statistics.py`` load skyroute's runs beside OMPL's own.

One log is one experiment (a problem): one scenario of a study, every planner's runs (one
run a seed). The format is OMPL's ``Benchmark::saveResultsToStream``:

.. code-block:: text

    skyroute version 0.1.0
    Experiment paper-2d
    2 experiment properties
    seeds INTEGER = 1000
    unknown_range REAL = nan
    Running on <host>
    Starting at <date>
    <<<|
    <the scenario, as JSON>
    |>>>
    <<<|
    <the CPU>
    |>>>
    1 is the random seed
    0 seconds per run
    0 MB per run
    1000 runs per planner
    12.3 seconds spent to collect the data
    1 enum type
    status|Unknown status|Invalid start|...|Timeout
    6 planners
    skyroute_astar
    0 common properties
    11 properties for each run
    time REAL
    ...
    1000 runs
    0.0012; 1; 5; ...;
    .

:func:`parse_log` reads the format back (written from the grammar of OMPL's benchmark
documentation; ``tests/test_study_dask_ompl.py`` checks it against OMPL's own reader when
the ``ompl`` wheel is installed).

>>> rec = {"scenario": "s", "seed": 1, "planner": "astar", "status": "exact",
...        "length": 10.0, "time_s": 0.001, "min_clearance_m": 0.5, "escapes": 0,
...        "replans": 0, "exposure": 0.0, "astar_length": 10.0, "trap": None,
...        "astar_status": "exact"}
>>> text = log_text("s", [rec], setup="{}", total_s=0.1, seeds=1)
>>> parsed = parse_log(text)
>>> parsed["experiment"], parsed["planners"][0]["name"], parsed["planners"][0]["runs"][0]["solved"]
('s', 'skyroute_astar', '1')
"""

from __future__ import annotations

import math
import platform
import socket
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import skyroute

__all__ = ["STATUS_ENUM", "log_text", "parse_log", "write_logs"]

#: OMPL's ``ompl::base::PlannerStatus`` values, in its order (the ``status`` enum).
STATUS_ENUM = (
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Approximate solution",
    "Exact solution",
    "Solved with internal planner",
    "Crash",
    "Abort",
    "Timeout",
)

#: skyroute's status -> OMPL's ``status`` enum value (a collision or a violated
#: constraint is no solution: "Unknown status"; a local minimum stopped the planner short
#: of the goal: "Abort").
_STATUS = {
    "exact": 5,
    "approximate": 4,
    "timeout": 9,
    "local_minimum": 8,
    "infeasible": 0,
    "constraint_violated": 0,
    "collision": 0,
}

#: The per-run properties: (name, SQL type, value of a record).
_PROPERTIES: tuple[tuple[str, str, Any], ...] = (
    ("time", "REAL", lambda r: r["time_s"]),
    ("solved", "BOOLEAN", lambda r: int(r["status"] == "exact")),
    ("approximate solution", "BOOLEAN", lambda r: int(r["status"] == "approximate")),
    ("status", "ENUM", lambda r: _STATUS.get(r["status"], 0)),
    ("solution length", "REAL", lambda r: r["length"]),
    ("solution clearance", "REAL", lambda r: r["min_clearance_m"]),
    ("seed", "INTEGER", lambda r: r["seed"]),
    ("escapes", "INTEGER", lambda r: r["escapes"]),
    ("replans", "INTEGER", lambda r: r["replans"]),
    ("exposure", "REAL", lambda r: r["exposure"]),
    ("astar length", "REAL", lambda r: r["astar_length"]),
)


def _value(v: Any) -> str:
    if v is None:
        return "nan"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if math.isinf(v) else repr(v))
    return str(v)


def log_text(
    scenario: str,
    records: Sequence[dict[str, Any]],
    *,
    setup: str,
    total_s: float,
    seeds: int,
    first_seed: int = 1,
    unknown_range: float | None = None,
    date: str | None = None,
) -> str:
    """The log of one scenario's ``records`` (``study.run_seed`` records)."""
    planners: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        if r["scenario"] == scenario:
            planners.setdefault(r["planner"], []).append(r)
    lines = [
        f"skyroute version {skyroute.__version__}",
        f"Experiment {scenario}",
        "2 experiment properties",
        f"seeds INTEGER = {seeds}",
        f"unknown_range REAL = {_value(unknown_range)}",
        f"Running on {socket.gethostname() or 'localhost'}",
        f"Starting at {date or time.strftime('%Y-%m-%d %H:%M:%S')}",
        "<<<|",
        setup.rstrip("\n"),
        "|>>>",
        "<<<|",
        f"{platform.processor() or platform.machine()} ({platform.system()})",
        "|>>>",
        f"{first_seed} is the random seed",
        "0 seconds per run",
        "0 MB per run",
        f"{seeds} runs per planner",
        f"{total_s!r} seconds spent to collect the data",
        "1 enum type",
        "status|" + "|".join(STATUS_ENUM),
        f"{len(planners)} planners",
    ]
    for name, rs in planners.items():
        lines += [
            f"skyroute_{name}",
            "0 common properties",
            f"{len(_PROPERTIES)} properties for each run",
        ]
        lines += [f"{prop} {kind}" for prop, kind, _ in _PROPERTIES]
        lines.append(f"{len(rs)} runs")
        for r in sorted(rs, key=lambda r: r["seed"]):
            lines.append("".join(f"{_value(get(r))}; " for _, _, get in _PROPERTIES))
        lines.append(".")
    return "\n".join(lines) + "\n"


def write_logs(
    path: Path,
    records: Sequence[dict[str, Any]],
    scenarios: dict[str, str],
    *,
    total_s: float,
    seeds: int,
    first_seed: int = 1,
    unknown_range: float | None = None,
) -> list[Path]:
    """Writes one log per scenario (``scenarios``: name -> setup text): ``path`` itself
    for one scenario, else ``path`` with ``-<scenario>`` before its suffix."""
    path.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for name, setup in scenarios.items():
        p = path if len(scenarios) == 1 else path.with_name(f"{path.stem}-{name}{path.suffix}")
        p.write_text(
            log_text(
                name,
                records,
                setup=setup,
                total_s=total_s,
                seeds=seeds,
                first_seed=first_seed,
                unknown_range=unknown_range,
            ),
            encoding="utf-8",
        )
        out.append(p)
    return out


def parse_log(text: str) -> dict[str, Any]:
    """Reads a benchmark log (the grammar ``log_text`` writes, OMPL's): the experiment,
    its properties, header values and per planner its settings, property names and runs
    (each a dict of property name -> the value's text). Raises ``ValueError`` on a
    malformed log, naming the line."""
    lines = text.split("\n")
    pos = 0

    def take() -> str:
        nonlocal pos
        if pos >= len(lines):
            raise ValueError("benchmark log: unexpected end of the log")
        pos += 1
        return lines[pos - 1]

    def expect(words: dict[int, str], line: str) -> list[str]:
        t = line.split()
        if any(len(t) <= abs(i) or t[i] != w for i, w in words.items()):
            raise ValueError(f"benchmark log line {pos}: expected {words}, got {line!r}")
        return t

    def block() -> str:
        if not take().startswith("<<<|"):
            raise ValueError(f"benchmark log line {pos}: expected <<<|")
        body = []
        while not (line := take()).startswith("|>>>"):
            body.append(line)
        return "\n".join(body)

    out: dict[str, Any] = {"version": " ".join(expect({1: "version"}, take()))}
    out["experiment"] = " ".join(expect({0: "Experiment"}, take())[1:])
    n = int(expect({-2: "experiment", -1: "properties"}, take())[0])
    out["properties"] = dict(take().split(" = ", 1) for _ in range(n))
    out["host"] = expect({0: "Running", 1: "on"}, take())[-1]
    out["date"] = " ".join(expect({0: "Starting", 1: "at"}, take())[2:])
    out["setup"], out["cpu"] = block(), block()
    out["seed"] = expect({-2: "random", -1: "seed"}, take())[0]
    out["time_limit"] = float(expect({-3: "seconds", -2: "per", -1: "run"}, take())[0])
    out["memory_limit"] = float(expect({-3: "MB", -2: "per", -1: "run"}, take())[0])
    out["runs_per_planner"] = int(expect({-3: "runs", -2: "per", -1: "planner"}, take())[0])
    out["total_time"] = float(expect({-3: "collect", -2: "the", -1: "data"}, take())[0])
    enums = int(expect({-2: "enum"}, take())[0])
    out["enums"] = {(e := take().split("|"))[0]: e[1:] for _ in range(enums)}
    out["planners"] = []
    for _ in range(int(expect({-1: "planners"}, take())[0])):
        name = take()
        settings = [take() for _ in range(int(take().split()[0]))]
        props = [" ".join(take().split()[:-1]) for _ in range(int(take().split()[0]))]
        runs = []
        for _ in range(int(expect({-1: "runs"}, take())[0])):
            values = take().split("; ")[:-1]
            if len(values) != len(props):
                raise ValueError(
                    f"benchmark log line {pos}: {len(values)} values for {len(props)} properties"
                )
            runs.append(dict(zip(props, values, strict=True)))
        if take().strip() != ".":
            raise ValueError(f"benchmark log line {pos}: expected '.' after the runs")
        out["planners"].append(
            {"name": name, "settings": settings, "properties": props, "runs": runs}
        )
    return out
