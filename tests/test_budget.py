"""Budgets and hostile input (issue 16): arguments checked before allocation, the memory
budget, the deadline bounding the whole run, corrupt map files and non-finite costs. The
nastiest inputs also run in a subprocess, to show that none of them aborts the
interpreter."""

from __future__ import annotations

import math
import random
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import skyroute

BIG_3D = """
[world]
bounds = [[0, 1000], [0, 1000], [0, 1000]]
resolution = 1.5
[mission]
start = [1, 1, 1]
goal = [900, 900, 900]
"""


# --- arguments before allocation ---------------------------------------------------------


@pytest.mark.parametrize("bad", [None, 3, 2.5, object()])
def test_start_of_the_wrong_type_is_a_type_error_naming_it(bad: object) -> None:
    with pytest.raises(TypeError) as e:
        skyroute.astar(np.zeros((4, 4), dtype=bool), bad, (1, 1))  # type: ignore[arg-type]
    assert str(e.value).startswith("start must be a sequence of 2 integers, got ")
    with pytest.raises(TypeError, match=r"^goal\[1\] must be an integer, got 1.5"):
        skyroute.astar(np.zeros((4, 4), dtype=bool), (0, 0), (1, 1.5))  # type: ignore[arg-type]


def test_huge_coordinate_is_a_skyroute_error_naming_start() -> None:
    with pytest.raises(skyroute.EndpointError) as e:
        skyroute.astar(np.zeros((4, 4), dtype=bool), (2**70, 0), (1, 1))
    assert e.value.field == "start"
    assert str(2**70) in str(e.value)
    with pytest.raises(skyroute.EndpointError, match="outside the grid"):
        skyroute.astar(np.zeros((4, 4), dtype=bool), (0, 0), (4, 0))
    # numpy integers are integers.
    plan = skyroute.astar(np.zeros((4, 4), dtype=bool), np.array([0, 0]), (np.int64(3), 3))
    assert plan.status == "exact"


def test_counts_never_overflow() -> None:
    occ = np.zeros((8, 8), dtype=bool)
    assert skyroute.astar(occ, (0, 0), (7, 7), max_expansions=2**70).status == "exact"
    with pytest.raises(skyroute.InvalidValueError) as e:
        skyroute.astar(occ, (0, 0), (7, 7), max_expansions=-(2**70))
    assert e.value.field == "max_expansions"
    with pytest.raises(TypeError, match="max_expansions must be an integer"):
        skyroute.astar(occ, (0, 0), (7, 7), max_expansions=1.5)  # type: ignore[arg-type]
    scn = skyroute.loads_scenario(BIG_3D.replace("1000", "20").replace("900", "15"))
    assert skyroute.plan(scn, "apf_classic", max_steps=2**80).status in skyroute.STATUSES


def test_huge_arrays_are_refused_before_they_are_read() -> None:
    t = time.perf_counter()
    view = np.broadcast_to(np.zeros(1, dtype=bool), (2**20, 2**20))
    with pytest.raises(skyroute.MemoryBudgetError) as e:
        skyroute.astar(view, (0, 0), (5, 5))
    msg = str(e.value)
    assert e.value.field == "occupancy"
    assert "nodes" in msg and "bytes" in msg and "max_memory_mb" in msg
    wide = np.broadcast_to(np.zeros(1, dtype=np.uint8), (60_000, 60_000))
    with pytest.raises(skyroute.MemoryBudgetError, match="3600240004 nodes"):
        skyroute.astar(wide, (0, 0), (5, 5))
    # Start and goal come first: a bad start on a huge array is the start's error.
    with pytest.raises(TypeError, match="^start"):
        skyroute.astar(view, None, (5, 5))  # type: ignore[arg-type]
    # An explicit budget.
    with pytest.raises(skyroute.MemoryBudgetError):
        skyroute.astar(np.zeros((1000, 1000), dtype=bool), (0, 0), (5, 5), max_memory_mb=1)
    assert time.perf_counter() - t < 5.0


# --- the memory budget and the deadline of a scenario ------------------------------------


