"""``skyroute serve``: the viewer with a local planning API.

    GET  /                 the viewer page, interactive, with the initial scenario embedded
    GET  /<file>           a file of the viewer's dist/ folder (nothing outside it)
    GET  /data/<file>      a file of the operator's ``--data-dir`` (404 without one)
    GET  /api/health       {"ok": true}
    GET  /api/planners     {"planners": [...]}
    GET  /api/scenario     the initial scenario (scenario-file structure)
    POST /api/plan         body (Content-Type: application/json): a scenario as JSON (the
                           file's structure), or {"toml": "<scenario TOML>"}; answer: the
                           plan dict (Plan.to_dict(): plan JSON + resolved scenario)

The server never touches the filesystem on a client's behalf. A scenario that names a
file anywhere (``[world.map] movingai``, ``[world.terrain] file`` or ``files``, ``[[world.import]]
file``: :data:`skyroute.scenario_doc.FILE_KEYS`) is refused with a 400 before anything
reads it, and files are served only from the viewer's own folder and the operator's
``data_dir``; a path that resolves outside them (``..``, a symlink out) is a 404.

Every client error is a 4xx with ``{"error": message}``: a body that is not JSON or a
scenario that does not validate (the message names the field), 400; a method the server
does not have, 405; no ``Content-Length``, 411; a body over ``max_body`` bytes, 413; a
content type other than JSON, 415; a request head (request line and headers) or a body
that does not arrive within ``read_timeout_s`` in all, 408 (a total time, so a client that
trickles a byte at a time cannot hold a thread). Every request plans under a deadline (the
scenario's own ``planner.deadline_s``, capped at the server's ``deadline_s``), and a
scenario whose grid would exceed ``max_cells`` cells is refused. Requests are served on
threads; the core releases the GIL while it plans, and at most ``workers`` plans run at
once (others wait, then get a 503).
The server binds 127.0.0.1 unless told otherwise.

>>> srv = make_server(port=0)
>>> srv.server_address[0]
'127.0.0.1'
>>> srv.server_close()
"""

from __future__ import annotations

import io
import json
import math
import mimetypes
import os
import re
import shutil
import stat
import sys
import threading
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlsplit

from skyroute._compat import tomllib
from skyroute.scenario_doc import check_document, file_references, to_json
from skyroute.viewer import DIST, page_html, scenario_from_resolved
from skyroute.viewer import to_json as page_json

__all__ = [
    "DEFAULT_SCENARIO",
    "PlanRequestError",
    "ViewerServer",
    "make_server",
    "plan_request",
    "serve",
]

#: The scenario shown when `serve` is given none.
DEFAULT_SCENARIO: dict[str, Any] = {
    "name": "serve-demo",
    "world": {
        "bounds": [[0, 100], [0, 80]],
        "resolution": 1.0,
        "obstacles": [
            {"kind": "circle", "center": [35, 40], "radius": 12},
            {"kind": "circle", "center": [65, 25], "radius": 9},
            {"kind": "polygon", "vertices": [[55, 50], [80, 50], [70, 70]]},
        ],
        "threats": [{"kind": "radar", "center": [60, 60], "radius": 15, "intensity": 1.0}],
    },
    "mission": {"start": [5, 5], "goal": [92, 72]},
    "planner": {"name": "astar"},
    "geo": {"origin": [47.397742, 8.545594, 488.0]},
}

#: The methods the server answers; any other is a 405 naming these.
ALLOWED_METHODS = "GET, HEAD, POST"

# Longest request path and path component the static handlers look at: anything longer
# is no file of theirs (and would make the OS answer ENAMETOOLONG).
_MAX_PATH = 1024
_MAX_NAME = 255
_LENGTH = re.compile(r"[0-9]{1,15}")


class PlanRequestError(ValueError):
    """A request the server refuses; ``status`` is the HTTP status to answer with."""

    def __init__(self, message: str, status: int = 400) -> None:
        super().__init__(message)
        self.status = status


