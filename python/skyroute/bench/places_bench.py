"""Loading a large real-place world (issue #10's speed note): a generated GeoJSON of
``--buildings`` building footprints (rotated rectangles with height tags, in EPSG:4326)
over a ``--size-m`` square, optionally with a DEM (``--dem-m`` cells) under it, loaded by
:func:`skyroute.loads_scenario` (so through the GIS readers, the ENU conversion, the
height rules and the core's own validation of every polygon). Prints the times.

    python -m skyroute.bench.places_bench --buildings 50000 --size-m 10000 --dem-m 30

It also times ``--queries`` clearance queries (one array call of
``Scenario.clearance_at``, through the world's spatial index of shapes: the first call
builds it and is timed with it, a second call with new points reuses it),
``--scan-queries`` of them one by one through the scan of every
shape (``World::clearance``, the scalar ``clearance_at``: the peer of the same run, so the
ratio holds whatever the machine's load), and one ``--planner`` plan corner to corner over
that world. ``--json`` prints the numbers as JSON too.

Needs the ``gis`` extra. A benchmark, not a timed test.

>>> main(["--buildings", "50", "--size-m", "400", "--dem-m", "20", "--queries", "10",
...       "--scan-queries", "5", "--quiet"])
0
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

import skyroute
from skyroute.geo import enu_to_geodetic_array

ORIGIN = (47.0, 8.0, 400.0)


def write_buildings(path: Path, n: int, size_m: float, seed: int = 1) -> None:
    """``n`` rotated rectangles (6..20 m sides, 3..40 m tall) on a jittered grid."""
    rng = np.random.default_rng(seed)
    k = int(np.ceil(np.sqrt(n)))
    pitch = size_m / k
    half = min(pitch * 0.35, 10.0)
    ij = np.array([(i, j) for i in range(k) for j in range(k)][:n], dtype=np.float64)
    centres = -size_m / 2 + pitch * (ij + 0.5)
    w = rng.uniform(0.3, 1.0, (n, 2)) * half
    th = rng.uniform(0, np.pi, n)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float64)
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    local = corners[None] * w[:, None, :]
    xy = np.stack(
        [c * local[..., 0] - s * local[..., 1], s * local[..., 0] + c * local[..., 1]], -1
    )
    xy += centres[:, None, :]
    ll = enu_to_geodetic_array(xy.reshape(-1, 2), ORIGIN).reshape(n, 4, 3)
    heights = rng.uniform(3, 40, n).round(1)
    feats = []
    for b in range(n):
        ring = [[float(ll[b, q, 1]), float(ll[b, q, 0])] for q in (0, 1, 2, 3, 0)]
        feats.append(
            {
                "type": "Feature",
                "properties": {"height": float(heights[b])},
                "geometry": {"type": "Polygon", "coordinates": [ring]},
            }
        )
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}), encoding="utf-8")


def write_dem(path: Path, size_m: float, cell_m: float) -> None:
    import rasterio
    from rasterio.transform import from_origin

    span = size_m * 0.6
    lat0, lon0, _ = enu_to_geodetic_array(np.array([[-span, span]]), ORIGIN)[0]
    lat1, lon1, _ = enu_to_geodetic_array(np.array([[span, -span]]), ORIGIN)[0]
    step_lat = cell_m / 111_000.0
    step_lon = cell_m / (111_000.0 * np.cos(np.radians(ORIGIN[0])))
    w, h = int((lon1 - lon0) / step_lon) + 1, int((lat0 - lat1) / step_lat) + 1
    yy, xx = np.mgrid[0:h, 0:w]
    data = (430 + 30 * np.sin(xx / 40.0) * np.cos(yy / 55.0)).astype(
        np.float32
    )  # >= the origin's 400 m
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=w,
        height=h,
        count=1,
        dtype="float32",
        crs="EPSG:4326",
        transform=from_origin(lon0, lat0, step_lon, step_lat),
    ) as ds:
        ds.write(data, 1)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--buildings", type=int, default=50_000)
    ap.add_argument("--size-m", type=float, default=10_000.0)
    ap.add_argument("--dem-m", type=float, default=0.0, help="DEM cell (m); 0: no terrain")
    ap.add_argument("--resolution", type=float, default=30.0, help="the world's grid (m)")
    ap.add_argument("--queries", type=int, default=100_000, help="clearance queries timed")
    ap.add_argument("--scan-queries", type=int, default=300, help="queries timed through the scan")
    ap.add_argument("--planner", default="theta_star", help="the plan timed over the world")
    ap.add_argument("--json", action="store_true", help="print the numbers as JSON too")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        t = time.perf_counter()
        write_buildings(folder / "b.geojson", a.buildings, a.size_m)
        terrain = ""
        if a.dem_m > 0:
            write_dem(folder / "dem.tif", a.size_m, a.dem_m)
            terrain = '[world.terrain]\nfile = "dem.tif"\n'
        t_write = time.perf_counter() - t
        half = a.size_m / 2
        text = f"""