def test_the_issue_world_is_a_memory_error_quickly() -> None:
    scn = skyroute.loads_scenario(BIG_3D)
    t = time.perf_counter()
    for planner in ("astar", "theta_star", "hybrid"):
        # The dense grid (auto plans a world this large on the sparse lattice).
        with pytest.raises(skyroute.MemoryBudgetError) as e:
            skyroute.plan(scn, planner, max_memory_mb=2000, grid="dense")
        assert e.value.field == "world.resolution"
        assert "296740963 nodes" in str(e.value)
    assert time.perf_counter() - t < 2.0
    with pytest.raises(skyroute.InvalidValueError) as bad:
        skyroute.plan(scn, "astar", max_memory_mb=-1)
    assert "max_memory_mb" in str(bad.value)
    in_file = skyroute.loads_scenario(
        BIG_3D + '\n[planner]\nname = "astar"\nmax_memory_mb = 100\nparams = { grid = "dense" }\n'
    )
    with pytest.raises(skyroute.MemoryBudgetError):
        skyroute.plan(in_file)


def test_deadline_bounds_the_whole_run() -> None:
    # 20,000 copies of one cylinder and a fine 2D grid: rasterising and the obstacle index
    # used to run outside the deadline.
    copies = ",\n".join(
        ['{ kind = "cylinder", center = [30, 30, 0], radius = 8, height = 25 }'] * 20000
    )
    scn = skyroute.loads_scenario(
        "[world]\nbounds = [[0, 60], [0, 60], [0, 30]]\nresolution = 0.25\n"
        f"obstacles = [\n{copies}\n]\n[mission]\nstart = [2, 2, 2]\ngoal = [58, 58, 2]\n"
    )
    for planner in skyroute.PLANNERS:
        t = time.perf_counter()
        plan = skyroute.plan(scn, planner, deadline_s=0.05)
        elapsed = time.perf_counter() - t
        assert plan.status in skyroute.STATUSES
        # Generous slack on a shared 2-core machine; the strict +10 % is measured by
        # `cargo bench -p skyroute-core --bench termination`.
        assert elapsed < 0.05 + 1.0, (planner, elapsed)


# --- corrupt map files -------------------------------------------------------------------


def _maps() -> dict[str, bytes]:
    rows = "".join(
        "".join("@" if (x + y) % 5 == 0 else "." for x in range(8)) + "\n" for y in range(6)
    )
    voxels = "".join(f"{i % 6} {i % 5} {i % 4}\n" for i in range(20))
    return {
        "m.map": f"type octile\nheight 6\nwidth 8\nmap\n{rows}".encode(),
        "m.3dmap": f"voxel 6 5 4\n{voxels}".encode(),
    }


def _corrupt(rng: random.Random, data: bytes) -> bytes:
    d = bytearray(data)
    kind = rng.randrange(5)
    if kind == 0:
        d[rng.randrange(len(d))] = rng.randrange(256)
    elif kind == 1:
        del d[rng.randrange(len(d)) :]
    elif kind == 2:
        i = rng.randrange(len(d))
        d[i:i] = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
    else:
        words = d.decode("latin-1").split(" ")
        i = rng.randrange(len(words))
        words[i] = rng.choice(["4294967297", "18446744073709551615", "-5", "0", "9" * 30])
        d = bytearray(" ".join(words).encode("latin-1"))
    return bytes(d)


def test_corrupt_movingai_files_are_typed_errors(tmp_path: Path) -> None:
    rng = random.Random(16)
    outcomes = {"ok": 0, "error": 0}
    for name, data in _maps().items():
        path = tmp_path / name
        for _ in range(300):
            path.write_bytes(_corrupt(rng, data))
            try:
                grid = skyroute.load_movingai(path, max_memory_mb=64)
            except (
                skyroute.ScenarioSyntaxError,
                skyroute.MemoryBudgetError,
                skyroute.FileError,
            ) as e:
                assert e.field, e
                outcomes["error"] += 1
            else:
                assert grid.occupancy.ndim in (2, 3)
                outcomes["ok"] += 1
    assert outcomes["error"] > 100 and outcomes["ok"] > 0, outcomes
    (tmp_path / "huge.3dmap").write_text("voxel 4294967296 4294967296 1\n1 1 0\n")
    with pytest.raises(skyroute.MemoryBudgetError, match="nodes"):
        skyroute.load_movingai(tmp_path / "huge.3dmap")
    (tmp_path / "short.map").write_text("type octile\nheight 100000\nwidth 100000\nmap\n..\n")
    with pytest.raises(skyroute.ScenarioSyntaxError, match="do not fit"):
        skyroute.load_movingai(tmp_path / "short.map")


