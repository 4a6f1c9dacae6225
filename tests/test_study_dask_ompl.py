"""The study's run machinery: OMPL's benchmark log (read back by OMPL's own reader when
the ompl wheel is installed, and by the grammar's parser), Dask batches with the same
records as a local run, partial results on Ctrl-C, the progress bar."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from skyroute.bench import ompl_log, study

PLANNERS = ["astar", "apf_improved", "hybrid"]


def _without_times(records):
    return [{k: v for k, v in r.items() if k != "time_s"} for r in records]


def test_the_cli_writes_an_ompl_log_that_ompls_reader_loads(tmp_path: Path) -> None:
    log = tmp_path / "paper-2d.log"
    rc = study.main(
        ["--scenario", "paper-2d", "--planners", ",".join(PLANNERS), "--seeds", "4"]
        + ["--out-dir", str(tmp_path), "--ompl-log", str(log), "--no-progress"]
    )
    assert rc == 0
    text = log.read_text()
    parsed = ompl_log.parse_log(text)
    assert parsed["experiment"] == "paper-2d" and parsed["runs_per_planner"] == 4
    assert [p["name"] for p in parsed["planners"]] == [f"skyroute_{p}" for p in PLANNERS]
    records = json.loads((tmp_path / "study.json").read_text())["seeds"]
    for planner in parsed["planners"]:
        name = planner["name"].removeprefix("skyroute_")
        mine = [r for r in records if r["planner"] == name]
        assert [int(r["seed"]) for r in planner["runs"]] == [r["seed"] for r in mine]
        assert [r["solved"] for r in planner["runs"]] == [
            str(int(r["status"] == "exact")) for r in mine
        ]
        assert [float(r["solution length"]) for r in planner["runs"]] == [r["length"] for r in mine]
    assert json.loads(parsed["setup"])["name"] == "paper-2d"

    stats = pytest.importorskip("ompl._benchmark_statistics")
    db = tmp_path / "bench.db"
    stats.readBenchmarkLog(str(db), [str(log)], False)
    stats.computeViews(str(db), False)
    with sqlite3.connect(db) as c:
        (runs,) = c.execute("SELECT COUNT(*) FROM runs").fetchone()
        names = [n for (n,) in c.execute("SELECT name FROM plannerConfigs ORDER BY id")]
        (astar_solved,) = c.execute(
            "SELECT SUM(solved) FROM runs JOIN plannerConfigs ON runs.plannerid = "
            "plannerConfigs.id WHERE plannerConfigs.name = 'skyroute_astar'"
        ).fetchone()
        best = c.execute("SELECT COUNT(*) FROM bestPlannerConfigs").fetchone()[0]
    assert runs == 4 * len(PLANNERS) and names == [f"skyroute_{p}" for p in PLANNERS]
    assert astar_solved == sum(
        1 for r in records if r["planner"] == "astar" and r["status"] == "exact"
    )
    assert best == len(PLANNERS)


def test_a_malformed_log_is_refused_naming_the_line() -> None:
    with pytest.raises(ValueError, match="line 2"):
        ompl_log.parse_log("skyroute version 0.1.0\nNot an experiment\n")


def test_dask_batches_give_the_local_records_in_order() -> None:
    distributed = pytest.importorskip("distributed")
    _, local = study.run_study(["paper-2d"], PLANNERS, seeds=5, workers=1)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        _, remote = study.run_study(
            ["paper-2d"], PLANNERS, seeds=5, dask_address=cluster.scheduler_address, batch=2
        )
    assert _without_times(remote) == _without_times(local)


def test_ctrl_c_keeps_the_seeds_that_finished(monkeypatch, tmp_path: Path, capsys) -> None:
    real = study.run_seed

    def interrupted_at_seed_3(scenario, seed, planners, unknown_range=None):
        if seed == 3:
            raise KeyboardInterrupt
        return real(scenario, seed, planners, unknown_range)

    monkeypatch.setattr(study, "run_seed", interrupted_at_seed_3)
    with pytest.raises(study.StudyInterrupted) as stop:
        study.run_study(["paper-2d"], ["astar"], seeds=6, workers=1)
    assert [r["seed"] for r in stop.value.records] == [1, 2]
    assert stop.value.rows[0]["runs"] == 2
    rc = study.main(
        ["--scenario", "paper-2d", "--planners", "astar", "--seeds", "6", "--workers", "1"]
        + ["--out-dir", str(tmp_path), "--no-progress"]
    )
    assert rc == 130
    assert "interrupted: writing the 2 seeds that finished" in capsys.readouterr().err
    assert len(json.loads((tmp_path / "study.json").read_text())["seeds"]) == 2


def test_the_progress_bar_counts_seeds(capsys) -> None:
    pytest.importorskip("tqdm")
    study.run_study(["paper-2d"], ["astar"], seeds=3, workers=1, progress=True)
    err = capsys.readouterr().err
    assert "3/3" in err and "seed" in err


def test_a_batch_below_one_is_refused() -> None:
    import skyroute

    with pytest.raises(skyroute.ParameterError, match="batch"):
        study.run_study(["paper-2d"], ["astar"], seeds=1, batch=0)
