"""The planning entry point, :func:`plan`."""

from __future__ import annotations

import copy
import errno
import json
from pathlib import Path
from typing import Any

from skyroute import _core
from skyroute.errors import FileError, UnknownPlannerError
from skyroute.plan import Plan
from skyroute.scenario import Scenario, load_scenario

__all__ = ["PLANNERS", "plan", "planner_params", "scenario_path"]

#: The planner names :func:`plan`, scenario files and the CLI accept.
PLANNERS: tuple[str, ...] = tuple(_core.PLANNERS)

_DECLARED: dict[str, Any] = json.loads(_core.PLANNER_PARAMS_JSON)


def planner_params(name: str | None = None) -> dict[str, Any]:
    """The parameters the planners declare (the core's declarations, which validate
    every value): ``{"planners": [{"name", "groups": [{"group", "note", "params"}]}]}``,
    or, given a planner's ``name``, that planner's ``{"name", "groups"}``. Each parameter
    has ``name``, ``aliases`` (older names that still read), ``type``, ``default``,
    ``allowed``, ``unit`` and ``doc``.

    >>> import skyroute
    >>> own = skyroute.planner_params("apf_classic")["groups"][0]["params"]
    >>> [(p["name"], p["default"]) for p in own]
    [('k', '1'), ('eta', '20'), ('d_star_m', '10')]
    >>> own[2]["aliases"], own[2]["allowed"]
    (['d_star'], '> 0')

    An unknown name raises :class:`skyroute.UnknownPlannerError`.
    """
    if name is None:
        return copy.deepcopy(_DECLARED)
    for p in _DECLARED["planners"]:
        if p["name"] == name:
            return copy.deepcopy(p)
    raise UnknownPlannerError(
        f"unknown planner {name!r} (known: {', '.join(PLANNERS)})", field="planner", value=str(name)
    )


_SCENARIOS = Path(__file__).resolve().parent / "scenarios"


def scenario_path(name: str) -> Path:
    """The path of a scenario shipped with skyroute (``"paper-2d"``, ``"paper-3d"``, ...).

    >>> import skyroute
    >>> skyroute.scenario_path("paper-3d").name
    'paper-3d.toml'

    A name that is not shipped raises :class:`skyroute.FileError` (an ``OSError`` with
    ``errno.ENOENT``) listing the shipped ones.
    """
    p = _SCENARIOS / (name if name.endswith((".toml", ".json")) else f"{name}.toml")
    if not p.is_file():
        shipped = sorted(q.stem for q in _SCENARIOS.glob("*.toml"))
        raise FileError(
            f"no shipped scenario {name!r} (shipped: {', '.join(shipped)})",
            field="name",
            value=name,
            errno=errno.ENOENT,
            filename=str(p),
        )
    return p


def plan(
    scenario: Scenario | str | Path,
    planner: str | None = None,
    *,
    max_steps: int | None = None,
    max_expansions: int | None = None,
    deadline_s: float | None = None,
    max_memory_mb: float | None = None,
    **params: Any,
) -> Plan:
    """Plans a scenario and returns the :class:`Plan`.

    ``scenario`` is a loaded :class:`Scenario` or a scenario file path. ``planner``
    defaults to the scenario's ``[planner] name``. The keyword arguments other than the
    budgets are the planner's own parameters: they override the scenario's
    ``[planner.params]`` (which apply only when the planner is the scenario's own). The
    budgets override the scenario's ``max_steps``, ``max_expansions``, ``deadline_s`` and
    ``max_memory_mb``. ``deadline_s`` bounds the whole run (rasterising, distance fields,
    sensing, the search and post-processing): when it passes, the plan's status is
    ``"timeout"``. ``max_memory_mb`` (default: a quarter of the machine's physical memory)
    bounds the grids, fields and search buffers: a world that would need more raises
    :class:`skyroute.MemoryBudgetError`, naming the node count and the bytes, before
    anything is allocated. The GIL is released while the core plans.

    Bad input raises a :class:`skyroute.SkyrouteError`; "no path" or "budget hit" is a
    status (``"infeasible"``, ``"timeout"``), not an exception.

    >>> import skyroute
    >>> scn = skyroute.loads_scenario('''
    ... [world]
    ... bounds = [[0, 20], [0, 20]]
    ... [mission]
    ... start = [1, 1]
    ... goal = [18, 18]
    ... ''')
    >>> p = skyroute.plan(scn, "astar")
    >>> p.planner, p.path.shape[1]
    ('astar', 2)
    """
    scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    result = _core.plan(
        scn,
        planner,
        params,
        max_steps=max_steps,
        max_expansions=max_expansions,
        deadline_s=deadline_s,
        max_memory_mb=max_memory_mb,
    )
    out = Plan(result)
    places = getattr(scn, "places", None)
    if places is not None and out.scenario is not None:
        # What skyroute.places resolved from GIS files, for the plan's report.
        from skyroute.places.report import plan_places

        out.scenario["places"] = plan_places(places, out.path, scn.dim)
    return out