def _scenario_dict(body: Any) -> dict[str, Any]:
    if isinstance(body, dict) and set(body) == {"toml"}:
        if not isinstance(body["toml"], str):
            raise PlanRequestError("toml: must be a string holding the scenario TOML")
        try:
            body = tomllib.loads(body["toml"])
        except tomllib.TOMLDecodeError as e:
            raise PlanRequestError(f"invalid TOML: {e}") from None
        except RecursionError:
            raise PlanRequestError("invalid TOML: nested too deeply") from None
    elif isinstance(body, dict) and "scenario" in body and "world" not in body:
        body = body["scenario"]
    if not isinstance(body, dict):
        raise PlanRequestError('the body must be a scenario object (or {"toml": "..."})')
    return body


def refuse_files(raw: Any) -> None:
    """Raises a 400 :class:`PlanRequestError` when the scenario names a file: the server
    reads no file a client names (see :data:`skyroute.scenario_doc.FILE_KEYS`)."""
    refs = file_references(raw)
    if refs:
        field, value = refs[0]
        shown = value if isinstance(value, str) and len(value) <= 80 else "..."
        raise PlanRequestError(
            f"{field} = {shown!r}: this server does not read files named by a request; "
            "send the data inline (shapes, [world.terrain] heights)"
        )


def _check_size(raw: dict[str, Any], max_cells: int) -> None:
    world = raw.get("world")
    if not isinstance(world, dict):
        return  # the core names the missing table
    bounds, res = world.get("bounds"), world.get("resolution", 1.0)
    try:
        cells = 1.0
        for lo, hi in bounds:  # type: ignore[union-attr]
            cells *= (float(hi) - float(lo)) / float(res) + 1.0
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        return  # malformed: the core says which field
    if not math.isfinite(cells) or cells > max_cells:
        raise PlanRequestError(
            f"world.bounds / world.resolution: {cells:.3g} grid cells, over this server's "
            f"limit of {max_cells}; use a coarser resolution",
            413,
        )
    rnd = world.get("random")
    if isinstance(rnd, dict) and isinstance(rnd.get("count"), int) and rnd["count"] > 10000:
        raise PlanRequestError("world.random.count: over this server's limit of 10000", 413)


def plan_request(
    body: Any,
    deadline_s: float = 2.0,
    max_cells: int = 4_000_000,
    max_memory_mb: float | None = None,
) -> dict[str, Any]:
    """Plans one API request body and returns the plan dict; raises PlanRequestError
    (and the package's ScenarioError / PlanningError) for bad input. ``max_memory_mb``
    is the core's memory budget per plan (None: the core's default)."""
    import skyroute
    from skyroute.geo import resolve_geo

    raw = _scenario_dict(body)
    check_document(raw)  # datetimes, NaN, nesting: a typed error naming the field
    refuse_files(raw)
    raw = resolve_geo(raw)
    _check_size(raw, max_cells)
    planner = raw.get("planner", {})
    if not isinstance(planner, dict):
        raise PlanRequestError("planner: must be a table")
    asked = planner.get("deadline_s")
    deadline = deadline_s
    if isinstance(asked, (int, float)) and not isinstance(asked, bool) and 0 < asked < deadline_s:
        deadline = float(asked)
    scn = skyroute.loads_scenario(to_json(raw), format="json")
    return skyroute.plan(scn, deadline_s=deadline, max_memory_mb=max_memory_mb).to_dict()


def _inside(root: Path, rel: str) -> Path | None:
    """The regular file ``root/rel`` when it resolves inside ``root`` (symlinks
    followed), else None; never raises for a hostile name."""
    if len(rel) > _MAX_PATH or "\x00" in rel or "\\" in rel:
        return None
    if any(len(part.encode("utf-8", "surrogateescape")) > _MAX_NAME for part in rel.split("/")):
        return None
    try:
        target = (root / rel).resolve()
        if not target.is_relative_to(root):
            return None
        if not stat.S_ISREG(os.stat(target).st_mode):
            return None  # a folder, a FIFO, a device
    except (OSError, ValueError, RuntimeError):  # ENAMETOOLONG, ELOOP, ENOENT, ...
        return None
    return target


