"""The online session from Python: map updates and clearing, the distance field against
brute force, replans (correctness, hysteresis, the trap statuses), bad input naming the
argument, and a short ``skyroute fly`` with no collision."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import skyroute
from skyroute.cli import main
from skyroute.fly import fly
from skyroute.session import SESSION_STATUSES, Session, intrinsics_from_fov, look_along

CORRIDOR = """
[world]
bounds = [[0, 40], [0, 20], [0, 10]]
[mission]
start = [2, 10, 5]
goal = [38, 10, 5]
"""


def corridor(**params: object) -> Session:
    return Session(skyroute.loads_scenario(CORRIDOR), **params)


def wall(x: float, y0: int = 4, y1: int = 16) -> np.ndarray:
    return np.array([[x, y + 0.5, z + 0.5] for y in range(y0, y1 + 1) for z in range(10)])


def test_points_mark_cells_and_rays_clear_an_obstacle_that_moved() -> None:
    s = corridor()
    o = [2.5, 10.5, 5.5]
    s.insert_points([[10.5, 10.5, 5.5]], o, 30)
    assert s.clearance([[10.5, 10.5, 5.5]])[0] == 0.0
    assert len(s.occupied()) == 1
    # The obstacle moved away: three scans whose rays pass through its cell clear it.
    for _ in range(3):
        s.insert_points([[30.5, 10.5, 5.5]], o, 30)
    occ = s.occupied().tolist()
    assert [10.5, 10.5, 5.5] not in occ and [30.5, 10.5, 5.5] in occ
    assert s.clearance([[10.5, 10.5, 5.5]])[0] == pytest.approx(4.0)  # the cap


def test_the_distance_field_matches_brute_force_at_cell_centres() -> None:
    s = corridor(max_distance_m=6.0)
    rng = np.random.default_rng(4)
    for _ in range(5):
        o = rng.uniform([0, 0, 0], [40, 20, 10])
        s.insert_points(rng.uniform([0, 0, 0], [40, 20, 10], size=(80, 3)), o, 50)
    occ = s.occupied()
    q = np.floor(rng.uniform([0, 0, 0], [40, 20, 10], size=(400, 3))) + 0.5
    got = s.clearance(q)
    want = np.minimum(np.linalg.norm(q[:, None, :] - occ[None, :, :], axis=2).min(axis=1), 6.0)
    assert np.all(got >= want - 1e-9)
    assert np.mean(np.abs(got - want) < 1e-9) > 0.99
    assert np.max(got - want) < 0.5


def test_replan_goes_round_a_seen_wall_and_keeps_a_clear_path() -> None:
    s = corridor()
    s.insert_points(wall(20.5), [2, 10, 5], 30)
    p = s.replan([2, 10, 5])
    assert (p.status, s.status) == ("exact", "tracking")
    assert 36 < p.length < 40
    # Every leg keeps the UAV's clearance from the occupied cells.
    clear_m = s.stats()["clear_m"]
    for a, b in zip(p.path[:-1], p.path[1:], strict=True):
        t = np.linspace(0, 1, 50)[:, None]
        assert s.clearance(a + t * (b - a)).min() >= clear_m - 1e-9
    # Hysteresis: nothing new seen, the path is kept with no search.
    before = s.stats()["searches"]
    for _ in range(5):
        q = s.replan(p.path[0], velocity=[1.0, 0.0, 0.0])
        assert np.array_equal(q.path, p.path)
    assert s.stats()["searches"] == before


def test_a_goal_inside_a_seen_obstacle_gives_a_clear_status_and_holds() -> None:
    s = corridor()
    s.insert_points(wall(38.5, 0, 19), [30, 10, 5], 30)
    p = s.replan([2, 10, 5])
    assert (p.status, s.status) == ("approximate", "goal_blocked")
    end = p.path[-1]
    assert any("nearest clear point" in e.get("detail", "") for e in p.events)
    q = s.replan(end)
    assert s.status == "goal_blocked" and len(q.path) == 1


def test_an_enclosed_uav_is_unreachable_once_not_a_search_per_call() -> None:
    s = corridor()
    pts = [wall(6.5, 0, 19), wall(14.5, 0, 19)]
    pts += [
        np.array([[x + 0.5, y, z + 0.5] for x in range(6, 15) for z in range(10)])
        for y in (0.5, 19.5)
    ]
    s.insert_points(np.vstack(pts), [10.5, 10.5, 5.5], 30)
    p = s.replan([10.5, 10.5, 5.5])
    assert (p.status, s.status) == ("approximate", "unreachable")
    n = s.stats()["searches"]
    for _ in range(10):
        s.replan(p.path[-1])
    assert s.status == "unreachable" and s.stats()["searches"] == n


def test_a_start_inside_a_newly_seen_obstacle_is_a_status() -> None:
    s = corridor()
    s.insert_points(wall(10.5), [2, 10, 5], 30)
    p = s.replan([10.6, 10.0, 5.0])
    assert s.status == "start_blocked" and s.status in SESSION_STATUSES
    assert len(p.path) >= 2


def test_depth_images_fill_the_map() -> None:
    scn = skyroute.loads_scenario(CORRIDOR)
    s = Session(scn)
    fx, fy, cx, cy = intrinsics_from_fov(32, 24, 90, 60)
    pose = look_along([2, 10, 5], [1, 0, 0])
    depth = np.full((24, 32), 8.0, dtype=np.float32)  # a wall 8 m ahead, face on
    s.insert_depth(depth, pose, fx, fy, cx, cy, 15.0)
    assert s.clearance([[10.2, 10.0, 5.0]])[0] < 1.0
    assert s.stats()["scans"] == 1


def test_bad_input_is_a_typed_error_naming_the_argument() -> None:
    s = corridor()
    fx, fy, cx, cy = intrinsics_from_fov(8, 6, 90, 60)
    pose = look_along([2, 10, 5], [1, 0, 0])
    depth = np.ones((6, 8), dtype=np.float32)
    cases = [
        (
            lambda: s.insert_points([[1, 2, 3], [1, np.nan, 3]], [2, 10, 5]),
            skyroute.InvalidValueError,
            "points[1]",
        ),
        (lambda: s.insert_points(np.ones((4, 2)), [2, 10, 5]), skyroute.ShapeError, "points"),
        (
            lambda: s.insert_depth(depth.astype(np.int32), pose, fx, fy, cx, cy),
            skyroute.ShapeError,
            "depth",
        ),
        (lambda: s.insert_depth(depth.ravel(), pose, fx, fy, cx, cy), skyroute.ShapeError, "depth"),
        (
            lambda: s.insert_depth(depth, look_along([99, 10, 5], [1, 0, 0]), fx, fy, cx, cy),
            skyroute.InvalidValueError,
            "pose",
        ),
        (lambda: s.insert_depth(depth, np.eye(3), fx, fy, cx, cy), skyroute.ShapeError, "pose"),
        (
            lambda: s.insert_depth(depth, pose * 2 + np.eye(4), fx, fy, cx, cy),
            skyroute.InvalidValueError,
            "pose",
        ),
        (lambda: s.insert_depth(depth, pose, 0.0, fy, cx, cy), skyroute.InvalidValueError, "fx"),
        (lambda: s.insert_depth(depth, pose, fx, -1.0, cx, cy), skyroute.InvalidValueError, "fy"),
        (lambda: s.replan([np.nan, 1, 1]), skyroute.InvalidValueError, "position"),
        (
            lambda: Session(skyroute.loads_scenario(CORRIDOR), windowm=3),
            skyroute.ParameterError,
            None,
        ),
    ]
    for call, cls, field in cases:
        with pytest.raises(cls) as e:
            call()
        if field is not None:
            assert e.value.field == field, (field, e.value)


def test_fly_reaches_the_goal_with_no_collision_and_records_the_flight(tmp_path: Path) -> None:
    out = tmp_path / "flight.json"
    rc = main(
        [
            "fly",
            "paper-3d",
            "--size",
            "48x36",
            "--fov",
            "90x60",
            "--rate",
            "10",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert rc == 0
    plan = skyroute.Plan.from_json(out.read_text())
    assert plan.status == "exact" and plan.planner == "session"
    assert any(e["kind"] == "replan" for e in plan.events)
    assert plan.stats["min_clearance_m"] >= 0
    assert np.allclose(plan.path[-1], plan.scenario["goal"])


def test_fly_to_a_goal_inside_an_obstacle_ends_with_a_status(tmp_path: Path) -> None:
    scn = skyroute.loads_scenario(
        """
        [world]
        bounds = [[0, 40], [0, 30], [0, 15]]
        obstacles = [{ kind = "box", min = [25, 10, 0], max = [33, 20, 10] }]
        [mission]
        start = [3, 15, 5]
        goal = [37, 15, 5]
        """
    )
    f = fly(scn, size=(48, 36), goal=[29.0, 15.0, 5.0])
    assert not f.reached and f.collisions == 0
    assert f.status == "goal_blocked" and f.plan.status == "approximate"
    assert len(f.replan_s) < 400  # it held still and stopped: no endless replanning
    from skyroute.animate import animate_plan

    assert animate_plan(f.plan, tmp_path / "f.gif", frames=3).stat().st_size > 0


def test_fly_refuses_a_2d_world() -> None:
    with pytest.raises(skyroute.InvalidValueError) as e:
        fly(skyroute.scenario_path("paper-2d"))
    assert e.value.field == "world.dim"


def test_fly_cli_summary(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["fly", "paper-3d", "--size", "32x24", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["reached"] and s["collisions"] == 0 and s["replans"] > 0


def test_the_hybrid_mode_flies_the_field_and_escapes_the_u_by_a_star() -> None:
    """``mode="hybrid"``: the potential field flies (its vertices are APF steps), a trap
    hands over to the A* once; the U is escaped with no collision. A bad mode names it."""
    f = fly(skyroute.scenario_path("traps/u_trap_3d"), size=(48, 36), mode="hybrid")
    assert f.reached and f.collisions == 0
    assert any("trapped" in (e.get("detail") or "") for e in f.plan.events)
    assert sum(f.searched) < len(f.replan_s) / 4
    s = corridor(mode="hybrid")
    plan = s.replan([2.0, 10.0, 5.0])
    assert s.status == "tracking" and plan.status == "exact"
    assert set(plan.source) == {"apf"}
    s.insert_points(wall(20.5), [2.0, 10.0, 5.0], 30.0)
    plan = s.replan([2.0, 10.0, 5.0])
    assert s.status == "tracking" and plan.status == "exact"
    with pytest.raises(skyroute.ParameterError) as e:
        corridor(mode="sideways")
    assert "mode" in str(e.value)


def test_the_camera_sees_a_terrain_s_ground() -> None:
    """``render_depth`` renders a terrain's ground: looking straight down from 40 m over
    flat ground at 12 m every pixel reads 28 m along the optical axis; with no terrain
    the same view sees nothing."""
    rows = [[12.0] * 6 for _ in range(6)]
    text = f"""
[world]
bounds = [[0, 50], [0, 50], [0, 60]]
[world.terrain]
resolution = 10.0
heights = {rows}
[mission]
start = [5, 5, 30]
goal = [45, 45, 40]
"""
    pose = look_along([25.0, 25.0, 40.0], [0.0, 0.0, -1.0])
    depth = skyroute._core.render_depth(
        skyroute.loads_scenario(text), pose, 16, 12, 60.0, 45.0, 100.0
    )
    assert np.allclose(depth, 28.0, atol=1e-4)
    bare = text.replace("[world.terrain]\nresolution = 10.0\n", "").replace(
        f"heights = {rows}\n", ""
    )
    depth = skyroute._core.render_depth(
        skyroute.loads_scenario(bare), pose, 16, 12, 60.0, 45.0, 100.0
    )
    assert np.isinf(depth).all()
