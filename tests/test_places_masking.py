"""Radar masking by the terrain (issue #10, section 3): over a ridge, a masked radar's
exposure counts only where its antenna sees the UAV. Checked against an independent
brute-force line of sight (rays sampled every 0.5 m over the bilinear ground, in numpy):
the masked route has less true exposure than the unmasked one and passes behind the
ridge, hidden from the radar."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

import skyroute

RES = 10.0
N = 41  # 400 m x 400 m
RADAR = np.array([185.0, 200.0, 0.0])
RADIUS = 260.0
MAST = 10.0


def ridge() -> npt.NDArray[np.float64]:
    """A ridge 70 m high along y at x = 120 (from y = 60 to 340, tapered), west of the
    radar: ``heights[ix, iy]``."""
    x = np.arange(N) * RES
    gx, gy = np.meshgrid(x, x, indexing="ij")
    along = np.clip(np.minimum(gy - 60, 340 - gy) / 40, 0, 1)
    return np.round(70.0 * np.exp(-(((gx - 120) / 18) ** 2)) * along, 3)


def scenario(masking: bool, planner: str = "astar") -> skyroute.Scenario:
    threat: dict[str, Any] = {
        "kind": "radar",
        "center": RADAR[:2].tolist(),
        "radius": RADIUS,
        "intensity": 1.0,
    }
    if masking:
        threat.update(masking=True, mast_height=MAST)
    return skyroute.Scenario.from_dict(
        {
            "name": "ridge",
            "world": {
                "bounds": [[0, 400], [0, 400], [0, 120]],
                "resolution": RES,
                "terrain": {"heights": ridge().tolist(), "resolution": RES},
                "threats": [threat],
            },
            "mission": {"start": [200, 10, 15], "goal": [200, 390, 15]},
            "constraints": {"h_min": 5.0, "h_max": 110.0},
            "cost": {"w_threat": 0.8, "w_fuel": 0.2},
            "planner": {"name": planner},
        }
    )


def ground(h: npt.NDArray[np.float64], x: Any, y: Any) -> npt.NDArray[np.float64]:
    """Bilinear heights at the points (the core's clamped interpolation)."""
    fx = np.clip(np.asarray(x) / RES, 0, N - 1)
    fy = np.clip(np.asarray(y) / RES, 0, N - 1)
    ix = np.minimum(np.floor(fx).astype(int), N - 2)
    iy = np.minimum(np.floor(fy).astype(int), N - 2)
    tx, ty = fx - ix, fy - iy
    return np.asarray(
        (1 - tx) * (1 - ty) * h[ix, iy]
        + tx * (1 - ty) * h[ix + 1, iy]
        + (1 - tx) * ty * h[ix, iy + 1]
        + tx * ty * h[ix + 1, iy + 1]
    )


def seen(h: npt.NDArray[np.float64], pts: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
    """Brute force: the ray from the antenna to each point, sampled every 0.5 m, stays
    above the ground."""
    eye = np.array([RADAR[0], RADAR[1], ground(h, RADAR[0], RADAR[1]) + MAST])
    out = np.empty(len(pts), dtype=bool)
    for i, p in enumerate(pts):
        n = max(2, int(np.ceil(np.linalg.norm(p - eye) / 0.5)) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        q = eye + t * (p - eye)
        out[i] = bool(np.all(q[:, 2] >= ground(h, q[:, 0], q[:, 1]) - 1e-9))
    return out


def true_exposure(path: npt.NDArray[np.float64], step: float = 1.0) -> tuple[float, Any]:
    """The masked exposure of a path, by brute force: the radar density (mission.md)
    where the antenna sees the point, integrated at ``step`` metres; and the samples."""
    h = ridge()
    pts, ds = [], []
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        t = (np.arange(n) + 0.5) / n
        pts.append(a + t[:, None] * (b - a))
        ds.append(np.full(n, np.linalg.norm(b - a) / n))
    p, w = np.vstack(pts), np.concatenate(ds)
    d = np.linalg.norm(p - RADAR, axis=1)
    dens = np.where(d <= RADIUS, 1.0 / (1.0 + (d / (RADIUS / 2)) ** 4), 0.0)
    vis = seen(h, p)
    return float(np.sum(dens * vis * w)), (p, vis)


@pytest.fixture(scope="module")
def plans() -> dict[bool, skyroute.Plan]:
    return {m: skyroute.plan(scenario(m)) for m in (False, True)}


def test_masked_route_has_less_true_exposure_and_hides_behind_the_ridge(
    plans: dict[bool, skyroute.Plan],
) -> None:
    plain, masked = plans[False], plans[True]
    assert plain.status == "exact" and masked.status == "exact"
    e_plain, _ = true_exposure(np.asarray(plain.path))
    e_masked, (pts, vis) = true_exposure(np.asarray(masked.path))
    # The unmasked planner flies away from the radar, to the east, in its line of sight;
    # the masked one flies behind the ridge, west of its crest, hidden.
    assert e_masked < 0.5 * e_plain, (e_masked, e_plain)
    behind = (pts[:, 0] < 105) & (pts[:, 1] > 120) & (pts[:, 1] < 280)
    assert behind.sum() > 100 and not vis[behind].any()
    assert np.asarray(plain.path)[:, 0].min() > 150  # the unmasked route stays east


def test_the_reported_exposure_is_the_masked_one(plans: dict[bool, skyroute.Plan]) -> None:
    # The core samples the line integral at half a cell (mission.md); the brute force at
    # 1 m: they agree to within the sampling. The unmasked route east of the radar is in
    # its sight all along, so its report and its true exposure agree too.
    for plan in plans.values():
        e, _ = true_exposure(np.asarray(plan.path))
        assert plan.cost["threat"] == pytest.approx(e, rel=0.05, abs=0.5)


def test_masked_theta_star_also_hides() -> None:
    plan = skyroute.plan(scenario(True, "theta_star"))
    assert plan.status == "exact"
    e, (pts, vis) = true_exposure(np.asarray(plan.path))
    assert plan.cost["threat"] == pytest.approx(e, rel=0.05, abs=0.5)
    assert np.asarray(plan.path)[:, 0].min() < 105


def test_masking_round_trips_and_is_checked() -> None:
    s = scenario(True)
    [t] = s.threats
    assert t["masking"] is True and t["mast_height"] == MAST
    assert skyroute.Scenario.from_dict(s.to_dict()).threats == s.threats
    with pytest.raises(skyroute.InvalidValueError, match=r"world\.threats\[0\]\.mast_height"):
        skyroute.loads_scenario(
            """
            [world]
            bounds = [[0, 10], [0, 10], [0, 10]]
            [[world.threats]]
            kind = "radar"
            center = [5, 5]
            radius = 3
            mast_height = 4
            [mission]
            start = [1, 1, 1]
            goal = [9, 9, 1]
            """
        )


def test_viewshed_plot_shades_what_the_radar_cannot_see(plans: dict[bool, skyroute.Plan]) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from skyroute.places.report import TerrainReport
    from skyroute.places.viewshed import plot_viewshed, viewshed

    h = ridge()
    t = TerrainReport(["ridge"], RES, h.shape, 0, float(h.min()), float(h.max()), h, (0.0, 0.0))
    eye = [RADAR[0], RADAR[1], MAST]
    xs, ys, seen = viewshed(t, eye, 10.0)
    # Behind the ridge (west of its crest, along its length) hidden; east of it seen.
    assert not seen[(xs < 100)[:, None] & ((ys > 120) & (ys < 280))[None, :]].any()
    assert seen[(xs > 150)[:, None] & np.ones_like(ys, dtype=bool)[None, :]].all()
    fig = plot_viewshed(scenario(True), plans[True], terrain=t)
    assert fig.axes and len(fig.axes[0].collections) >= 3
