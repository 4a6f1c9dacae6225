"""The geo commands of the ``skyroute`` CLI: ``export``, ``import-qgc``, ``view``, ``serve``.

``skyroute.cli`` calls :func:`add_subcommands` with its subparsers; each command sets
``func(args) -> int``. Errors are raised as ``ValueError`` / ``OSError`` (the package's
typed errors among them), which the CLI prints without a traceback.

``-`` is stdin for an input and stdout for an output. No command overwrites an existing
file unless ``--force`` is given; "wrote ..." goes to stderr, the exported text to stdout.

    skyroute export plan.json --format qgc -o mission.plan
    skyroute import-qgc mission.plan -o scenario.toml
    skyroute view plan.json -o view.html --no-open
    skyroute serve --port 8765
"""

from __future__ import annotations

import argparse
import json
import sys
import webbrowser
from pathlib import Path
from typing import Any

from skyroute.export import FORMATS, SUFFIX, export_plan
from skyroute.geo import GeoError

__all__ = ["add_subcommands", "load_plan_dict"]


def load_plan_dict(path: str | Path) -> dict[str, Any]:
    """A plan JSON file (``skyroute plan --out``) as a dict; ``"-"`` reads stdin.

    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "plan.json"
    >>> _ = p.write_text('{"status": "exact", "path": [[0, 0], [3, 4]]}')
    >>> load_plan_dict(p)["path"]
    [[0, 0], [3, 4]]
    """
    p = Path(path)
    try:
        text = sys.stdin.read() if str(path) == "-" else p.read_text(encoding="utf-8")
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise GeoError(f"{p}: not a plan JSON file: line {e.lineno}: {e.msg}", "<plan>") from None
    if not isinstance(data, dict) or "path" not in data:
        raise GeoError(f"{p}: not a plan JSON file (no 'path')", "path")
    return data