[geo]
origin = [{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]
[world]
bounds = [[{-half}, {half}], [{-half}, {half}], [0, 200]]
resolution = {a.resolution}
{terrain}
[[world.import]]
file = "b.geojson"
kind = "buildings"
[mission]
start = [{-half + 1}, {-half + 1}, 100]
goal = [{half - 1}, {half - 1}, 100]
[constraints]
h_max_agl = 120.0
"""
        t = time.perf_counter()
        scn = skyroute.loads_scenario(text, base_dir=folder)
        t_load = time.perf_counter() - t
    # Clearance queries: one array call (the core's bucket index, no GIL).
    rng = np.random.default_rng(2)
    pts = np.column_stack(
        [rng.uniform(-half, half, a.queries), rng.uniform(-half, half, a.queries)]
        + [rng.uniform(0.0, 200.0, a.queries)]
    )
    t = time.perf_counter()
    fast = scn.clearance_at(pts)
    t_first = (time.perf_counter() - t) / a.queries
    again = pts + rng.uniform(-1.0, 1.0, pts.shape)
    t = time.perf_counter()
    scn.clearance_at(again)
    t_query = (time.perf_counter() - t) / a.queries
    # The peer: the scan of every shape, one point at a time (the same values, to the bit).
    m = max(1, min(a.scan_queries, a.queries))
    t = time.perf_counter()
    slow = [scn.clearance_at(float(x), float(y), float(z)) for x, y, z in pts[:m]]
    t_scan = (time.perf_counter() - t) / m
    assert np.array_equal(np.asarray(slow), fast[:m]), "the index and the scan disagree"
    t = time.perf_counter()
    plan = skyroute.plan(scn, a.planner)
    t_plan = time.perf_counter() - t
    if not a.quiet:
        print(
            f"{len(scn.obstacles)} polygons over {a.size_m:g} m"
            + (f" on a {a.dem_m:g} m DEM" if a.dem_m else "")
            + f": loaded in {t_load:.2f} s (files written in {t_write:.2f} s); "
            f"{a.queries} clearance queries at {1e6 * t_query:.2f} us each "
            f"({1e6 * t_first:.2f} us in the first call, which builds the index) "
            f"(the scan of every shape: {1e6 * t_scan:.1f} us, {t_scan / t_query:.0f}x); "
            f"{a.planner} corner to corner: {plan.status}, {plan.length:.0f} m in {t_plan:.2f} s"
        )
        if a.json:
            row = {
                "polygons": len(scn.obstacles),
                "load_s": t_load,
                "query_us": 1e6 * t_query,
                "first_call_query_us": 1e6 * t_first,
                "scan_query_us": 1e6 * t_scan,
                "ratio": t_scan / t_query,
                "plan_status": plan.status,
                "plan_s": t_plan,
            }
            print(json.dumps(row, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
