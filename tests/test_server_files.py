"""skyroute serve never touches the filesystem on a client's behalf, and answers every
client error with a 4xx (loopback only; each server here is started and stopped by its
test)."""

from __future__ import annotations

import http.client
import json
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from skyroute.viewer.server import DEFAULT_SCENARIO, ViewerServer, make_server


def _start(**kw) -> ViewerServer:
    srv = make_server(port=0, quiet=True, deadline_s=1.0, **kw)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    return srv


@pytest.fixture(scope="module")
def server() -> Iterator[ViewerServer]:
    srv = _start(read_timeout_s=0.5)
    yield srv
    srv.shutdown()
    srv.server_close()


def request(srv, method, path, body=None, headers=None):
    host, port = srv.server_address[:2]
    conn = http.client.HTTPConnection(host, port, timeout=10)
    try:
        conn.request(method, path, body=body, headers=headers or {})
        res = conn.getresponse()
        return res.status, dict(res.getheaders()), res.read()
    finally:
        conn.close()


def post(srv, obj, ctype="application/json"):
    data = obj if isinstance(obj, bytes) else json.dumps(obj).encode()
    status, headers, body = request(srv, "POST", "/api/plan", data, {"Content-Type": ctype})
    return status, json.loads(body) if body else None


def raw_exchange(srv, data: bytes, wait_s: float = 0.0) -> bytes:
    host, port = srv.server_address[:2]
    with socket.create_connection((host, port), timeout=10) as s:
        s.sendall(data)
        if wait_s:
            time.sleep(wait_s)
        chunks = []
        while chunk := s.recv(65536):
            chunks.append(chunk)
    return b"".join(chunks)


def scenario_with(**world) -> dict:
    sc = json.loads(json.dumps(DEFAULT_SCENARIO))
    sc["world"].update(world)
    return sc


@pytest.mark.parametrize(
    "world, field",
    [
        ({"terrain": {"resolution": 1.0, "file": "/dev/zero"}}, "world.terrain.file"),
        ({"terrain": {"resolution": 1.0, "file": "/etc/passwd"}}, "world.terrain.file"),
        ({"map": {"movingai": "/proc/self/environ"}}, "world.map.movingai"),
        ({"import": [{"file": "roads.geojson"}]}, "world.import[0].file"),
    ],
)
def test_a_scenario_naming_a_file_is_refused_before_anything_reads_it(server, world, field):
    t0 = time.perf_counter()
    status, res = post(server, scenario_with(**world))
    assert status == 400, res
    assert res["error"].startswith(field) and "does not read files" in res["error"]
    assert time.perf_counter() - t0 < 1.0  # /dev/zero was not read


def test_a_toml_body_naming_a_file_is_refused(server):
    toml = """
[world]
bounds = [[0, 30], [0, 30]]
[world.terrain]
resolution = 1.0
file = "/dev/zero"
[mission]
start = [1, 1]
goal = [28, 25]
"""
    status, res = post(server, {"toml": toml})
    assert status == 400 and "world.terrain.file" in res["error"]


@pytest.mark.parametrize(
    "body, field",
    [
        ({"toml": "name = 1979-05-27T07:32:00Z\n[world]\nbounds = [[0, 9], [0, 9]]"}, "name"),
        (b'{"world": {"bounds": [[0, 10], [0, 10]], "resolution": NaN}}', "world.resolution"),
        (b'{"x": ' + b"[" * 100 + b"]" * 100 + b"}", "x[0]"),
        (b'{"world": {"bounds": [[0, 10], [0, 1' + b"0" * 30 + b"]]}}", "world.bounds[1][1]"),
    ],
)
def test_values_no_scenario_takes_are_a_400_naming_the_field(server, body, field):
    status, res = post(server, body)
    assert status == 400, res
    assert res["error"].startswith(field), res


@pytest.mark.parametrize("method", ["PUT", "DELETE", "PATCH", "OPTIONS", "BREW", "TRACE"])
def test_unknown_methods_are_a_405(server, method):
    status, headers, body = request(server, method, "/api/plan", b"{}")
    assert status == 405
    assert headers["Allow"] == "GET, HEAD, POST" and "allowed" in json.loads(body)["error"]


def test_get_of_the_plan_endpoint_is_a_405(server):
    assert request(server, "GET", "/api/plan")[0] == 405


@pytest.mark.parametrize("ctype", ["text/plain", "application/x-www-form-urlencoded", None])
def test_a_body_that_is_not_json_by_its_type_is_a_415(server, ctype):
    headers = {"Content-Type": ctype} if ctype else {}
    status, _, body = request(server, "POST", "/api/plan", json.dumps(DEFAULT_SCENARIO), headers)
    assert status == 415 and "application/json" in json.loads(body)["error"]


def test_json_with_a_charset_is_accepted(server):
    status, res = post(server, DEFAULT_SCENARIO, "application/json; charset=utf-8")
    assert status == 200 and res["status"] == "exact"


def test_a_chunked_body_is_a_411(server):
    head = (
        b"POST /api/plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Transfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n"
    )
    assert raw_exchange(server, head).startswith(b"HTTP/1.0 411")


def test_a_slow_body_is_a_408(server):
    head = (
        b"POST /api/plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b'Content-Length: 1000\r\n\r\n{"world": '
    )
    t0 = time.perf_counter()
    answer = raw_exchange(server, head)
    assert answer.startswith(b"HTTP/1.0 408") and b"did not arrive" in answer
    assert time.perf_counter() - t0 < 5.0