class ViewerServer(ThreadingHTTPServer):
    """The viewer's HTTP server; see the module's docstring for what it answers."""

    daemon_threads = True
    # A burst of browser requests must not be refused by a short listen queue.
    request_queue_size = 64

    def __init__(
        self,
        address: tuple[str, int],
        scenario: dict[str, Any],
        plan: dict[str, Any] | None = None,
        tiles: str | None = None,
        deadline_s: float = 2.0,
        max_body: int = 1 << 20,
        max_cells: int = 4_000_000,
        workers: int = 4,
        quiet: bool = False,
        data_dir: str | Path | None = None,
        read_timeout_s: float = 10.0,
        max_memory_mb: float | None = None,
    ) -> None:
        if data_dir is not None and not Path(data_dir).is_dir():
            raise NotADirectoryError(f"--data-dir {data_dir}: not a directory")
        super().__init__(address, Handler)
        self.root = DIST.resolve()
        self.data_dir = Path(data_dir).resolve() if data_dir is not None else None
        self.scenario = scenario
        self.plan = plan
        self.tiles = tiles
        self.deadline_s = deadline_s
        self.max_body = max_body
        self.max_cells = max_cells
        self.read_timeout_s = read_timeout_s
        self.max_memory_mb = max_memory_mb
        self.slots = threading.BoundedSemaphore(workers)
        self.quiet = quiet

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        host = host.decode() if isinstance(host, bytes) else str(host)
        return f"http://{host}:{port}/"

    def answer_plan(self, raw: bytes) -> tuple[int, Any]:
        """The status and JSON answer of ``POST /api/plan`` with body ``raw``: what the
        handler sends, without the HTTP around it (which refuses an oversized body before
        reading it; this refuses one it is handed)."""
        if len(raw) > self.max_body:
            return 413, {
                "error": f"the body is {len(raw)} bytes, over the limit of {self.max_body}"
            }
        try:
            body = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            return 400, {"error": f"invalid JSON: {e}"}
        except RecursionError:
            return 400, {"error": "invalid JSON: nested too deeply"}
        except ValueError as e:  # an integer of more than 4300 digits
            return 400, {"error": f"invalid JSON: {e}"}
        if not self.slots.acquire(timeout=10.0):
            return 503, {"error": "the server is busy planning; try again"}
        try:
            return 200, self._plan_with_watchdog(body)
        except PlanRequestError as e:
            return e.status, {"error": str(e)}
        except ValueError as e:  # ScenarioError, PlanningError, GeoError
            return 400, {"error": str(e)}
        except TimeoutError as e:
            return 504, {"error": str(e)}
        except Exception as e:  # noqa: BLE001 - a bug must not kill the server
            return 500, {"error": f"{type(e).__name__}: {e}"}
        finally:
            self.slots.release()

    def _plan_with_watchdog(self, body: Any) -> dict[str, Any]:
        """Plans on a worker thread; the core stops itself at the deadline, and this
        answers 504 should it not, rather than holding the request forever."""
        out: dict[str, Any] = {}

        def work() -> None:
            try:
                out["plan"] = plan_request(
                    body, self.deadline_s, self.max_cells, self.max_memory_mb
                )
            except BaseException as e:  # noqa: BLE001
                out["error"] = e

        t = threading.Thread(target=work, daemon=True)
        t.start()
        t.join(self.deadline_s + 10.0)
        if t.is_alive():
            raise TimeoutError(f"planning ran past the deadline of {self.deadline_s} s")
        if "error" in out:
            raise out["error"]
        plan: dict[str, Any] = out["plan"]
        return plan


class _BodyTimeout(Exception):
    pass


class _DeadlineReader(io.RawIOBase):
    """The connection's bytes, each read waiting at most until the handler's current
    deadline (``Handler.io_deadline``: one total time for the request head, another for
    the body), so no sequence of slow reads outlasts it. A timeout while a request head
    has begun arriving marks the handler, which then answers 408."""

    def __init__(self, handler: Handler) -> None:
        super().__init__()
        self._h = handler

    def readable(self) -> bool:
        return True

    def readinto(self, b: Any) -> int:
        h = self._h
        left = h.io_deadline - time.monotonic()
        try:
            if left <= 0:
                raise TimeoutError("read_timeout_s passed")
            h.connection.settimeout(left)
            n = h.connection.recv_into(b)
        except TimeoutError:
            if h.reading_head and h.head_bytes > 0:
                h.head_timed_out = True
            raise
        if h.reading_head:
            h.head_bytes += n
        return n


