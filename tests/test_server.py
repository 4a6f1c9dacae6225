"""skyroute serve: the local planning API and its safety limits (loopback only)."""

from __future__ import annotations

import http.client
import json
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import pytest

from skyroute.viewer.server import DEFAULT_SCENARIO, ViewerServer, make_server

skyroute = pytest.importorskip("skyroute")


@pytest.fixture(scope="module")
def server() -> Iterator[ViewerServer]:
    srv = make_server(port=0, quiet=True, max_body=64 * 1024, deadline_s=1.0)
    t = threading.Thread(target=srv.serve_forever, daemon=True)
    t.start()
    yield srv
    srv.shutdown()
    srv.server_close()


def request(srv, method: str, path: str, body: bytes | None = None, headers: dict | None = None):
    host, port = srv.server_address[:2]
    conn = http.client.HTTPConnection(host, port, timeout=30)
    try:
        conn.request(method, path, body=body, headers=headers or {})
        res = conn.getresponse()
        return res.status, res.getheader("Content-Type"), res.read()
    finally:
        conn.close()


def post(srv, obj) -> tuple[int, dict]:
    data = obj if isinstance(obj, bytes) else json.dumps(obj).encode()
    status, _, body = request(srv, "POST", "/api/plan", data, {"Content-Type": "application/json"})
    return status, json.loads(body)


def test_binds_loopback_by_default(server):
    assert server.server_address[0] == "127.0.0.1"


def test_page_and_health(server):
    status, ctype, body = request(server, "GET", "/")
    assert status == 200 and ctype.startswith("text/html")
    html = body.decode()
    assert '"mode": "serve"' in html and '"api": "api/plan"' in html
    assert request(server, "GET", "/api/health")[2] == b'{"ok": true}'
    status, _, body = request(server, "GET", "/api/planners")
    assert status == 200 and "astar" in json.loads(body)["planners"]


def test_plan_a_scenario(server):
    status, plan = post(server, DEFAULT_SCENARIO)
    assert status == 200, plan
    assert plan["status"] == "exact" and len(plan["path"]) == len(plan["source"]) > 1
    assert plan["scenario"]["geo_origin"] == DEFAULT_SCENARIO["geo"]["origin"]
    assert plan["path"][0] == DEFAULT_SCENARIO["mission"]["start"]


def test_plan_from_toml(server):
    toml = """
[world]
bounds = [[0, 30], [0, 30]]
[mission]
start = [1, 1]
goal = [28, 25]
"""
    status, plan = post(server, {"toml": toml})
    assert status == 200 and plan["status"] == "exact"


@pytest.mark.parametrize(
    "body, match",
    [
        (b"{not json", "invalid JSON"),
        (b"[1, 2]", "scenario object"),
        ({"toml": "[world\nbounds = 3"}, "invalid TOML"),
        ({"world": {"bounds": [[0, 10], [0, 10]]}}, "mission"),
        (
            {
                "world": {"bounds": [[0, 10], [0, 10]], "bogus": 1},
                "mission": {"start": [1, 1], "goal": [2, 2]},
            },
            "bogus",
        ),
        (
            {
                "world": {
                    "bounds": [[0, 10], [0, 10]],
                    "obstacles": [{"kind": "circle", "center": [5, 5], "radius": -1}],
                },
                "mission": {"start": [1, 1], "goal": [9, 9]},
            },
            "radius",
        ),
        (
            {
                "world": {"bounds": [[0, 10], [0, 10]]},
                "mission": {"start": [1, 1], "goal": [20, 5]},
            },
            "mission.goal",
        ),
        (
            {
                "world": {"bounds": [[0, 10], [0, 10]], "map": {"movingai": "/etc/passwd"}},
                "mission": {"start": [1, 1], "goal": [2, 2]},
            },
            "world.map",
        ),
        (
            {
                "world": {
                    "bounds": [[0, 10], [0, 10]],
                    "obstacles": [{"kind": "circle", "center_geo": [1, 2], "radius": 1}],
                },
                "mission": {"start": [1, 1], "goal": [2, 2]},
            },
            "geo.origin",
        ),
    ],
)
def test_bad_input_is_a_400_with_the_message(server, body, match):
    status, res = post(server, body)
    assert status == 400, res
    assert match in res["error"]


