"""The ``skyroute`` command line: ``skyroute plan``, ``skyroute demo``, ``skyroute planners``
(and the geo commands, when :mod:`skyroute.cli_geo` is installed).

It scripts like a Unix tool:

* **Exit status**: ``0`` the goal was reached (status ``exact``); ``3`` a plan was produced
  but does not reach the goal (``approximate``, ``local_minimum``, ``timeout``,
  ``infeasible``, ``constraint_violated``, ``collision``); ``2`` bad input (a malformed
  scenario, a bad option, a missing file or optional dependency), printed as one line
  ``skyroute: error: <message>`` without a traceback. ``130``: interrupted.
* **Data to stdout, messages to stderr**: the summary and ``--report`` (or the ``--json``
  summary) are the data of ``plan``; "wrote FILE" lines go to stderr. When the plan JSON
  or the plot goes to stdout (``--out -``, ``--plot -``), the summary goes to stderr.
* ``-`` **is stdin or stdout**: ``plan -`` reads the scenario (TOML, or JSON when it
  starts with ``{``) from stdin; ``--out -`` writes the plan JSON to stdout.
* **Files before output**: every file is written before anything is printed, and the
  output options are checked before planning (a bad ``--plot`` suffix costs no planning).
* **A closed pipe is not an error**: ``skyroute plan X --out p.json --report | head -1``
  writes ``p.json`` and exits with the plan's status, quietly.
* ``--quiet`` prints nothing but errors; ``--json`` prints the summary as one JSON object.

>>> from skyroute.cli import main
>>> main(["planners"])  # doctest: +ELLIPSIS
astar
...
0
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

import skyroute
from skyroute import cli_geo
from skyroute.errors import SkyrouteError

__all__ = ["EXIT_BAD_INPUT", "EXIT_NOT_REACHED", "EXIT_OK", "build_parser", "main", "parse_param"]

#: The goal was reached (the plan's status is ``"exact"``).
EXIT_OK = 0
#: Bad input: a usage error, a malformed scenario, a missing file or optional dependency.
EXIT_BAD_INPUT = 2
#: A plan was produced but does not reach the goal (any status other than ``"exact"``).
EXIT_NOT_REACHED = 3

EXIT_STATUS_HELP = (
    "exit status: 0 goal reached (status exact); 3 a plan was produced but does not reach "
    "the goal; 2 bad input"
)

DEMO_SCENARIO = "paper-3d"
#: The demo flies the paper's method: the APF + A* hybrid.
DEMO_PLANNER = "hybrid"

STDIO = "-"


def parse_param(text: str) -> tuple[str, bool | int | float | str]:
    """Parses ``--param name=value``: ``true``/``false``, then int, float, else a string.

    >>> parse_param("step=0.5"), parse_param("smooth=true"), parse_param("mode=fast")
    (('step', 0.5), ('smooth', True), ('mode', 'fast'))
    """
    name, sep, raw = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    raw = raw.strip()
    if raw.lower() in ("true", "false"):
        return name, raw.lower() == "true"
    for conv in (int, float):
        try:
            return name, conv(raw)
        except ValueError:
            pass
    return name, raw


class _Pipe:
    """Writes to a standard stream; once its reader has gone (``| head -1``), further
    writes are dropped quietly and the command goes on to its own exit status."""

    closed = False

    @classmethod
    def write(cls, text: str, stream: IO[str] | None = None) -> None:
        if cls.closed:
            return
        out = stream if stream is not None else sys.stdout
        try:
            out.write(text)
            out.flush()
        except BrokenPipeError:
            cls.closed = True
            _detach_stdout()

    @classmethod
    def write_bytes(cls, data: bytes) -> None:
        if cls.closed:
            return
        try:
            sys.stdout.buffer.write(data)
            sys.stdout.buffer.flush()
        except BrokenPipeError:
            cls.closed = True
            _detach_stdout()


def _detach_stdout() -> None:
    """Points stdout at the null device, so that the flush at exit does not raise again
    (the recipe of Python's signal documentation)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # pragma: no cover - stdout without a descriptor
        pass


def _msg(args: argparse.Namespace, text: str) -> None:
    """A message (not data): stderr, unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        _Pipe.write(text + "\n", sys.stderr)


def _event_counts(plan: skyroute.Plan) -> dict[str, int]:
    kinds: dict[str, int] = {}
    for e in plan.events:
        kinds[str(e.get("kind"))] = kinds.get(str(e.get("kind")), 0) + 1
    return kinds


def _summary(plan: skyroute.Plan) -> str:
    c = plan.cost
    t = float(plan.stats.get("time_s", 0.0))
    lines = [
        f"planner: {plan.planner}",
        f"status:  {plan.status}",
        f"length:  {plan.length:.2f} m ({len(plan.path)} vertices)",
        "cost:    "
        + ", ".join(f"{k} {c[k]:.4g}" for k in ("threat", "fuel", "total", "objective") if k in c),
        f"time:    {t * 1e3:.2f} ms",
    ]
    broken = [ch["name"] for ch in plan.constraints if not ch.get("ok", True)]
    if broken:
        lines.append(f"constraints violated: {', '.join(broken)}")
    if plan.events:
        lines.append("events:  " + ", ".join(f"{k} x{n}" for k, n in _event_counts(plan).items()))
    return "\n".join(lines)


def summary_dict(plan: skyroute.Plan, outputs: dict[str, str] | None = None) -> dict[str, Any]:
    """The ``--json`` summary of a plan (one JSON object, no path)."""
    return {
        "scenario": (plan.scenario or {}).get("name"),
        "planner": plan.planner,
        "status": plan.status,
        "goal_reached": plan.ok,
        "exit_status": exit_status(plan),
        "length_m": plan.length,
        "vertices": len(plan.path),
        "cost": dict(plan.cost),
        "time_s": float(plan.stats.get("time_s", 0.0)),
        "constraints_violated": [
            str(ch["name"]) for ch in plan.constraints if not ch.get("ok", True)
        ],
        "events": _event_counts(plan),
        "outputs": outputs or {},
    }


def exit_status(plan: skyroute.Plan) -> int:
    """``0`` when the plan reached the goal, ``3`` when it does not (:data:`EXIT_NOT_REACHED`)."""
    return EXIT_OK if plan.ok else EXIT_NOT_REACHED


_ANIMATION_SUFFIXES = (".gif",)


def _check_outputs(args: argparse.Namespace) -> None:
    """Checks the output options before anything is planned: suffixes the writers know,
    the optional dependencies they need, and at most one writer of stdout."""
    out = getattr(args, "out", None)
    plot = getattr(args, "plot", None)
    animate = getattr(args, "animate", None)
    to_stdout = [name for name, v in (("--out", out), ("--plot", plot)) if v == STDIO]
    if getattr(args, "json", False):
        to_stdout.append("--json")
    if len(to_stdout) > 1:
        raise SkyrouteError(
            f"{' and '.join(to_stdout)} would all write to standard output: choose one",
            field=to_stdout[0],
            value=STDIO,
        )
    if plot is not None:
        from skyroute._extras import require

        require("matplotlib", "plot", "--plot")
        from matplotlib.backend_bases import FigureCanvasBase

        kinds = FigureCanvasBase.get_supported_filetypes()
        suffix = Path(plot).suffix.lower().lstrip(".")
        if plot != STDIO and suffix not in kinds:
            raise SkyrouteError(
                f"--plot {plot}: unknown image format {suffix or '(no suffix)'!r} "
                f"(use one of {', '.join('.' + k for k in sorted(kinds))})",
                field="--plot",
                value=str(plot),
            )
    if getattr(args, "field", False) and plot is None:
        raise SkyrouteError("--field draws under --plot: give --plot too", field="--field")
    if animate is not None:
        from skyroute._extras import require

        require("matplotlib", "plot", "--animate")
        require("PIL", "plot", "--animate")
        if animate == STDIO or Path(animate).suffix.lower() not in _ANIMATION_SUFFIXES:
            raise SkyrouteError(
                f"--animate {animate}: must be a file ending in .gif",
                field="--animate",
                value=str(animate),
            )


def _write_outputs(
    args: argparse.Namespace,
    plan: skyroute.Plan,
    out: str | None,
    png: str | None,
    field: bool = False,
    scenario: skyroute.Scenario | None = None,
    params: dict[str, Any] | None = None,
    animate: str | None = None,
) -> dict[str, str]:
    """Writes the plan JSON, the plot and the animation; returns what was written."""
    written: dict[str, str] = {}
    if out == STDIO:
        _Pipe.write(plan.to_json(indent=2) + "\n")
        written["plan"] = STDIO
    elif out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        plan.save(out)
        written["plan"] = str(out)
        _msg(args, f"wrote {out}")
    if png is not None:
        from skyroute.plot import plot_plan

        layer = None
        if field and scenario is not None and plan.dim == 2:
            from skyroute.field import force_field_layer

            # The field of the planner as it flew: the same parameters.
            layer = force_field_layer(scenario, plan.planner, **(params or {}))
        if png == STDIO:
            import io

            buf = io.BytesIO()
            plot_plan(plan, field=layer).savefig(buf, format="png", dpi=110)
            _Pipe.write_bytes(buf.getvalue())
        else:
            Path(png).parent.mkdir(parents=True, exist_ok=True)
            plot_plan(plan, path=png, field=layer)
            _msg(args, f"wrote {png}")
        written["plot"] = str(png)
    if animate is not None:
        from skyroute.animate import animate_plan

        animate_plan(plan, animate)
        written["animation"] = str(animate)
        _msg(args, f"wrote {animate}")
    return written


def _load(scenario: str | Path) -> skyroute.Scenario:
    """The scenario of a file, or of stdin for ``-`` (TOML, or JSON when it starts with
    ``{``; relative map paths resolve against the working folder)."""
    if str(scenario) != STDIO:
        return skyroute.load_scenario(scenario)
    text = sys.stdin.read()
    if text.lstrip().startswith("{"):
        return skyroute.loads_scenario(text, "json", base_dir=Path.cwd())
    return skyroute.loads_scenario(text, "toml", base_dir=Path.cwd())


def _plan(
    scenario: str | Path, args: argparse.Namespace
) -> tuple[skyroute.Scenario, skyroute.Plan]:
    """The loaded (re-seeded) scenario and its plan."""
    scn = _load(scenario)
    if getattr(args, "seed", None) is not None:
        scn.reseed(args.seed)
    params: dict[str, Any] = dict(getattr(args, "param", None) or [])
    return scn, skyroute.plan(
        scn,
        getattr(args, "planner", None),
        max_steps=getattr(args, "max_steps", None),
        max_expansions=getattr(args, "max_expansions", None),
        deadline_s=getattr(args, "deadline_s", None),
        max_memory_mb=getattr(args, "max_memory_mb", None),
        **params,
    )


def _print_summary(
    args: argparse.Namespace, plan: skyroute.Plan, written: dict[str, str], report: bool
) -> None:
    """The summary (and report) after the files: stdout, or stderr when stdout carries
    the plan or the plot; the JSON summary with ``--json``; nothing with ``--quiet``."""
    if args.quiet:
        return
    if args.json:
        _Pipe.write(json.dumps(summary_dict(plan, written), indent=2) + "\n")
        return
    text = _summary(plan) + ("\n\n" + plan.report() if report else "")
    stream = sys.stderr if STDIO in (args.out, getattr(args, "plot", None)) else sys.stdout
    _Pipe.write(text + "\n", stream)


def _cmd_plan(args: argparse.Namespace) -> int:
    _check_outputs(args)
    scn, plan = _plan(args.scenario, args)
    written = _write_outputs(
        args,
        plan,
        args.out,
        args.plot,
        field=args.field,
        scenario=scn,
        params=dict(args.param or []),
        animate=args.animate,
    )
    _print_summary(args, plan, written, args.report)
    return exit_status(plan)


def _cmd_demo(args: argparse.Namespace) -> int:
    out_dir: Path = args.out_dir
    scenario = skyroute.scenario_path(DEMO_SCENARIO)
    if getattr(args, "planner", None) is None:
        args.planner = DEMO_PLANNER
    _, plan = _plan(scenario, args)
    png: str | None = str(out_dir / "plan.png")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        png = None
        _msg(args, "no plan.png: matplotlib is not installed: pip install 'skyroute[plot]'")
    args.out = None
    written = _write_outputs(args, plan, str(out_dir / "plan.json"), png)
    if not args.quiet and not args.json:
        _Pipe.write(f"scenario: {DEMO_SCENARIO} ({scenario.name})\n")
    _print_summary(args, plan, written, report=True)
    return exit_status(plan)


def _cmd_planners(args: argparse.Namespace) -> int:
    if args.name is not None and args.name not in skyroute.PLANNERS:
        raise skyroute.UnknownPlannerError(
            f"unknown planner {args.name!r} (known: {', '.join(skyroute.PLANNERS)})",
            field="planner",
            value=args.name,
        )
    if args.json:
        doc = skyroute.planner_params(args.name)
        _Pipe.write(json.dumps(doc, indent=2) + "\n")
        return 0
    if args.name is None:
        for name in skyroute.PLANNERS:
            _Pipe.write(name + "\n")
        return 0
    for group in skyroute.planner_params(args.name)["groups"]:
        _Pipe.write(f"# {group['group']}: {group['note']}\n")
        for p in group["params"]:
            alias = f" (alias {', '.join(p['aliases'])})" if p["aliases"] else ""
            _Pipe.write(f"  {p['name']}{alias} = {p['default']}  [{p['allowed']}]  {p['doc']}\n")
    return 0


def _add_budgets(p: argparse.ArgumentParser) -> None:
    p.add_argument("--planner", metavar="NAME", help="planner (default: the scenario's)")
    p.add_argument(
        "--param",
        metavar="NAME=VALUE",
        action="append",
        type=parse_param,
        help="planner parameter, overriding [planner.params] (repeatable)",
    )
    p.add_argument("--seed", type=int, help="re-seed the scenario's random obstacles")
    p.add_argument("--max-steps", type=int, metavar="N", help="step budget")
    p.add_argument("--max-expansions", type=int, metavar="N", help="expansion budget")
    p.add_argument("--deadline-s", type=float, metavar="S", help="wall-clock deadline, seconds")
    p.add_argument(
        "--max-memory-mb",
        type=float,
        metavar="MB",
        help="memory budget for grids and maps (default: a quarter of physical memory)",
    )


def _add_verbosity(p: argparse.ArgumentParser) -> None:
    quiet = p.add_mutually_exclusive_group()
    quiet.add_argument(
        "--json", action="store_true", help="print the summary as one JSON object on stdout"
    )
    quiet.add_argument("--quiet", "-q", action="store_true", help="print nothing (errors aside)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``skyroute`` (with the geo commands when available)."""
    parser = argparse.ArgumentParser(
        prog="skyroute",
        description="Path planning for quadrotor UAVs (potential fields, grid A*, hybrid).",
        epilog=EXIT_STATUS_HELP,
    )
    parser.add_argument("--version", action="version", version=f"skyroute {skyroute.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser(
        "plan",
        help="plan a scenario file",
        description="Plan a scenario file. Files are written first, then the summary "
        "is printed (stdout; stderr when --out - or --plot - takes stdout).",
        epilog=EXIT_STATUS_HELP,
    )
    p.add_argument(
        "scenario", metavar="SCENARIO", help="scenario file (.toml/.json); - reads stdin"
    )
    _add_budgets(p)
    p.add_argument("--out", metavar="PLAN.json", help="write the plan JSON here (- for stdout)")
    p.add_argument(
        "--plot",
        metavar="PLAN.png",
        help="write a plot of the plan here (.png/.svg/.pdf, ...; - for a PNG on stdout)",
    )
    p.add_argument(
        "--field",
        action="store_true",
        help="2D plots: draw the APF planner's force field under the path",
    )
    p.add_argument("--report", action="store_true", help="print the constraint and cost report")
    p.add_argument("--animate", metavar="FLIGHT.gif", help="write an animation of the flight")
    _add_verbosity(p)
    p.set_defaults(func=_cmd_plan)

    d = sub.add_parser(
        "demo",
        help=f"plan the built-in {DEMO_SCENARIO} scenario and write plan.json + plan.png",
        description=f"Plan the built-in {DEMO_SCENARIO} scenario with the {DEMO_PLANNER} "
        "planner (--planner to change); write plan.json and plan.png into the output folder "
        "and print a summary and the plan report.",
        epilog=EXIT_STATUS_HELP,
    )
    d.add_argument(
        "--out-dir", type=Path, default=Path("skyroute-demo"), help="default: ./skyroute-demo"
    )
    _add_budgets(d)
    _add_verbosity(d)
    d.set_defaults(func=_cmd_demo)

    ls = sub.add_parser(
        "planners",
        help="list the planners and their parameters",
        description="List the planners; with NAME, its parameters (name, default, allowed "
        "values, doc); --json: the declarations as JSON (every planner's, or NAME's).",
    )
    ls.add_argument("name", nargs="?", metavar="NAME", help="a planner: list its parameters")
    ls.add_argument("--json", action="store_true", help="print the declarations as JSON")
    ls.set_defaults(func=_cmd_planners)

    from skyroute.bench import study

    study.add_subcommands(sub)

    cli_geo.add_subcommands(sub)  # export / import-qgc / view / serve
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Runs ``skyroute`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit status."""
    parser = build_parser()
    _Pipe.closed = False
    args = parser.parse_args(argv)
    try:
        rc = int(args.func(args) or 0)
        sys.stdout.flush()
        return rc
    except BrokenPipeError:
        # The reader went away (`| head -1`) in a command that printed with print():
        # not an error of ours; the files were written before the output.
        _detach_stdout()
        return EXIT_OK
    except KeyboardInterrupt:
        return 130
    except (SkyrouteError, OSError, ValueError) as e:
        _Pipe.write(f"skyroute: error: {e}\n", sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
