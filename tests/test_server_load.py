"""skyroute serve under load and abuse, on loopback: 32 concurrent clients send a seeded
mix of valid plans, malformed JSON, oversized and slow bodies, wrong methods and content
types, file-naming scenarios and path traversal. Only 2xx/4xx answers, every request
answered, no crash, nothing left hanging, RSS growth under 50 MB.

``make test`` runs a slice (500 requests); the full run is

    SKYROUTE_LOAD_REQUESTS=10000 .venv/bin/pytest tests/test_server_load.py -s

(``make fuzz`` runs it), which prints the counts.
"""

from __future__ import annotations

import json
import os
import random
import socket
import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor

import pytest

from skyroute.viewer.server import DEFAULT_SCENARIO, make_server

REQUESTS = int(os.environ.get("SKYROUTE_LOAD_REQUESTS", "500"))
CLIENTS = 32
SEED = int(os.environ.get("SKYROUTE_LOAD_SEED", "16"))
MAX_BODY = 64 * 1024
READ_TIMEOUT_S = 0.3


def _rss_mb() -> float:
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS")  # pragma: no cover - Linux only


def _post(body: bytes, ctype: str = "application/json", length: int | None = None) -> bytes:
    n = len(body) if length is None else length
    head = (
        f"POST /api/plan HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: {ctype}\r\n"
        f"Content-Length: {n}\r\n\r\n"
    )
    return head.encode() + body


def _scenario(rng: random.Random) -> dict:
    sc = json.loads(json.dumps(DEFAULT_SCENARIO))
    sc["mission"]["goal"] = [rng.uniform(85, 95), rng.uniform(65, 75)]
    sc["planner"]["name"] = rng.choice(["astar", "theta_star", "hybrid", "apf_improved"])
    return sc


def make_request(i: int) -> tuple[str, bytes, float]:
    """Request ``i`` of the seeded mix: (kind, bytes to send, seconds to stall after)."""
    rng = random.Random(SEED * 1_000_003 + i)
    kind = rng.choice(KINDS)
    stall = 0.0
    if kind == "plan":
        data = _post(json.dumps(_scenario(rng)).encode())
    elif kind == "plan_toml":
        toml = "[world]\nbounds = [[0, 30], [0, 30]]\n[mission]\nstart = [1, 1]\ngoal = [28, 25]\n"
        data = _post(json.dumps({"toml": toml}).encode())
    elif kind == "bad_json":
        good = json.dumps(_scenario(rng)).encode()
        cut = rng.randrange(1, len(good))
        data = _post(rng.choice([good[:cut], b"{not json", b"\xff\xfe", b"[" * 5000, b""]))
    elif kind == "bad_scenario":
        sc = _scenario(rng)
        sc["world"][rng.choice(["bogus", "resolution", "bounds"])] = rng.choice(
            [-1, "x", None, [[1e308, -1e308]], [], {}]
        )
        data = _post(json.dumps(sc).encode())
    elif kind == "names_file":
        sc = _scenario(rng)
        sc["world"]["terrain"] = {"resolution": 1.0, "file": "/dev/zero"}
        data = _post(json.dumps(sc).encode())
    elif kind == "huge_grid":
        sc = _scenario(rng)
        sc["world"]["resolution"] = 0.001
        data = _post(json.dumps(sc).encode())
    elif kind == "oversized":
        data = _post(b" " * 1024, length=MAX_BODY + rng.randrange(1, 1 << 30))
    elif kind == "slow_body":
        data = _post(b'{"world": ', length=200)
        stall = READ_TIMEOUT_S * 2
    elif kind == "slow_head":
        # A request head that stops half-way: the head's total time runs out (408).
        data = b"GET /api/health HTTP/1.1\r\nHost: x\r\nX-Slow: aaaa"
        stall = READ_TIMEOUT_S * 2
    elif kind == "wrong_ctype":
        data = _post(json.dumps(_scenario(rng)).encode(), rng.choice(["text/plain", "a/b"]))
    elif kind == "no_length":
        data = b"POST /api/plan HTTP/1.1\r\nContent-Type: application/json\r\n\r\n{}"
    elif kind == "wrong_method":
        method = rng.choice(["PUT", "DELETE", "PATCH", "OPTIONS", "CONNECT", "FOO"])
        data = f"{method} /api/plan HTTP/1.1\r\nContent-Length: 0\r\n\r\n".encode()
    elif kind == "traversal":
        path = rng.choice(
            [
                "/../../../../etc/passwd",
                "/%2e%2e/%2e%2e/etc/passwd",
                "/data/../../etc/passwd",
                "/" + "a" * rng.randrange(250, 5000),
                "/%00",
                "//proc/self/environ",
            ]
        )
        data = f"GET {path} HTTP/1.1\r\nHost: x\r\n\r\n".encode()
    elif kind == "garbage":
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200))) + b"\r\n\r\n"
    else:  # "get"
        path = rng.choice(["/", "/api/health", "/api/planners", "/api/scenario", "/index.html"])
        data = f"GET {path} HTTP/1.1\r\nHost: x\r\n\r\n".encode()
    return kind, data, stall