def test_deeply_nested_json_is_a_400(server):
    status, res = post(server, b"[" * 20000 + b"]" * 20000)
    assert status == 400 and "nested" in res["error"]


def test_body_size_is_capped(server):
    status, res = post(server, b" " * (65 * 1024))
    assert status == 413 and "limit" in res["error"]


def test_huge_grid_is_refused(server):
    sc = {
        "world": {"bounds": [[0, 1e6], [0, 1e6]], "resolution": 0.01},
        "mission": {"start": [1, 1], "goal": [2, 2]},
    }
    status, res = post(server, sc)
    assert status == 413 and "resolution" in res["error"]


def test_missing_content_length_is_refused(server):
    host, port = server.server_address[:2]
    conn = http.client.HTTPConnection(host, port, timeout=10)
    conn.putrequest("POST", "/api/plan")
    conn.endheaders()
    res = conn.getresponse()
    assert res.status == 411
    conn.close()


def test_deadline_is_capped_by_the_server():
    srv = make_server(port=0, quiet=True, deadline_s=0.02)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    try:
        sc = json.loads(json.dumps(DEFAULT_SCENARIO))
        sc["planner"]["deadline_s"] = 1e9  # asks for more than the server gives
        sc["world"]["resolution"] = 0.05  # 3.2 million cells: A* needs far more than 20 ms
        t0 = time.perf_counter()
        status, plan = post(srv, sc)
        wall = time.perf_counter() - t0
        assert status == 200
        assert plan["status"] == "timeout", plan["stats"]
        assert wall < 2.0
    finally:
        srv.shutdown()
        srv.server_close()


@pytest.mark.parametrize(
    "path",
    [
        "/../../../../etc/passwd",
        "/%2e%2e/%2e%2e/etc/passwd",
        "/..%2f..%2fetc%2fpasswd",
        "//etc/passwd",
        "/dist/../../__init__.py",
        "/%00index.html",
    ],
)
def test_no_file_outside_the_served_directory(server, path):
    status, _, body = request(server, "GET", path)
    assert status == 404 and b"root:" not in body


def test_static_files_inside_are_served(server):
    status, ctype, body = request(server, "GET", "/index.html")
    assert status == 200 and b"skyroute-data" in body


def test_unknown_endpoints(server):
    assert request(server, "GET", "/api/nope")[0] == 404
    assert request(server, "POST", "/api/other", b"{}", {"Content-Length": "2"})[0] == 404


def test_concurrent_requests(server):
    bodies = []
    for i in range(12):
        sc = json.loads(json.dumps(DEFAULT_SCENARIO))
        sc["mission"]["goal"] = [92 - i, 72]
        bodies.append(sc)
    bodies += [b"{broken"] * 4
    with ThreadPoolExecutor(max_workers=8) as pool:
        results = list(pool.map(lambda b: post(server, b), bodies))
    assert [s for s, _ in results] == [200] * 12 + [400] * 4
    goals = [r["path"][-1][0] for _, r in results[:12]]
    assert goals == [92 - i for i in range(12)]
    assert request(server, "GET", "/api/health")[0] == 200  # still up


def test_initial_scenario_from_a_file_with_random_obstacles():
    from skyroute.viewer.server import _initial_scenario

    path = skyroute.scenario_path("paper-3d")
    sc = _initial_scenario(path, None)
    assert "random" not in sc["world"]  # generated obstacles are made explicit to edit them
    scn = skyroute.load_scenario(path)
    assert len(sc["world"]["obstacles"]) == len(scn.obstacles) > 0
    again = skyroute.loads_scenario(json.dumps(sc), format="json")
    assert again.dim == 3 and again.start == scn.start


def test_initial_scenario_from_a_plan_and_the_default():
    from skyroute.viewer.server import _initial_scenario

    plan = skyroute.plan(skyroute.load_scenario(skyroute.scenario_path("paper-2d"))).to_dict()
    sc = _initial_scenario(None, plan)
    assert sc["mission"]["start"] == plan["scenario"]["start"]
    assert _initial_scenario(None, None) == DEFAULT_SCENARIO
    assert _initial_scenario(None, None) is not DEFAULT_SCENARIO  # a copy the page may edit
