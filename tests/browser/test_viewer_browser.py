"""The viewer in a real headless browser (Debian's chromium through Playwright)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

READY = "window.__skyroute && window.__skyroute.ready"


def _plan_dict() -> dict:
    from skyroute.viewer.server import DEFAULT_SCENARIO, plan_request

    return plan_request(json.loads(json.dumps(DEFAULT_SCENARIO)))


def _state(bp: Any) -> dict:
    return bp.page.evaluate(
        """() => { const h = window.__skyroute; return {
            ready: h.ready, mode: h.mode, planCount: h.planCount, pathVertices: h.pathVertices,
            path: h.plan ? h.plan.path : null, status: h.plan ? h.plan.status : null,
            length: h.plan ? h.plan.length : null, lastError: h.lastError, view3d: h.view3d,
            scenario: h.scenario,
            reportLength: document.getElementById('report').dataset.length,
            reportVertices: document.getElementById('report').dataset.vertices,
            mapVertices: document.getElementById('map').dataset.pathVertices }; }"""
    )


def _non_blank(png: Path) -> tuple[int, float]:
    from PIL import Image, ImageStat

    img = Image.open(png).convert("RGB")
    colours = len(img.resize((320, 200)).getcolors(maxcolors=1 << 16) or [])
    spread = max(ImageStat.Stat(img).stddev)
    return colours, spread


def test_static_view_loads_without_errors(browser_page: Any, tmp_path: Path, artifacts: Path):
    from skyroute.viewer import write_view

    plan = _plan_dict()
    html = write_view(plan, tmp_path / "view.html", tiles=None)
    t0 = time.perf_counter()
    browser_page.page.goto(html.resolve().as_uri())
    browser_page.page.wait_for_function(READY)
    load_s = time.perf_counter() - t0
    s = _state(browser_page)
    assert s["mode"] == "static"
    assert s["pathVertices"] == len(plan["path"]) == int(s["mapVertices"])
    assert s["reportVertices"] == str(len(plan["path"]))
    assert s["view3d"] is True and browser_page.page.locator("#view3d canvas").count() == 1
    assert browser_page.page.locator("#tools").is_hidden()  # no editing without a server
    assert browser_page.page.locator("#report-summary").inner_text().count(plan["status"]) >= 1
    browser_page.page.wait_for_timeout(300)
    shot = artifacts / "viewer-static.png"
    browser_page.page.screenshot(path=str(shot))
    colours, spread = _non_blank(shot)
    assert colours > 50 and spread > 20, (colours, spread)
    assert browser_page.errors == []
    print(f"static view: ready in {load_s:.2f} s, {len(plan['path'])} path vertices")


def test_served_page_loads_and_plans(browser_page: Any, live_server: str, artifacts: Path):
    t0 = time.perf_counter()
    browser_page.page.goto(live_server)
    browser_page.page.wait_for_function(READY)
    load_s = time.perf_counter() - t0
    s = _state(browser_page)
    assert s["mode"] == "serve" and s["lastError"] is None
    assert s["status"] == "exact" and s["planCount"] == 1
    assert s["pathVertices"] == len(s["path"]) > 2
    assert browser_page.page.locator("#tools").is_visible()
    options = browser_page.page.locator("#planner option").all_inner_texts()
    assert "astar" in options
    shot = artifacts / "viewer-serve.png"
    browser_page.page.screenshot(path=str(shot))
    colours, spread = _non_blank(shot)
    assert colours > 50 and spread > 20, (colours, spread)
    assert browser_page.errors == []
    print(f"served page: ready (first plan included) in {load_s:.2f} s")


def _drag(bp: Any, selector: str, to: tuple[float, float]) -> None:
    box = bp.page.locator(selector).bounding_box()
    assert box, selector
    bp.page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    bp.page.mouse.down()
    bp.page.mouse.move(to[0], to[1], steps=12)
    bp.page.mouse.up()


def _replan(bp: Any) -> dict:
    before = _state(bp)["planCount"]
    bp.page.click("#replan")
    bp.page.wait_for_function(f"window.__skyroute.planCount > {before}")
    return _state(bp)


def test_drag_goal_and_replan_changes_path_and_report(
    browser_page: Any, live_server: str, artifacts: Path
):
    page = browser_page.page
    page.goto(live_server)
    page.wait_for_function(READY)
    before = _state(browser_page)
    target = page.evaluate("window.__skyroute.screenPoint(15, 70)")
    _drag(browser_page, ".sr-goal", tuple(target))
    moved = _state(browser_page)["scenario"]["mission"]["goal"]
    assert abs(moved[0] - 15) < 1.5 and abs(moved[1] - 70) < 1.5, moved
    t0 = time.perf_counter()
    after = _replan(browser_page)
    replan_s = time.perf_counter() - t0
    assert after["lastError"] is None and after["status"] == "exact"
    assert after["path"] != before["path"]
    assert (
        abs(after["path"][-1][0] - moved[0]) < 1e-6 and abs(after["path"][-1][1] - moved[1]) < 1e-6
    )
    assert after["reportLength"] != before["reportLength"]
    assert after["pathVertices"] == len(after["path"])
    page.screenshot(path=str(artifacts / "viewer-replanned.png"))
    assert browser_page.errors == []
    print(f"re-plan round trip: {replan_s:.2f} s")


def test_add_and_remove_obstacles_and_choose_planner(browser_page: Any, live_server: str):
    page = browser_page.page
    page.goto(live_server)
    page.wait_for_function(READY)
    base = _state(browser_page)
    n0 = len(base["scenario"]["world"]["obstacles"])
    # a circular obstacle on the path's middle vertex
    mid = base["path"][len(base["path"]) // 2]
    page.select_option("#tool", "circle")
    page.fill("#radius", "6")
    x, y = page.evaluate(f"window.__skyroute.screenPoint({mid[0]}, {mid[1]})")
    page.mouse.click(x, y)
    s = _state(browser_page)
    assert len(s["scenario"]["world"]["obstacles"]) == n0 + 1
    added = s["scenario"]["world"]["obstacles"][-1]
    assert added["kind"] == "circle" and added["radius"] == 6
    after = _replan(browser_page)
    assert after["status"] == "exact" and after["path"] != base["path"]
    # a no-fly polygon, drawn vertex by vertex
    page.select_option("#tool", "polygon")
    for px, py in ((5, 40), (20, 40), (12, 55)):
        x, y = page.evaluate(f"window.__skyroute.screenPoint({px}, {py})")
        page.mouse.click(x, y)
    page.click("#finish-polygon")
    s = _state(browser_page)
    poly = s["scenario"]["world"]["obstacles"][-1]
    assert poly["kind"] == "polygon" and len(poly["vertices"]) == 3
    # remove the circle added first
    page.select_option("#tool", "remove")
    x, y = page.evaluate(
        f"window.__skyroute.screenPoint({added['center'][0]}, {added['center'][1]})"
    )
    page.mouse.click(x, y)
    s = _state(browser_page)
    assert len(s["scenario"]["world"]["obstacles"]) == n0 + 1
    assert all(o.get("center") != added["center"] for o in s["scenario"]["world"]["obstacles"])
    # planner choice travels with the request
    planners = page.locator("#planner option").all_inner_texts()
    page.select_option("#planner", planners[-1])
    after = _replan(browser_page)
    assert after["lastError"] is None, after["lastError"]
    assert page.evaluate("window.__skyroute.plan.planner") == planners[-1]
    assert browser_page.errors == []


def test_bad_scenario_shows_the_servers_message(browser_page: Any, live_server: str):
    page = browser_page.page
    page.goto(live_server)
    page.wait_for_function(READY)
    # the goal dragged onto an obstacle: the server answers 400, the page says why
    target = page.evaluate("window.__skyroute.screenPoint(35, 40)")
    _drag(browser_page, ".sr-goal", tuple(target))
    s = _replan(browser_page)
    assert s["lastError"] and "goal" in s["lastError"]
    assert "goal" in page.locator("#message").inner_text()
    # a 400 is logged by chromium as a failed resource load; nothing else may be
    assert [e for e in browser_page.errors if "400" not in e] == []


pytestmark = pytest.mark.filterwarnings("ignore::ResourceWarning")


def test_3d_plan_static_view(browser_page: Any, tmp_path: Path, artifacts: Path):
    import skyroute
    from skyroute.viewer import write_view

    scn = skyroute.load_scenario(skyroute.scenario_path("paper-3d"))
    plan = skyroute.plan(scn, deadline_s=5.0).to_dict()
    assert plan["path"], plan["status"]
    html = write_view(plan, tmp_path / "view3d.html", tiles=None)
    browser_page.page.goto(html.resolve().as_uri())
    browser_page.page.wait_for_function(READY)
    s = _state(browser_page)
    assert s["pathVertices"] == len(plan["path"])
    assert s["view3d"] is True
    browser_page.page.wait_for_timeout(300)
    shot = artifacts / "viewer-3d.png"
    browser_page.page.locator("#view3d").screenshot(path=str(shot))
    colours, spread = _non_blank(shot)
    assert colours > 20 and spread > 10, (colours, spread)  # the 3D canvas drew something
    assert browser_page.errors == []


def test_tiles_from_a_configured_url(browser_page: Any, tmp_path: Path):
    """A geo plan over tiles from a tile server on 127.0.0.1 (the URL is configurable)."""
    import io
    import threading
    from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

    from PIL import Image

    from skyroute.viewer import write_view

    buf = io.BytesIO()
    Image.new("RGB", (256, 256), (200, 230, 200)).save(buf, "PNG")
    tile = buf.getvalue()
    hits: list[str] = []

    class Tiles(BaseHTTPRequestHandler):
        def do_GET(self) -> None:  # noqa: N802
            hits.append(self.path)
            self.send_response(200)
            self.send_header("Content-Type", "image/png")
            self.send_header("Content-Length", str(len(tile)))
            self.send_header("Access-Control-Allow-Origin", "*")
            self.end_headers()
            self.wfile.write(tile)

        def log_message(self, *args: Any) -> None:
            pass

    srv = ThreadingHTTPServer(("127.0.0.1", 0), Tiles)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    try:
        plan = _plan_dict()  # the demo scenario has a geo origin
        url = f"http://127.0.0.1:{srv.server_address[1]}/tiles/{{z}}/{{x}}/{{y}}.png"
        html = write_view(plan, tmp_path / "tiles.html", tiles=url)
        browser_page.page.goto(html.resolve().as_uri())
        browser_page.page.wait_for_function(READY)
        browser_page.page.wait_for_function(
            "document.querySelectorAll('.leaflet-tile-loaded').length > 0"
        )
        assert hits and all(h.startswith("/tiles/") for h in hits)
        z = int(hits[0].split("/")[2])
        assert 15 <= z <= 22  # a 100 m world: street-level zoom around the origin
        s = _state(browser_page)
        assert s["pathVertices"] == len(plan["path"])
        assert browser_page.errors == []
    finally:
        srv.shutdown()
        srv.server_close()


def test_plan_without_scenario(browser_page: Any, tmp_path: Path):
    """A plan on a bare grid has no scenario: the map frames the path alone."""
    from skyroute.viewer import write_view

    plan = {
        "status": "exact",
        "planner": "astar",
        "path": [[2, 3], [10, 3], [14, 9]],
        "source": ["astar"] * 3,
        "length": 15.2,
    }
    html = write_view(plan, tmp_path / "bare.html", tiles=None)
    browser_page.page.goto(html.resolve().as_uri())
    browser_page.page.wait_for_function(READY)
    assert _state(browser_page)["pathVertices"] == 3
    assert browser_page.errors == []


def test_viewer_footprint_is_pythons(browser_page: Any, tmp_path: Path):
    """The viewer draws every shape's ground footprint with its own TypeScript copy (it
    edits shapes live); it must be the ring ``skyroute.footprint.ring`` gives, kind by
    kind, orientation included."""
    from skyroute.footprint import ring
    from skyroute.viewer import write_view

    shapes = [
        {"kind": "circle", "center": [3, 4], "radius": 2.5},
        {"kind": "sphere", "center": [1, -2, 5], "radius": 1},
        {"kind": "hemisphere", "center": [0, 0, 0], "radius": 4},
        {"kind": "cylinder", "center": [7, 8, 0], "radius": 0.5, "height": 9},
        {"kind": "radar", "center": [10, 10, 2], "radius": 30, "intensity": 1},
        {"kind": "sam", "center": [-5, 5, 0], "radius": 12},
        {"kind": "box", "min": [0, 1, 2], "max": [3, 5, 8]},
        {"kind": "polygon", "vertices": [[0, 0], [4, 0], [4, 3], [2, 5], [0, 3]], "height": 10},
        {"kind": "polygon", "vertices": [[0, 3], [2, 5], [4, 3], [4, 0], [0, 0]], "height": 10},
        {
            "kind": "slab",
            "vertices": [[0, 0], [0, 9], [9, 9], [9, 0]],
            "holes": [[[3, 3], [6, 3], [6, 6]]],
            "floor": 10,
            "ceiling": 50,
        },
        {"kind": "weird", "center": [0, 0], "radius": 1},
    ]
    html = write_view(_plan_dict(), tmp_path / "view.html", tiles=None)
    browser_page.page.goto(html.resolve().as_uri())
    browser_page.page.wait_for_function(READY)
    got = browser_page.page.evaluate(
        "(shapes) => shapes.map((s) => window.__skyroute.footprint(s))", shapes
    )
    for shape, ts in zip(shapes, got, strict=True):
        py = ring(shape, segments=64)
        if py is None:
            assert ts is None, shape
            continue
        assert ts is not None and len(ts) == len(py), shape
        err = max(
            abs(a - b) for p, q in zip(py, ts, strict=True) for a, b in zip(p, q, strict=True)
        )
        assert err < 1e-9, (shape["kind"], err)
    assert browser_page.errors == []
