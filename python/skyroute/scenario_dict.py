"""Scenarios as dicts: :meth:`skyroute.Scenario.from_dict` reads the scenario-file
structure (what ``tomllib`` makes of a scenario file, geodetic keys included) or the
resolved form :meth:`skyroute.Scenario.to_dict` returns, so that
``Scenario.from_dict(s.to_dict())`` plans as ``s`` does.

The resolved form lists every obstacle, the generated ones after the file's own; with
its ``random`` generator, the file's own come back with the generator (so the result
re-seeds) when that regenerates the same obstacles, and all of them as the file's own
otherwise. A MovingAI map comes back by its path; a terrain comes back inline (its
``resolution`` and ``heights``, however the file gave it).

>>> import skyroute
>>> s = skyroute.load_scenario(skyroute.scenario_path("paper-2d"))
>>> file_dict(s.to_dict())["mission"]
{'start': [1.0, 0.0], 'goal': [100.0, 100.0]}
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from skyroute.errors import ShapeError

__all__ = ["file_dict", "from_dict", "is_resolved"]

_KEYS = {
    "uav": (
        "radius",
        "margin",
        "sensor_range",
        "v_min",
        "v_max",
        "a_max",
        "mass_kg",
        "hover_power_w",
    ),
    "cost": ("w_threat", "w_fuel", "fuel_per_m", "fuel_per_m_climb", "fuel_per_m_descent"),
    "planner": ("name", "max_steps", "max_expansions", "deadline_s", "max_memory_mb", "params"),
    "obstacle": (
        "kind",
        "center",
        "radius",
        "height",
        "min",
        "max",
        "vertices",
        "holes",
        "floor",
        "ceiling",
    ),
    "threat": ("kind", "center", "radius", "intensity", "r50", "band", "masking", "mast_height"),
}


def _pick(d: Any, keys: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(d, Mapping):
        return {}
    return {k: d[k] for k in keys if d.get(k) is not None}


def is_resolved(data: Mapping[str, Any]) -> bool:
    """True for the resolved form (``Scenario.to_dict()``, a plan's ``"scenario"``):
    ``dim`` and ``bounds`` at the top, where a scenario file has ``[world]``."""
    return "world" not in data and "dim" in data and "bounds" in data


def file_dict(
    resolved: Mapping[str, Any],
    base_dir: str | Path | None = None,
    *,
    generator: bool = True,
) -> dict[str, Any]:
    """The scenario-file structure of a resolved scenario dict: loading it gives the
    scenario back (``file_dict(s.to_dict())`` read by the loader resolves to
    ``s.to_dict()``), the generator ``[world.random]`` included when it regenerates the
    generated obstacles (else they are all the file's own). ``generator=False`` makes
    every obstacle explicit (the viewer edits them one by one)."""
    doc = _plain_file_dict(resolved)
    random = resolved.get("random")
    obstacles = doc["world"]["obstacles"]
    if generator and isinstance(random, Mapping) and isinstance(random.get("count"), int):
        from skyroute.scenario import loads_scenario

        # Generated obstacles follow the file's own: try the generator on the first ones.
        fixed = max(0, len(obstacles) - random["count"])
        trial = {**doc, "world": {**doc["world"], "obstacles": obstacles[:fixed]}}
        trial["world"]["random"] = {k: v for k, v in random.items() if v is not None}
        try:
            s = loads_scenario(json.dumps(trial), "json", base_dir=base_dir)
        except ValueError:
            s = None
        if s is not None and s.to_dict()["obstacles"] == resolved.get("obstacles"):
            return trial
    return doc


def _plain_file_dict(resolved: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`file_dict` with every obstacle the file's own."""
    world: dict[str, Any] = {
        "bounds": resolved["bounds"],
        "obstacles": [_pick(o, _KEYS["obstacle"]) for o in resolved.get("obstacles") or []],
        "threats": [_pick(t, _KEYS["threat"]) for t in resolved.get("threats") or []],
    }
    if resolved.get("resolution") is not None:
        world["resolution"] = resolved["resolution"]
    if isinstance(resolved.get("map"), str):
        world["map"] = {"movingai": resolved["map"]}
    terrain = resolved.get("terrain")
    if isinstance(terrain, Mapping):
        world["terrain"] = {"resolution": terrain["resolution"], "heights": terrain["heights"]}
    mission: dict[str, Any] = {"start": resolved["start"], "goal": resolved["goal"]}
    cost_in = resolved.get("cost") if isinstance(resolved.get("cost"), Mapping) else {}
    assert isinstance(cost_in, Mapping)
    if cost_in.get("value") not in (None, 1.0):
        mission["value"] = cost_in["value"]
    out: dict[str, Any] = {
        "name": resolved.get("name") or "scenario",
        "world": world,
        "mission": mission,
    }
    for key in ("uav", "cost", "planner"):
        picked = _pick(resolved.get(key), _KEYS[key])
        if picked:
            out[key] = picked
    constraints = resolved.get("constraints")
    if isinstance(constraints, Mapping):
        c = {k: v for k, v in constraints.items() if v is not None}
        if c:
            out["constraints"] = c
        # The altitude weight is in force only under prefer_low, and is read there.
        if c.get("prefer_low") and cost_in.get("w_altitude") is not None:
            out.setdefault("cost", {})["w_altitude"] = cost_in["w_altitude"]
    origin = resolved.get("geo_origin")
    if origin is not None:
        out["geo"] = {"origin": list(origin)}
        for key, name in (("geo_datum", "datum"), ("geo_geoid_height_m", "geoid_height_m")):
            if resolved.get(key) is not None:
                out["geo"][name] = resolved[key]
    return out


def from_dict(data: Any, base_dir: str | Path | None = None) -> Any:
    """A :class:`skyroute.Scenario` from either dict form (see the module doc)."""
    from skyroute.scenario import loads_scenario

    if not isinstance(data, Mapping):
        raise ShapeError(
            f"Scenario.from_dict: expected a dict, got {type(data).__name__}",
            field="data",
            value=type(data).__name__,
        )
    if not is_resolved(data):
        return loads_scenario(json.dumps(dict(data)), "json", base_dir=base_dir)
    return loads_scenario(json.dumps(file_dict(data, base_dir)), "json", base_dir=base_dir)
