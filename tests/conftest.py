"""Shared fixtures: the repository's scenarios, the MovingAI benchmarks in shared/, and a
headless matplotlib backend."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

import skyroute  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"
MOVINGAI = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "movingai"

BASE_2D = """
name = "tiny-2d"
[world]
bounds = [[0, 20], [0, 20]]
resolution = 1.0
[[world.obstacles]]
kind = "circle"
center = [10, 10]
radius = 3
[uav]
radius = 0.5
margin = 0.5
[mission]
start = [1, 1]
goal = [18, 18]
[planner]
name = "astar"
"""


@pytest.fixture(scope="session")
def scenarios_dir() -> Path:
    return SCENARIOS


@pytest.fixture(scope="session")
def movingai_dir() -> Path:
    """shared/benchmarks/movingai beside the repository; the tests fail loudly without it."""
    if not (MOVINGAI / "2d").is_dir() or not (MOVINGAI / "3d").is_dir():
        pytest.fail(
            f"MovingAI benchmarks not found at {MOVINGAI} "
            "(shared/benchmarks/movingai must sit beside the repository)"
        )
    return MOVINGAI


@pytest.fixture()
def base_2d() -> str:
    return BASE_2D


@pytest.fixture()
def scenario_2d() -> skyroute.Scenario:
    return skyroute.loads_scenario(BASE_2D)


@pytest.fixture(scope="session")
def paper_2d() -> skyroute.Scenario:
    return skyroute.load_scenario(SCENARIOS / "paper-2d.toml")


@pytest.fixture(scope="session")
def paper_3d() -> skyroute.Scenario:
    return skyroute.load_scenario(SCENARIOS / "paper-3d.toml")


@pytest.fixture()
def write(tmp_path: Path) -> Callable[[str, str], Path]:
    """Writes a text file under tmp_path and returns its path."""

    def _write(name: str, text: str) -> Path:
        p = tmp_path / name
        p.write_text(text, encoding="utf-8")
        return p

    return _write
