"""``skyroute fly``: a simulated flight that uses a :class:`~skyroute.Session` as a robot
would. At each tick the depth camera renders the true world (exact ray casting, in the
core), the image goes into the session, the session replans, and the UAV moves along the
plan at its speed limits; every move is checked against the truth for collisions. The
flight is a plan (planner ``session``) with its events, verified like every plan.

>>> import skyroute
>>> f = fly(skyroute.scenario_path("paper-3d"), size=(48, 36))
>>> f.plan.status, f.reached, f.collisions
('exact', True, 0)
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import skyroute
from skyroute import _core
from skyroute.plan import Plan
from skyroute.scenario import Scenario

__all__ = ["Flight", "add_subcommands", "fly", "parse_pair"]


@dataclass
class Flight:
    """A simulated flight: the flown :class:`~skyroute.Plan` and what the flight did."""

    plan: Plan
    #: True when the UAV reached the goal.
    reached: bool
    #: Moves that brought the UAV's body into an obstacle of the true world.
    collisions: int
    #: The session's last status (see :attr:`skyroute.Session.status`).
    status: str
    #: Simulated flight time, seconds.
    flight_time_s: float
    #: Wall-clock seconds of each replan, depth insert and render.
    replan_s: list[float] = field(default_factory=list)
    insert_s: list[float] = field(default_factory=list)
    render_s: list[float] = field(default_factory=list)
    #: Per replan: whether it ran a search (else it kept its path).
    searched: list[bool] = field(default_factory=list)
    #: The most memory the map and its distance field held, bytes.
    peak_map_bytes: int = 0

    def summary(self) -> dict[str, Any]:
        """The flight in numbers (the ``--json`` output)."""
        r = np.asarray(self.replan_s) * 1e3
        return {
            "scenario": (self.plan.scenario or {}).get("name"),
            "status": self.plan.status,
            "session_status": self.status,
            "reached": self.reached,
            "collisions": self.collisions,
            "length_m": self.plan.length,
            "flight_time_s": self.flight_time_s,
            "replans": len(self.replan_s),
            "searches": int(sum(self.searched)),
            "replan_ms_p50": float(np.percentile(r, 50)) if r.size else 0.0,
            "replan_ms_p95": float(np.percentile(r, 95)) if r.size else 0.0,
            "insert_ms_p95": float(np.percentile(np.asarray(self.insert_s) * 1e3, 95))
            if self.insert_s
            else 0.0,
            "peak_map_mb": self.peak_map_bytes / 1e6,
        }


def fly(
    scenario: Scenario | str | Path,
    *,
    sensor: str = "depth",
    fov: tuple[float, float] = (90.0, 60.0),
    size: tuple[int, int] = (160, 120),
    rate: float = 10.0,
    max_time_s: float | None = None,
    seed: int | None = None,
    goal: Sequence[float] | None = None,
    **params: Any,
) -> Flight:
    """Flies ``scenario`` from its start to its goal with a depth camera of ``fov``
    degrees (horizontal, vertical) and ``size`` pixels (width, height) at ``rate`` Hz.
    ``goal`` replaces the scenario's goal (it may lie inside an obstacle: the session
    then says ``goal_blocked`` or ``unreachable``, and the flight ends where it holds).
    ``params`` are the session's (:class:`~skyroute.Session`). The scenario must be 3D
    with analytic obstacles (an :class:`~skyroute.InvalidValueError` names
    ``world.dim`` or ``world.map`` otherwise)."""
    if sensor != "depth":
        raise skyroute.InvalidValueError(
            f"sensor = {sensor!r}: the one sensor is 'depth'", field="sensor", value=sensor
        )
    scn = scenario if isinstance(scenario, Scenario) else skyroute.load_scenario(scenario)
    if seed is not None:
        scn.reseed(seed)
    plan, rep = _core.fly(
        scn,
        int(size[0]),
        int(size[1]),
        float(fov[0]),
        float(fov[1]),
        float(rate),
        max_time_s,
        params or None,
        None if goal is None else [float(v) for v in goal],
    )
    return Flight(
        plan=Plan(plan),
        reached=bool(rep["reached"]),
        collisions=int(rep["collisions"]),
        status=str(rep["status"]),
        flight_time_s=float(rep["flight_time_s"]),
        replan_s=list(rep["replan_s"]),
        insert_s=list(rep["insert_s"]),
        render_s=list(rep["render_s"]),
        searched=list(rep["searched"]),
        peak_map_bytes=int(rep["peak_map_bytes"]),
    )


def parse_pair(text: str) -> tuple[float, float]:
    """Parses ``WxH`` (``90x60``, ``160x120``).

    >>> parse_pair("90x60")
    (90.0, 60.0)
    """
    a, sep, b = text.lower().partition("x")
    try:
        if not sep:
            raise ValueError
        return float(a), float(b)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH (e.g. 90x60), got {text!r}") from None


def add_subcommands(sub: Any) -> None:
    """Registers ``skyroute fly`` on an argparse subparsers object."""
    from skyroute.cli import EXIT_STATUS_HELP, parse_param

    p = sub.add_parser(
        "fly",
        help="fly a scenario with a depth camera and the online session",
        description=__doc__.split("\n\n")[0].replace("``", "") if __doc__ else None,
        epilog=EXIT_STATUS_HELP,
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file (.toml/.json) or name")
    p.add_argument("--sensor", default="depth", choices=["depth"], help="the sensor (depth)")
    p.add_argument(
        "--fov", type=parse_pair, default=(90.0, 60.0), help="field of view, degrees (90x60)"
    )
    p.add_argument(
        "--size", type=parse_pair, default=(160.0, 120.0), help="image size, pixels (160x120)"
    )
    p.add_argument("--rate", type=float, default=10.0, help="sensing and replanning rate, Hz")
    p.add_argument("--max-time-s", type=float, default=None, help="simulated time limit, s")
    p.add_argument("--seed", type=int, help="re-seed the scenario's random obstacles")
    p.add_argument(
        "--goal",
        type=_point,
        metavar="X,Y,Z",
        help="fly to this goal instead of the scenario's (it may lie inside an obstacle)",
    )
    p.add_argument(
        "--param",
        metavar="NAME=VALUE",
        action="append",
        type=parse_param,
        help="session parameter (repeatable; docs/session.md)",
    )
    p.add_argument("--out", metavar="FLIGHT.json", help="write the flight's plan JSON here")
    p.add_argument("--animate", metavar="FLIGHT.gif", help="write an animation of the flight")
    quiet = p.add_mutually_exclusive_group()
    quiet.add_argument("--json", action="store_true", help="print the summary as JSON")
    quiet.add_argument("--quiet", "-q", action="store_true", help="print nothing")
    p.set_defaults(func=_run)


def _point(text: str) -> list[float]:
    try:
        p = [float(v) for v in text.split(",")]
    except ValueError:
        p = []
    if len(p) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z, got {text!r}")
    return p


def _scenario(name: str) -> Scenario:
    p = Path(name)
    if p.suffix in (".toml", ".json") or p.exists():
        return skyroute.load_scenario(p)
    return skyroute.load_scenario(skyroute.scenario_path(name))


def _run(args: argparse.Namespace) -> int:
    from skyroute.cli import EXIT_NOT_REACHED, EXIT_OK

    f = fly(
        _scenario(args.scenario),
        sensor=args.sensor,
        fov=args.fov,
        size=(int(args.size[0]), int(args.size[1])),
        rate=args.rate,
        max_time_s=args.max_time_s,
        seed=args.seed,
        goal=args.goal,
        **dict(args.param or []),
    )
    written: dict[str, str] = {}
    if args.out:
        written["plan"] = str(f.plan.save(args.out))
    if args.animate:
        from skyroute.animate import animate_plan

        written["animation"] = str(animate_plan(f.plan, args.animate))
    s = f.summary() | {"outputs": written}
    if args.json:
        sys.stdout.write(json.dumps(s, indent=2) + "\n")
    elif not args.quiet:
        sys.stdout.write(
            f"status:     {s['status']} (session: {s['session_status']})\n"
            f"reached:    {s['reached']}\n"
            f"collisions: {s['collisions']}\n"
            f"length:     {s['length_m']:.2f} m in {s['flight_time_s']:.1f} s\n"
            f"replans:    {s['replans']} ({s['searches']} searched), "
            f"p95 {s['replan_ms_p95']:.3f} ms\n"
            + "".join(f"wrote:      {v}\n" for v in written.values())
        )
    return EXIT_OK if f.plan.ok else EXIT_NOT_REACHED