# --- non-finite costs --------------------------------------------------------------------


def test_null_costs_read_as_nan() -> None:
    plan = skyroute.Plan(
        {"status": "exact", "path": [[0, 0], [1, 1]], "length": None, "cost": {"total": None}}
    )
    assert math.isnan(plan.length) and math.isnan(plan.cost["total"])
    scn = skyroute.loads_scenario(
        "[world]\nbounds = [[0, 20], [0, 20]]\n[cost]\nfuel_per_m = 1e308\n"
        "[mission]\nstart = [1, 1]\ngoal = [18, 18]\n"
    )
    plan = skyroute.plan(scn, "astar")
    assert not math.isfinite(plan.cost["total"])
    assert any(e["kind"] == "non_finite_cost" for e in plan.events)
    again = skyroute.Plan.from_json(plan.to_json())
    assert math.isnan(again.cost["total"])


# --- nothing aborts the interpreter ------------------------------------------------------

NASTY = textwrap.dedent(
    """
    import numpy as np, pathlib, tempfile, skyroute
    d = pathlib.Path(tempfile.mkdtemp())
    wide = np.broadcast_to(np.zeros(1, bool), (2**20, 2**20))
    big = np.broadcast_to(np.zeros(1, np.uint8), (60000, 60000))
    deep = "[planner.params]\\nx = " + "[" * 50000 + "]" * 50000 + "\\n"
    random_kind = '[world.random]\\nseed = 1\\ncount = 1\\nkind = "' + "\\U0001F681" * 60
    random_kind += '"\\nradius = [1, 2]\\n[mission]'
    calls = [
        lambda: skyroute.astar(wide, (0, 0), (1, 1)),
        lambda: skyroute.astar(big, (0, 0), (1, 1)),
        lambda: skyroute.astar(np.zeros((4, 4), bool), None, (1, 1)),
        lambda: skyroute.astar(np.zeros((4, 4), bool), (2**70, 0), (1, 1)),
        lambda: skyroute.plan(
            skyroute.loads_scenario(BIG), "astar", max_memory_mb=4000, grid="dense"
        ),
        lambda: skyroute.plan(
            skyroute.loads_scenario(BIG), "theta_star", max_memory_mb=4000, grid="dense"
        ),
        lambda: skyroute.loads_scenario('name = 1979-05-27T07:32:00Z\\n' + SMALL),
        lambda: skyroute.loads_scenario(deep + SMALL),
        lambda: skyroute.loads_scenario(SMALL.replace("[mission]", random_kind)),
    ]
    for name, text in [("a.3dmap", "voxel 4294967296 4294967296 1\\n1 1 0\\n"),
                       ("b.map", "type octile\\nheight 4294967297\\nwidth 3\\nmap\\n...\\n"),
                       ("c.map", "type octile\\nheight -1\\nwidth 3\\nmap\\n...\\n"),
                       ("d.3dmap", "voxel 3 3 3\\n5 5 5\\n")]:
        (d / name).write_text(text)
        calls.append(lambda p=d / name: skyroute.load_movingai(p))
    (d / "e.map").write_bytes(bytes(range(256)) * 8)
    calls.append(lambda: skyroute.load_movingai(d / "e.map"))
    for i, call in enumerate(calls):
        try:
            call()
        except (TypeError, skyroute.SkyrouteError) as e:
            assert "internal error" not in str(e), (i, e)
            print(i, type(e).__name__)
        else:
            raise SystemExit(f"call {i} raised nothing")
    print("survived")
    """
)


def test_nothing_aborts_the_interpreter() -> None:
    small = "[world]\nbounds = [[0, 20], [0, 20]]\n[mission]\nstart = [1, 1]\ngoal = [18, 18]\n"
    code = f"BIG = {BIG_3D!r}\nSMALL = {small!r}\n" + NASTY
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip().endswith("survived"), r.stdout + r.stderr
    assert (
        "TypeError" in r.stdout and "MemoryBudgetError" in r.stdout and "EndpointError" in r.stdout
    )