KINDS = (
    ["plan"] * 6
    + ["plan_toml", "bad_json", "bad_json", "bad_scenario", "names_file", "huge_grid"]
    + ["oversized", "slow_body", "slow_head", "wrong_ctype", "no_length", "wrong_method"]
    + ["traversal"]
    + ["garbage", "get", "get"]
)


def send(port: int, i: int) -> tuple[str, int | None, float]:
    """Sends request ``i``; (kind, status or None when no answer came, seconds)."""
    kind, data, stall = make_request(i)
    t0 = time.perf_counter()
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=30) as s:
            s.sendall(data)
            if stall:
                time.sleep(stall)
            answer = b""
            while chunk := s.recv(65536):
                answer += chunk
                if len(answer) > 16 and b"\r\n" in answer:
                    break  # the status line is all this counts
    except OSError:
        return kind, None, time.perf_counter() - t0
    try:
        status = int(answer.split(b" ", 2)[1])
    except (IndexError, ValueError):
        return kind, None, time.perf_counter() - t0
    return kind, status, time.perf_counter() - t0


def run_load(requests: int, clients: int = CLIENTS) -> dict:
    srv = make_server(
        port=0, quiet=True, max_body=MAX_BODY, deadline_s=0.2, read_timeout_s=READ_TIMEOUT_S
    )
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    port = srv.server_address[1]
    try:
        for i in range(200):  # warm up: the first plans build caches, arenas, lazy imports
            send(port, i)
        threads0, rss0 = threading.active_count(), _rss_mb()
        t0 = time.perf_counter()
        with ThreadPoolExecutor(max_workers=clients) as pool:
            results = list(pool.map(lambda i: send(port, i), range(requests)))
        wall = time.perf_counter() - t0
        healthy = send(port, 10**9)  # any index; a GET or a POST, it must be answered
        for _ in range(100):  # handler threads end once their answer is out
            if threading.active_count() <= threads0:
                break
            time.sleep(0.05)
        rss1 = _rss_mb()
        left = threading.active_count() - threads0
    finally:
        srv.shutdown()
        srv.server_close()
    by_status = Counter(s for _, s, _ in results)
    return {
        "requests": requests,
        "clients": clients,
        "wall_s": wall,
        "rate_per_s": requests / wall,
        "by_status": dict(sorted(by_status.items(), key=lambda kv: (kv[0] is None, kv[0] or 0))),
        "by_kind": dict(Counter(k for k, _, _ in results)),
        "no_answer": [i for i, (_, s, _) in enumerate(results) if s is None],
        "server_errors": [i for i, (_, s, _) in enumerate(results) if s is not None and s >= 500],
        "slowest_s": max(t for _, _, t in results),
        "rss_growth_mb": rss1 - rss0,
        "threads_left": left,
        "healthy": healthy[1] is not None and healthy[1] < 500,
    }


def test_the_server_under_load_and_abuse():
    out = run_load(REQUESTS)
    print("\nserver load:", json.dumps(out, default=str))
    assert out["no_answer"] == [] and out["server_errors"] == []
    assert all(200 <= s < 500 for s in out["by_status"]), out["by_status"]
    assert 200 in out["by_status"] and 400 in out["by_status"] and 405 in out["by_status"]
    assert out["healthy"] and out["threads_left"] <= 0
    assert out["rss_growth_mb"] < 50.0
    assert out["slowest_s"] < 20.0 and out["wall_s"] < max(60.0, REQUESTS * 0.05)


@pytest.fixture(scope="module")
def mix_server():
    srv = make_server(
        port=0, quiet=True, max_body=MAX_BODY, deadline_s=0.2, read_timeout_s=READ_TIMEOUT_S
    )
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield srv
    srv.shutdown()
    srv.server_close()


EXPECTED = {
    "plan": {200},
    "plan_toml": {200},
    "bad_json": {400},
    "bad_scenario": {400},
    "names_file": {400},
    "huge_grid": {413},
    "oversized": {413},
    "slow_body": {408},
    "slow_head": {408},
    "wrong_ctype": {415},
    "no_length": {411},
    "wrong_method": {405},
    "traversal": {404},
    "garbage": {400, 405, 414},
    "get": {200},
}


@pytest.mark.parametrize("i", range(40))
def test_each_kind_gets_the_answer_it_should(mix_server, i):
    """The mix's requests, one by one, against what each kind must answer."""
    kind, status, _ = send(mix_server.server_address[1], i)
    assert status in EXPECTED[kind], (kind, status)
