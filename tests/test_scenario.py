"""Loading scenarios: TOML and JSON, files and strings, geodetic keys, MovingAI maps."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import skyroute
from skyroute import scenario as scenario_mod

GEO = """
name = "geo"
[world]
bounds = [[-100, 100], [-100, 100]]
[[world.obstacles]]
kind = "circle"
center_geo = [47.397742, 8.545594]
radius = 10
[mission]
start = [-90, -90]
goal = [90, 90]
[geo]
origin = [47.397742, 8.545594, 488.0]
"""


def test_toml_and_json_strings_agree(base_2d: str) -> None:
    a = skyroute.loads_scenario(base_2d)
    raw = {
        "name": "tiny-2d",
        "world": {
            "bounds": [[0, 20], [0, 20]],
            "resolution": 1.0,
            "obstacles": [{"kind": "circle", "center": [10, 10], "radius": 3}],
        },
        "uav": {"radius": 0.5, "margin": 0.5},
        "mission": {"start": [1, 1], "goal": [18, 18]},
        "planner": {"name": "astar"},
    }
    b = skyroute.loads_scenario(json.dumps(raw), format="json")
    assert a.to_dict() == b.to_dict()


def test_json_file(tmp_path: Path, base_2d: str) -> None:
    d = {
        "world": {"bounds": [[0, 10], [0, 10]]},
        "mission": {"start": [1, 1], "goal": [9, 9]},
    }
    p = tmp_path / "s.json"
    p.write_text(json.dumps(d))
    s = skyroute.load_scenario(p)
    assert s.dim == 2 and s.name == "scenario"


def test_bad_format_argument(base_2d: str) -> None:
    with pytest.raises(ValueError, match="format"):
        skyroute.loads_scenario(base_2d, format="yaml")  # type: ignore[arg-type]


def test_shipped_scenarios_are_the_repository_ones(scenarios_dir: Path) -> None:
    """One copy: scenarios/ at the root is a symlink to the package's scenarios, which the
    wheel ships and :func:`skyroute.scenario_path` reads."""
    shipped_dir = skyroute.scenario_path("paper-2d").parent
    assert scenarios_dir.is_symlink()
    assert scenarios_dir.resolve() == shipped_dir.resolve()
    assert sorted(p.name for p in shipped_dir.glob("*.toml")) == [
        "mission-3d.toml",
        "paper-2d.toml",
        "paper-3d.toml",
        "sf-combined.toml",
        "sf-terrain.toml",
        "west-oakland.toml",
    ]
    assert len(list(shipped_dir.glob("traps/*.toml"))) == 8


@pytest.mark.parametrize(
    "path", sorted(Path(__file__).resolve().parents[1].glob("scenarios/**/*.toml"))
)
def test_every_repository_scenario_loads(path: Path) -> None:
    s = skyroute.load_scenario(path)
    assert s.dim in (2, 3)
    assert len(s.start) == s.dim


def test_geo_keys_go_through_resolve_geo(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[dict[str, Any]] = []

    def fake(raw: dict[str, Any]) -> dict[str, Any]:
        seen.append(raw)
        out = json.loads(json.dumps(raw))
        ob = out["world"]["obstacles"][0]
        del ob["center_geo"]
        ob["center"] = [1.0, 2.0]
        return out

    monkeypatch.setattr(scenario_mod, "_geo_resolver", lambda: fake)
    s = skyroute.loads_scenario(GEO)
    assert seen and seen[0]["world"]["obstacles"][0]["center_geo"] == [47.397742, 8.545594]
    assert s.obstacles[0]["center"] == [1.0, 2.0]


def test_without_a_geo_module_the_key_is_unknown(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(scenario_mod, "_geo_resolver", lambda: None)
    with pytest.raises(skyroute.UnknownKeyError) as e:
        skyroute.loads_scenario(GEO)
    assert e.value.field is not None and e.value.field.endswith("center_geo")


def test_geo_keys_with_the_real_resolver(write: Callable[[str, str], Path]) -> None:
    if scenario_mod._geo_resolver() is None:
        pytest.skip("skyroute.geo is not installed")
    s = skyroute.load_scenario(write("geo.toml", GEO))
    (c,) = s.obstacles
    assert abs(c["center"][0]) < 1e-6 and abs(c["center"][1]) < 1e-6
    assert s.geo_origin == (47.397742, 8.545594, 488.0)


def test_syntax_errors_in_geo_files_still_come_from_the_core() -> None:
    with pytest.raises(skyroute.ScenarioSyntaxError) as e:
        skyroute.loads_scenario(GEO.replace("radius = 10", "radius = = 10"))
    assert e.value.line == 8


def test_movingai_map_relative_to_the_file(tmp_path: Path) -> None:
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "tiny.map").write_text(
        "type octile\nheight 4\nwidth 5\nmap\n.....\n.@@@.\n.....\n.....\n"
    )
    text = """
[world]
bounds = [[0, 4], [0, 3]]
[world.map]
movingai = "maps/tiny.map"
[uav]
radius = 0.0
margin = 0.0
[mission]
start = [0, 0]
goal = [4, 3]
"""
    p = tmp_path / "grid.toml"
    p.write_text(text)
    s = skyroute.load_scenario(p)
    assert s.to_dict()["map"] == "maps/tiny.map"
    base = skyroute.loads_scenario(text, base_dir=tmp_path)
    assert base.to_dict()["map"] == "maps/tiny.map"
    with pytest.raises(skyroute.FileError):
        skyroute.loads_scenario(text)  # no base_dir: the map is not found
    blocked = text.replace("start = [0, 0]", "start = [2, 1]")
    with pytest.raises(skyroute.EndpointError) as e:
        skyroute.loads_scenario(blocked, base_dir=tmp_path)
    assert e.value.field == "mission.start"
