"""The planners' parameters are declared once, in the core: the docs tables are written
from the declarations (tools/param_tables.py) and must be current, the CLI prints them,
every declared default is what the planner reads, and the old names still read."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import skyroute
from skyroute.cli import main

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tools import param_tables  # noqa: E402


def test_the_docs_tables_are_written_from_the_declarations():
    assert param_tables.main(["--check"]) == 0, "run python tools/param_tables.py"


@pytest.mark.parametrize("planner", skyroute.PLANNERS)
def test_every_page_lists_every_declared_parameter(planner):
    page = (ROOT / "docs" / "planners" / f"{planner}.md").read_text(encoding="utf-8")
    rows = set(re.findall(r"^\| `(\w+)`", page, re.M))
    declared = {p["name"] for g in skyroute.planner_params(planner)["groups"] for p in g["params"]}
    assert declared <= rows


def test_cli_prints_the_declarations_as_json(capsys):
    assert main(["planners", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [p["name"] for p in doc["planners"]] == list(skyroute.PLANNERS)
    assert doc == skyroute.planner_params()


def test_cli_lists_one_planners_parameters(capsys):
    assert main(["planners", "hybrid"]) == 0
    out = capsys.readouterr().out
    assert "d_exit_m (alias d_exit) = rho0_m + step_m" in out
    assert "max_escapes = 3  [>= 0]" in out
    assert main(["planners", "nope"]) == 2
    assert "unknown planner 'nope'" in capsys.readouterr().err


def _scenario():
    return skyroute.scenario_path("paper-2d")


def _same(a: skyroute.Plan, b: skyroute.Plan) -> bool:
    """The same plan, but for the wall-clock timings."""
    return (
        a.status == b.status
        and a.length == b.length
        and np.array_equal(a.path, b.path)
        and a.to_dict()["waypoints"] == b.to_dict()["waypoints"]
        and [e["kind"] for e in a.to_dict()["events"]] == [e["kind"] for e in b.to_dict()["events"]]
    )


@pytest.mark.parametrize(
    ("planner", "old", "new", "value"),
    [
        ("apf_improved", "step", "step_m", 0.4),
        ("apf_improved", "rho0", "rho0_m", 4.0),
        ("apf_classic", "d_star", "d_star_m", 8.0),
        ("hybrid", "d_exit", "d_exit_m", 3.0),
        ("astar", "waypoint_tolerance", "waypoint_tolerance_m", 0.2),
    ],
)
def test_an_old_name_plans_exactly_as_the_new_one(planner, old, new, value):
    a = skyroute.plan(_scenario(), planner=planner, **{old: value})
    b = skyroute.plan(_scenario(), planner=planner, **{new: value})
    assert _same(a, b)


def test_a_name_and_its_alias_together_are_refused():
    with pytest.raises(skyroute.ParameterError, match="given twice"):
        skyroute.plan(_scenario(), planner="apf_improved", step=0.4, step_m=0.5)


def test_values_are_validated_from_the_declaration():
    with pytest.raises(skyroute.ParameterError, match=r"gamma_max_deg.*in \(0, 90\]"):
        skyroute.plan(skyroute.scenario_path("paper-3d"), planner="apf3d_planes", gamma_max_deg=91)
    with pytest.raises(skyroute.ParameterError, match=r"kappa.*in \[0, 1\]"):
        skyroute.plan(_scenario(), planner="apf_improved", kappa=1.5)


def test_the_declared_fixed_defaults_are_the_defaults_read():
    # Giving every fixed default explicitly plans the same as giving nothing.
    for planner in skyroute.PLANNERS:
        given = {
            p["name"]: p["default_value"]
            for g in skyroute.planner_params(planner)["groups"]
            for p in g["params"]
            if "default_value" in p
        }
        a = skyroute.plan(_scenario(), planner=planner)
        b = skyroute.plan(_scenario(), planner=planner, **given)
        assert _same(a, b), planner


def test_an_old_name_is_read_not_ignored():
    default = skyroute.plan(_scenario(), planner="apf_improved")
    old = skyroute.plan(_scenario(), planner="apf_improved", step=0.4)
    assert not _same(default, old)