class Handler(BaseHTTPRequestHandler):
    server: ViewerServer
    server_version = "skyroute"
    sys_version = ""

    def setup(self) -> None:
        # Every read goes through _DeadlineReader: the request head has read_timeout_s in
        # all (handle_one_request), the body as much again (_read_body).
        super().setup()
        self.io_deadline = time.monotonic() + self.server.read_timeout_s
        self.reading_head = True
        self.head_bytes = 0
        self.head_timed_out = False
        self.rfile = io.BufferedReader(_DeadlineReader(self), io.DEFAULT_BUFFER_SIZE)

    def handle_one_request(self) -> None:
        self.io_deadline = time.monotonic() + self.server.read_timeout_s
        self.reading_head, self.head_bytes, self.head_timed_out = True, 0, False
        super().handle_one_request()
        if self.head_timed_out:
            # The standard library drops a connection whose head timed out; a client that
            # had begun a request gets its answer (an idle keep-alive one is just closed).
            self.close_connection = True
            self.request_version = "HTTP/1.0"
            self.requestline = getattr(self, "requestline", "")
            self.command = getattr(self, "command", None) or "GET"
            try:
                self._error(
                    408,
                    f"the request head did not arrive within {self.server.read_timeout_s} s",
                )
            except OSError:
                pass  # the client has gone

    def parse_request(self) -> bool:
        ok = super().parse_request()
        self.reading_head = False  # the head is read (or refused): what follows is body
        return ok

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
        if not self.server.quiet:
            sys.stderr.write(f"{self.address_string()} - {format % args}\n")

    def send_error(self, code: int, message: str | None = None, explain: str | None = None) -> None:
        """The standard library's own refusals, as JSON and never a 5xx for a client's
        request: an unknown method is a 405 (it says 501), an HTTP version it does not
        speak a 400 (it says 505)."""
        if code == HTTPStatus.NOT_IMPLEMENTED:
            code, message = 405, f"method not allowed (allowed: {ALLOWED_METHODS})"
        elif code == HTTPStatus.HTTP_VERSION_NOT_SUPPORTED:
            code = 400
        self.close_connection = True
        # A request line it could not read leaves the version at HTTP/0.9, which gets no
        # status line: answer with one.
        self.request_version = "HTTP/1.0"
        try:
            self._error(code, message or HTTPStatus(code).phrase)
        except OSError:
            pass  # the client has gone

    def _send(self, status: int, body: bytes, ctype: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        if status == 405:
            self.send_header("Allow", ALLOWED_METHODS)
        if self.close_connection:
            self.send_header("Connection", "close")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, status: int, obj: Any) -> None:
        self._send(status, page_json(obj).encode(), "application/json")

    def _error(self, status: int, message: str) -> None:
        self._json(status, {"error": message})

    def _guarded(self, handler: Any) -> None:
        """Runs one method's handler: a client that hangs up is no error, and a bug is a
        500 with its name rather than a dropped connection."""
        try:
            handler()
        except (BrokenPipeError, ConnectionResetError):
            self.close_connection = True
        except Exception as e:  # noqa: BLE001 - a bug must not drop the connection
            self.log_error("internal error: %r", e)
            self.close_connection = True
            try:
                self._error(500, f"internal error: {type(e).__name__}")
            except OSError:
                pass

    def _page(self) -> None:
        from skyroute.api import PLANNERS

        data = {
            "mode": "serve",
            "scenario": self.server.scenario,
            "plan": self.server.plan,
            "tiles": self.server.tiles or "none",
            "planners": list(PLANNERS),
            "api": "api/plan",
        }
        self._send(200, page_html(data).encode(), "text/html; charset=utf-8")

    def do_HEAD(self) -> None:  # noqa: N802
        self._guarded(self._get)

    def do_GET(self) -> None:  # noqa: N802
        self._guarded(self._get)

    def do_POST(self) -> None:  # noqa: N802
        self._guarded(self._post)

    def _get(self) -> None:
        path = unquote(urlsplit(self.path).path)
        if path in ("/", "/index.html"):
            return self._page()
        if path == "/api/health":
            return self._json(200, {"ok": True})
        if path == "/api/planners":
            from skyroute.api import PLANNERS

            return self._json(200, {"planners": list(PLANNERS)})
        if path == "/api/scenario":
            return self._json(200, self.server.scenario)
        if path == "/api/plan":
            return self._error(405, "POST a scenario to /api/plan")
        if path.startswith("/api/"):
            return self._error(404, f"no such endpoint: {path[:200]}")
        if path.startswith("/data/"):
            if self.server.data_dir is None:
                return self._error(404, "this server has no --data-dir")
            return self._file(self.server.data_dir, path[len("/data/") :])
        self._file(self.server.root, path.lstrip("/"))

    def _file(self, root: Path, rel: str) -> None:
        target = _inside(root, rel)
        if target is None:
            return self._error(404, "not found")
        try:
            f = target.open("rb")
        except OSError:
            return self._error(404, "not found")
        with f:
            size = os.fstat(f.fileno()).st_size
            ctype = mimetypes.guess_type(target.name)[0] or "application/octet-stream"
            self.send_response(200)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(size))
            self.send_header("X-Content-Type-Options", "nosniff")
            self.end_headers()
            if self.command != "HEAD":
                shutil.copyfileobj(f, self.wfile)

    def _post(self) -> None:
        path = urlsplit(self.path).path
        if path != "/api/plan":
            return self._error(404, f"no such endpoint: {path[:200]}")
        ctype = self.headers.get_content_type()
        length = self.headers.get("Content-Length")
        self.close_connection = True  # the body may be left unread: no keep-alive
        if self.headers.get("Transfer-Encoding") is not None:
            return self._error(411, "send the body with a Content-Length, not chunked")
        if length is None or not _LENGTH.fullmatch(length.strip()):
            return self._error(411, "a Content-Length header is required")
        n = int(length)
        if n > self.server.max_body:
            return self._error(
                413, f"the body is {n} bytes, over the limit of {self.server.max_body}"
            )
        if ctype != "application/json":
            return self._error(415, f"Content-Type {ctype}: send application/json")
        try:
            raw = self._read_body(n)
        except _BodyTimeout:
            return self._error(
                408, f"the body did not arrive within {self.server.read_timeout_s} s"
            )
        if raw is None:
            return  # the client hung up
        status, answer = self.server.answer_plan(raw)
        self._json(status, answer)

    def _read_body(self, n: int) -> bytes | None:
        """Reads ``n`` bytes within ``read_timeout_s`` in all (a slow body is a 408);
        None when the client closes first."""
        self.io_deadline = time.monotonic() + self.server.read_timeout_s
        buf = bytearray()
        try:
            while len(buf) < n:
                chunk = self.rfile.read1(min(n - len(buf), 1 << 16))
                if not chunk:
                    return None
                buf += chunk
        except TimeoutError:
            raise _BodyTimeout from None
        return bytes(buf)