def test_a_body_that_trickles_in_is_a_408_on_the_total_time(server):
    host, port = server.server_address[:2]
    with socket.create_connection((host, port), timeout=10) as s:
        s.sendall(
            b"POST /api/plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            b"Content-Length: 1000\r\n\r\n"
        )
        t0 = time.perf_counter()
        answer = b""
        for _ in range(10):  # one byte every 0.1 s, each within the per-read timeout
            try:
                s.sendall(b" ")
            except OSError:
                break
            time.sleep(0.1)
        s.settimeout(5)
        while chunk := s.recv(65536):
            answer += chunk
    assert answer.startswith(b"HTTP/1.0 408")
    assert time.perf_counter() - t0 < 5.0


def test_a_head_that_trickles_in_is_a_408_on_the_total_time(server):
    # One byte of the request head every 0.1 s: each read is well within the per-read
    # wait, but the head as a whole is not within read_timeout_s (0.5 s here).
    host, port = server.server_address[:2]
    head = b"GET /api/health HTTP/1.1\r\nHost: x\r\nX-Slow: " + b"a" * 40 + b"\r\n\r\n"
    with socket.create_connection((host, port), timeout=10) as s:
        t0 = time.perf_counter()
        for byte in head:
            try:
                s.sendall(bytes([byte]))
            except OSError:
                break
            time.sleep(0.1)
            if time.perf_counter() - t0 > 3.0:
                break
        s.settimeout(5)
        answer = b""
        try:
            while chunk := s.recv(65536):
                answer += chunk
        except OSError:
            pass
    assert answer.startswith(b"HTTP/1.0 408"), answer[:80]
    assert b"request head did not arrive" in answer
    assert time.perf_counter() - t0 < 5.0


def test_an_idle_connection_is_closed_without_an_answer(server):
    host, port = server.server_address[:2]
    with socket.create_connection((host, port), timeout=5) as s:
        t0 = time.perf_counter()
        assert s.recv(100) == b""  # closed after read_timeout_s, nothing sent
        assert time.perf_counter() - t0 < 3.0


def test_an_http_version_the_server_does_not_speak_is_a_400(server):
    assert raw_exchange(server, b"GET / HTTP/2.0\r\n\r\n").startswith(b"HTTP/1.0 400")


@pytest.mark.parametrize(
    "path",
    ["/" + "a" * 300, "/" + "a" * 300 + "/x", "/data/" + "b" * 300, "/" + "c/" * 2000, "/%ff%fe"],
)
def test_long_and_odd_names_are_answered_not_dropped(server, path):
    status, _, _ = request(server, "GET", path)
    assert status in (404, 414)


@pytest.fixture()
def data_server(tmp_path: Path) -> Iterator[tuple[ViewerServer, Path]]:
    data = tmp_path / "data"
    data.mkdir()
    (data / "plan.json").write_text('{"status": "exact"}', encoding="utf-8")
    (data / "sub").mkdir()
    (data / "sub" / "a.txt").write_text("inside", encoding="utf-8")
    (tmp_path / "secret.txt").write_text("outside", encoding="utf-8")
    (data / "escape").symlink_to(tmp_path / "secret.txt")
    (data / "escape-dir").symlink_to(tmp_path)
    (data / "zero").symlink_to("/dev/zero")
    (data / "alias.json").symlink_to(data / "plan.json")
    srv = _start(data_dir=data)
    yield srv, data
    srv.shutdown()
    srv.server_close()


def test_the_data_dir_serves_its_files(data_server):
    srv, _ = data_server
    status, headers, body = request(srv, "GET", "/data/plan.json")
    assert status == 200 and json.loads(body) == {"status": "exact"}
    assert headers["Content-Type"] == "application/json"
    assert request(srv, "GET", "/data/sub/a.txt")[2] == b"inside"
    assert request(srv, "GET", "/data/alias.json")[0] == 200  # a symlink that stays inside


@pytest.mark.parametrize(
    "path",
    [
        "/data/../secret.txt",
        "/data//etc/passwd",
        "/data/%2fetc%2fpasswd",
        "/data/%2e%2e/secret.txt",
        "/data/sub/../../secret.txt",
        "/data/escape",
        "/data/escape-dir/secret.txt",
        "/data/zero",
        "/data/sub",
        "/data/",
        "/data/nope.json",
    ],
)
def test_nothing_outside_the_data_dir_or_not_a_file(data_server, path):
    srv, _ = data_server
    status, _, body = request(srv, "GET", path)
    assert status == 404 and b"outside" not in body


def test_without_a_data_dir_data_paths_are_404(server):
    status, _, body = request(server, "GET", "/data/plan.json")
    assert status == 404 and b"data-dir" in body


def test_a_data_dir_that_is_not_a_directory_is_refused(tmp_path):
    with pytest.raises(NotADirectoryError):
        make_server(port=0, data_dir=tmp_path / "missing")


@pytest.mark.parametrize("line", [b"garbage\r\n\r\n", b"GET\r\n\r\n", b"GET / HTTP/1.1 x\r\n\r\n"])
def test_a_request_line_it_cannot_read_is_a_400_with_a_status_line(server, line):
    assert raw_exchange(server, line).startswith(b"HTTP/1.0 400")


def test_the_cli_takes_a_data_dir():
    from skyroute.cli import build_parser

    args = build_parser().parse_args(["serve", "--data-dir", "plans", "--port", "0"])
    assert args.data_dir == "plans" and args.func.__name__ == "_cmd_serve"


def test_answer_plan_refuses_an_oversized_body_it_is_handed():
    srv = make_server(port=0, quiet=True, max_body=100)
    try:
        status, answer = srv.answer_plan(b" " * 101)
        assert status == 413 and "limit of 100" in answer["error"]
        status, _ = srv.answer_plan(b"{}")
        assert status == 400
    finally:
        srv.server_close()