def _origin(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        vals = [float(v) for v in text.replace(" ", "").split(",")]
    except ValueError:
        raise GeoError(f"--origin {text!r}: must be LAT,LON[,ALT]", "--origin") from None
    if len(vals) not in (2, 3):
        raise GeoError(f"--origin {text!r}: must be LAT,LON[,ALT]", "--origin")
    return vals


def _check_new(out: str | None, force: bool) -> None:
    """Refuses to overwrite ``out`` without ``--force`` (checked before any work)."""
    if out is not None and out != "-" and Path(out).exists() and not force:
        raise GeoError(f"{out}: exists (--force to overwrite, or -o another name)", "--output")


def _write(text: str, out: str | None, what: str, force: bool = False) -> None:
    if out is None or out == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    _check_new(out, force)
    Path(out).write_text(text, encoding="utf-8")
    print(f"wrote {what} {out}", file=sys.stderr)


def _cmd_export(args: argparse.Namespace) -> int:
    out = args.output
    if out is None and not args.stdout:
        # PLAN with the format's suffix; from stdin, stdout.
        out = "-" if args.plan == "-" else str(Path(args.plan).with_suffix(SUFFIX[args.format]))
    _check_new(out, args.force)
    plan = load_plan_dict(args.plan)
    opts: dict[str, Any] = {"simplify": not args.no_simplify, "altitude_m": args.altitude}
    if args.origin:
        opts["origin"] = _origin(args.origin)
    from skyroute.export.mission import check_complete, terrain_of_scenario

    if not check_complete(plan, args.allow_incomplete):
        print(
            f"skyroute: warning: the plan's status is {plan.get('status')!r}: it does not "
            "reach its goal"
            + (
                "; the mission ends with "
                + ("a hold" if args.end == "hold" else "a return to launch")
                if args.format in ("qgc", "wpl")
                else ""
            ),
            file=sys.stderr,
        )
    if args.format in ("qgc", "wpl"):
        opts.update(firmware=args.firmware, end=args.end, altitude_frame=args.altitude_frame)
        opts["allow_incomplete"] = args.allow_incomplete
        if args.takeoff_alt is not None:
            opts["takeoff_alt_m"] = args.takeoff_alt
        if args.format == "qgc" and args.bounds_fence:
            opts["bounds_fence"] = True
        if args.scenario:
            opts["terrain"] = terrain_of_scenario(args.scenario)
        if args.format == "qgc":
            from skyroute.export.fences import fence_selection

            for line in fence_selection(plan).lines():
                print(line, file=sys.stderr)
    text = export_plan(plan, args.format, **opts)
    _write(text, out, args.format, force=args.force)
    return 0


def _cmd_import_qgc(args: argparse.Namespace) -> int:
    from skyroute.qgc import import_qgc

    _check_new(args.output, args.force)
    if args.mission == "-":
        from skyroute.qgc import import_qgc_text

        text = import_qgc_text(sys.stdin.read(), source="<stdin>")
    else:
        text = import_qgc(args.mission)
    _write(text, args.output, "scenario", force=args.force)
    return 0


def _tiles(args: argparse.Namespace) -> str | None:
    from skyroute.viewer import OSM_TILES

    if args.no_tiles or args.tiles in ("", "none"):
        return None
    return args.tiles or OSM_TILES


def _cmd_view(args: argparse.Namespace) -> int:
    from skyroute.viewer import write_view

    if args.output == "-" or (args.output is None and args.plan == "-"):
        from skyroute.viewer import render_html

        sys.stdout.write(render_html(load_plan_dict(args.plan), tiles=_tiles(args)))
        sys.stdout.flush()
        return 0
    out = Path(args.output) if args.output else Path(args.plan).with_suffix(".html")
    _check_new(str(out), args.force)
    plan = load_plan_dict(args.plan)
    write_view(plan, out, tiles=_tiles(args))
    print(f"wrote {out}", file=sys.stderr)
    if not args.no_open:
        webbrowser.open(out.resolve().as_uri())
    return 0


def _cmd_serve(args: argparse.Namespace) -> int:
    from skyroute.viewer.server import serve

    plan = load_plan_dict(args.plan) if args.plan else None
    serve(
        args.host,
        args.port,
        scenario=args.scenario,
        plan=plan,
        tiles=_tiles(args),
        deadline_s=args.deadline,
        max_body=args.max_body,
        quiet=args.quiet,
        data_dir=args.data_dir,
    )
    return 0


def _force_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")


def _tile_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--tiles", metavar="URL", help="tile URL template {z}/{x}/{y} (default: OpenStreetMap)"
    )
    p.add_argument(
        "--no-tiles", action="store_true", help="no map tiles, the local metric grid only"
    )


