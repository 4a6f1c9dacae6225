"""The answer of a planner, :class:`Plan`, and its JSON form (the plan JSON of the
scenario spec, plus the resolved scenario under ``"scenario"``)."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["STATUSES", "Plan"]

#: Every status a plan can have; only ``"exact"`` reached the goal within tolerance.
STATUSES = (
    "exact",
    "approximate",
    "local_minimum",
    "timeout",
    "infeasible",
    "constraint_violated",
    "collision",
)


def _number(v: Any) -> float:
    """A JSON number as a float; ``null`` (how JSON writes a non-finite number) is NaN."""
    return math.nan if v is None else float(v)


class Plan:
    """A planner's answer: status, path (an ``(N, 2)`` or ``(N, 3)`` array), the source
    of each vertex, length, cost, constraint checks, statistics and events.

    ``scenario`` is the resolved scenario as a dict (name, dim, bounds, start, goal, uav,
    obstacles including the generated ones, threats, geo origin), or None for a plan on a
    bare occupancy grid.

    >>> import skyroute
    >>> plan = skyroute.plan(skyroute.load_scenario(skyroute.scenario_path("paper-2d")))
    >>> plan.status in skyroute.STATUSES, plan.path.shape[1]
    (True, 2)
    >>> again = skyroute.Plan.from_json(plan.to_json())
    >>> again.status == plan.status and again.path.shape == plan.path.shape
    True
    """

    status: str
    planner: str
    dim: int
    path: npt.NDArray[np.float64]
    source: list[str]
    length: float
    cost: dict[str, float]
    constraints: list[dict[str, Any]]
    stats: dict[str, Any]
    events: list[dict[str, Any]]
    waypoints: npt.NDArray[np.float64]
    #: A grid search's path as integer cell indices, ``(N, dim)`` (None for other plans).
    cells: npt.NDArray[np.int64] | None
    timing: dict[str, Any] | None
    scenario: dict[str, Any] | None

    def __init__(self, data: Mapping[str, Any], scenario: Mapping[str, Any] | None = None):
        """Builds a plan from the native result or a plan JSON dict."""
        path = np.asarray(data.get("path", []), dtype=np.float64)
        scn = scenario if scenario is not None else data.get("scenario")
        dim = int(data.get("dim") or (path.shape[1] if path.ndim == 2 and path.size else 0))
        if dim == 0:
            dim = int(scn["dim"]) if scn else 2
        self.status = str(data["status"])
        self.planner = str(data.get("planner", ""))
        self.dim = dim
        self.path = path.reshape(-1, dim)
        self.source = [str(s) for s in data.get("source", [])]
        self.length = _number(data.get("length", 0.0))
        self.cost = {k: _number(v) for k, v in dict(data.get("cost", {})).items()}
        self.constraints = [dict(c) for c in data.get("constraints", [])]
        self.stats = dict(data.get("stats", {}))
        self.events = [dict(e) for e in data.get("events", [])]
        wp = np.asarray(data.get("waypoints", []), dtype=np.float64)
        self.waypoints = wp.reshape(-1, dim)
        cells = data.get("cells")
        self.cells = None if cells is None else np.asarray(cells, dtype=np.int64).reshape(-1, dim)
        timing = data.get("timing")
        self.timing = dict(timing) if timing else None
        self.scenario = dict(scn) if scn is not None else None

    @property
    def ok(self) -> bool:
        """True when the plan reached the goal (status ``"exact"``)."""
        return self.status == "exact"

    def to_dict(self) -> dict[str, Any]:
        """The plan JSON as plain Python objects, with the resolved scenario under
        ``"scenario"`` (when there is one)."""
        d: dict[str, Any] = {
            "status": self.status,
            "planner": self.planner,
            "dim": self.dim,
            "path": self.path.tolist(),
            "source": list(self.source),
            "length": self.length,
            "cost": dict(self.cost),
            "constraints": [dict(c) for c in self.constraints],
            "stats": dict(self.stats),
            "events": [dict(e) for e in self.events],
            "waypoints": self.waypoints.tolist(),
        }
        if self.timing is not None:
            d["timing"] = dict(self.timing)
        if self.scenario is not None:
            d["scenario"] = self.scenario
        return d

    def report(self) -> str:
        """The plan report: every constraint with its limit, the value reached and pass or
        fail, then the costs, the objective and the flight time (see
        :func:`skyroute.report.format_report`)."""
        from skyroute.report import format_report

        return format_report(self.to_dict())

    def export(self, fmt: str, path: str | Path | None = None, **opts: Any) -> str:
        """The plan in ``fmt`` (``"qgc"``, ``"wpl"``, ``"geojson"``, ``"kml"``; see
        :func:`skyroute.export.export_plan`), written to ``path`` when given."""
        from skyroute.export import export_plan

        text = export_plan(self.to_dict(), fmt, **opts)
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    def to_json(self, indent: int | None = None) -> str:
        """The plan JSON text (see :meth:`to_dict`)."""
        return json.dumps(self.to_dict(), indent=indent)

    def save(self, path: str | Path) -> Path:
        """Writes the plan JSON to ``path`` and returns the path."""
        p = Path(path)
        p.write_text(self.to_json(indent=1) + "\n", encoding="utf-8")
        return p

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Plan:
        """Reads a plan back from its dict form (:meth:`to_dict`)."""
        if "status" not in data:
            from skyroute.errors import InvalidValueError

            raise InvalidValueError(
                "a plan needs a 'status' field", field="status", value="missing"
            )
        return cls(data)

    @classmethod
    def from_json(cls, text: str) -> Plan:
        """Reads a plan back from the plan JSON text."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            from skyroute.errors import ScenarioSyntaxError

            raise ScenarioSyntaxError(
                f"plan JSON: line {e.lineno}: {e.msg}",
                field="<plan>",
                value=str(e.lineno),
                line=e.lineno,
            ) from None
        return cls.from_dict(data)

    @classmethod
    def load(cls, path: str | Path) -> Plan:
        """Reads a plan JSON file (as written by ``skyroute plan --out``)."""
        return cls.from_json(Path(path).read_text(encoding="utf-8"))

    def __repr__(self) -> str:
        return (
            f"Plan(status={self.status!r}, planner={self.planner!r}, "
            f"vertices={len(self.path)}, length={self.length:.3f})"
        )