def _initial_scenario(
    scenario: str | Path | dict[str, Any] | None, plan: dict[str, Any] | None
) -> dict[str, Any]:
    if isinstance(scenario, dict):
        return scenario
    if scenario is not None:
        p = Path(scenario)
        text = p.read_text(encoding="utf-8")
        raw = json.loads(text) if p.suffix.lower() == ".json" else tomllib.loads(text)
        world = raw.get("world", {})
        if isinstance(world, dict) and ("map" in world or "random" in world):
            # The page edits explicit shapes: take the resolved scenario instead.
            import skyroute

            return scenario_from_resolved(skyroute.load_scenario(p).to_dict())
        return raw
    if plan and isinstance(plan.get("scenario"), dict):
        return scenario_from_resolved(plan["scenario"])
    return json.loads(json.dumps(DEFAULT_SCENARIO))


def make_server(
    host: str = "127.0.0.1",
    port: int = 8765,
    scenario: str | Path | dict[str, Any] | None = None,
    plan: dict[str, Any] | None = None,
    tiles: str | None = None,
    **kw: Any,
) -> ViewerServer:
    """A viewer server bound to ``host:port`` (port 0: any free port), not yet serving.
    ``scenario`` (a file or a scenario dict) is what the page opens with; without one, the
    scenario of ``plan``, else a small demo."""
    return ViewerServer(
        (host, port), _initial_scenario(scenario, plan), plan=plan, tiles=tiles, **kw
    )


def serve(host: str = "127.0.0.1", port: int = 8765, **kw: Any) -> None:
    """Serves until interrupted (Ctrl-C)."""
    srv = make_server(host, port, **kw)
    print(f"skyroute viewer on {srv.url} (Ctrl-C to stop)", flush=True)
    try:
        srv.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        srv.server_close()