def add_subcommands(sub: Any) -> None:
    """Registers ``export``, ``import-qgc``, ``view`` and ``serve`` on ``sub`` (the object
    ``ArgumentParser.add_subparsers()`` returns).

    >>> parser = argparse.ArgumentParser(prog="skyroute")
    >>> add_subcommands(parser.add_subparsers())
    >>> args = parser.parse_args(["export", "plan.json", "-f", "wpl"])
    >>> args.format, args.func.__name__
    ('wpl', '_cmd_export')
    """
    e = sub.add_parser(
        "export",
        help="export a plan for QGroundControl, Mission Planner or a GIS",
        description="Export a plan JSON as a QGroundControl .plan (qgc), MAVLink QGC WPL 110 "
        "(wpl), GeoJSON or KML. The plan's scenario needs [geo] origin (or --origin).",
    )
    e.add_argument("plan", help="plan JSON (skyroute plan --out); - reads stdin")
    e.add_argument("--format", "-f", required=True, choices=FORMATS)
    e.add_argument(
        "-o",
        "--output",
        help="output file (default: PLAN with the format's suffix, stdout when PLAN is -; "
        "- for stdout)",
    )
    e.add_argument("--stdout", action="store_true", help="write to standard output")
    _force_arg(e)
    e.add_argument("--origin", metavar="LAT,LON[,ALT]", help="geo origin when the plan has none")
    e.add_argument(
        "--firmware",
        choices=("px4", "ardupilot"),
        default="px4",
        help="qgc/wpl: autopilot (default px4)",
    )
    e.add_argument(
        "--end",
        choices=("land", "rtl", "hold"),
        default="land",
        help="qgc/wpl: last item (default land; an incomplete plan never lands: rtl)",
    )
    e.add_argument(
        "--altitude-frame",
        choices=("relative", "amsl", "terrain"),
        default="relative",
        help="qgc/wpl: the items' altitudes above home (MAV_FRAME_GLOBAL_RELATIVE_ALT), above "
        "mean sea level (MAV_FRAME_GLOBAL) or above the terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT, "
        "heights from --scenario's DEM)",
    )
    e.add_argument(
        "--scenario",
        metavar="FILE",
        help="qgc/wpl: the scenario the plan was made from (its terrain, for "
        "--altitude-frame terrain)",
    )
    e.add_argument(
        "--allow-incomplete",
        action="store_true",
        help="export a plan that does not reach its goal (status other than exact; refused "
        "with exit status 2 otherwise), ending with a hold or RTL",
    )
    e.add_argument(
        "--takeoff-alt", type=float, metavar="M", help="qgc/wpl: takeoff altitude above home"
    )
    e.add_argument(
        "--altitude",
        type=float,
        default=10.0,
        metavar="M",
        help="flight altitude of a 2D plan (default 10)",
    )
    e.add_argument(
        "--bounds-fence",
        action="store_true",
        help="qgc: add the world bounds as an inclusion fence",
    )
    e.add_argument(
        "--no-simplify",
        action="store_true",
        help="one waypoint per path vertex (no merging of collinear runs)",
    )
    e.set_defaults(func=_cmd_export)

    i = sub.add_parser(
        "import-qgc",
        help="turn a QGroundControl .plan into a scenario",
        description="Turn a QGroundControl .plan into a scenario TOML: home -> geo.origin, "
        "exclusion geofences -> no-fly obstacles, first / last waypoint -> start / goal.",
    )
    i.add_argument("mission", help="QGroundControl .plan file; - reads stdin")
    i.add_argument("-o", "--output", help="scenario TOML to write (default: standard output)")
    _force_arg(i)
    i.set_defaults(func=_cmd_import_qgc)

    v = sub.add_parser(
        "view",
        help="write a self-contained HTML view of a plan",
        description="Write a self-contained HTML page with the plan embedded (2D map, 3D view, "
        "report) and open it. No server needed.",
    )
    v.add_argument("plan", help="plan JSON (skyroute plan --out); - reads stdin")
    v.add_argument(
        "-o", "--output", help="HTML file (default: PLAN.html; stdout when PLAN is -; - for stdout)"
    )
    _force_arg(v)
    v.add_argument("--no-open", action="store_true", help="do not open a browser")
    _tile_args(v)
    v.set_defaults(func=_cmd_view)

    s = sub.add_parser(
        "serve",
        help="serve the interactive viewer with a local planning API",
        description="Serve the viewer with POST /api/plan: drag start and goal, add or remove "
        "obstacles, choose the planner, re-plan. Binds 127.0.0.1 unless --host says otherwise.",
    )
    s.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    s.add_argument("--port", type=int, default=8765, help="port (default 8765; 0: any free port)")
    s.add_argument("--scenario", help="scenario file the page opens with (default: a demo)")
    s.add_argument("--plan", help="plan JSON whose scenario the page opens with")
    s.add_argument(
        "--deadline",
        type=float,
        default=2.0,
        metavar="S",
        help="planning deadline per request (default 2 s)",
    )
    s.add_argument(
        "--max-body",
        type=int,
        default=1 << 20,
        metavar="BYTES",
        help="request body limit (default 1 MiB)",
    )
    s.add_argument(
        "--data-dir",
        metavar="DIR",
        help="serve the files of DIR (plans, data) under /data/; nothing outside it. "
        "Requests never name files: a scenario naming one is refused",
    )
    s.add_argument("--quiet", action="store_true", help="no request log")
    _tile_args(s)
    s.set_defaults(func=_cmd_serve)
