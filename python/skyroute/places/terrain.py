"""``[world.terrain] file = "dem.tif"`` (or ``files = [...]``, tiles mosaicked in order):
rasters in any CRS GDAL reads, sampled bilinearly at the nodes of the world's height grid
(``origin + (ix, iy) * resolution`` over the world's x-y bounds, in the local ENU frame of
``[geo] origin``) and handed to the core as inline ``heights``.

Each node is converted to longitude / latitude (pymap3d, exact ENU) and then to each
raster's CRS (pyproj), all nodes in one vectorised call; the height is the bilinear
interpolation of the four raster cells around it (cell centres; within the outer half
cell the edge value holds), and its local ``z`` is the exact ENU up-coordinate of the
ground point (the DEM's height is taken in the datum of the origin's altitude). The
first tile that covers a node gives its height.

- A node that needs a nodata cell is a :class:`skyroute.GeoDataError` naming the file and
  the cell (row, column, and where it is); ``nodata = "fill"`` fills the nodata cells from
  their neighbours first (GDAL's inverse-distance fill) and the report counts them.
- A node outside every raster: an error naming the world's and the rasters' extents.
- A raster without a CRS: an error naming the file.
- ``resolution`` defaults to ``world.resolution``.

>>> import numpy as np, rasterio, tempfile, pathlib
>>> from rasterio.transform import from_origin
>>> tif = pathlib.Path(tempfile.mkdtemp()) / "flat.tif"
>>> with rasterio.open(tif, "w", driver="GTiff", width=20, height=20, count=1,
...                    dtype="float32", crs="EPSG:4326",
...                    transform=from_origin(7.999, 47.001, 1e-4, 1e-4)) as ds:
...     ds.write(np.full((20, 20), 425.0, np.float32), 1)
>>> z, filled = sample_rasters([(tif, "flat.tif")], "world.terrain.file",
...                            np.array([0.0, 10.0]), np.array([0.0]), (47.0, 8.0, 400.0), False)
>>> z.round(3).tolist(), filled
([[25.0], [25.0]], 0)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from skyroute.errors import InvalidValueError
from skyroute.geo import Origin
from skyroute.places.common import (
    check_keys,
    data_error,
    extent_text,
    file_of,
    gis,
    lonlat_of_enu,
    origin_required,
    world_rect,
)
from skyroute.places.report import PlacesReport, TerrainReport

__all__ = ["MAX_NODES", "resolve_terrain", "sample_rasters"]

#: The largest height grid the loader builds (it travels to the core inline).
MAX_NODES = 16_000_000

_KEYS = {"file", "files", "resolution", "nodata"}


def _grid(
    raw: dict[str, Any], res: float
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    x0, y0, x1, y1 = world_rect(raw)
    # The core's node count: floor(extent / res + 1e-9) + 1 along each axis (a
    # resolution so small that the count overflows a float is over the limit too).
    fx, fy = (x1 - x0) / res + 1e-9, (y1 - y0) / res + 1e-9
    big = not (np.isfinite(fx) and np.isfinite(fy)) or fx * fy > MAX_NODES
    nx = int(np.floor(fx)) + 1 if not big else 0
    ny = int(np.floor(fy)) + 1 if not big else 0
    if big or nx * ny > MAX_NODES:
        raise InvalidValueError(
            f"world.terrain.resolution = {res}: {fx + 1:.4g} x {fy + 1:.4g} height nodes, "
            f"over the loader's {MAX_NODES}; use a coarser resolution",
            field="world.terrain.resolution",
            value=str(res),
        )
    return x0 + res * np.arange(nx, dtype=np.float64), y0 + res * np.arange(ny, dtype=np.float64)


def _read(
    path: Path, name: str, field: str, fill: bool
) -> tuple[Any, Any, npt.NDArray[np.float64], npt.NDArray[np.bool_], int]:
    """(crs, transform, heights, valid mask, cells filled) of band 1 of a raster."""
    rasterio = gis("rasterio", "terrain rasters")
    try:
        with rasterio.open(path) as ds:
            if ds.crs is None:
                raise data_error(
                    "the raster has no CRS (georeference it, e.g. gdal_edit.py -a_srs)", field, name
                )
            band = ds.read(1, masked=True)
            crs, transform = ds.crs, ds.transform
    except rasterio.errors.RasterioIOError as e:
        raise data_error(f"cannot be read as a raster: {e}", field, name) from None
    data = np.asarray(band.astype(np.float64).filled(np.nan), dtype=np.float64)
    valid = ~np.ma.getmaskarray(band) & np.isfinite(data)
    filled = 0
    if fill and not valid.all():
        if not valid.any():
            raise data_error("every cell is nodata: nothing to fill from", field, name)
        from rasterio.fill import fillnodata

        missing = int((~valid).sum())
        out = fillnodata(
            np.where(valid, data, 0.0),
            mask=valid.astype(np.uint8),
            max_search_distance=float(max(data.shape)) * 2,
            smoothing_iterations=0,
        )
        data = np.asarray(out, dtype=np.float64)
        still = ~valid & ~np.isfinite(data)
        valid = np.isfinite(data)
        filled = missing - int(still.sum())
    return crs, transform, data, valid, filled


def sample_rasters(
    paths: list[tuple[Path, str]],
    field: str,
    xs: npt.NDArray[np.float64],
    ys: npt.NDArray[np.float64],
    origin: Origin,
    fill: bool,
) -> tuple[npt.NDArray[np.float64], int]:
    """Local ground heights ``z[ix, iy]`` at the nodes ``xs x ys`` and the count of cells
    filled; raises :class:`skyroute.GeoDataError` as the module docstring says."""
    pyproj = gis("pyproj", "terrain rasters")
    import pymap3d

    X, Y = np.meshgrid(xs, ys, indexing="ij")
    lon, lat = lonlat_of_enu(X, Y, origin)
    elev = np.full(X.shape, np.nan)
    done = np.zeros(X.shape, dtype=bool)
    extents = []
    filled = 0
    for path, name in paths:
        crs, tr, data, valid, n_filled = _read(path, name, field, fill)
        filled += n_filled
        h, w = data.shape
        to_crs = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True)
        e, n = to_crs.transform(lon[~done], lat[~done])
        col, row = ~tr @ (np.asarray(e), np.asarray(n))
        col, row = np.asarray(col), np.asarray(row)
        inside = (col >= 0) & (col <= w) & (row >= 0) & (row <= h)
        # The raster's extent in lon/lat, for the coverage message.
        corners = np.array([tr @ (c, r) for c, r in ((0, 0), (w, 0), (0, h), (w, h))])
        clon, clat = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True).transform(
            corners[:, 0], corners[:, 1]
        )
        extents.append(f"{name}: {extent_text(clon, clat)}")
        if not inside.any():
            continue
        # Bilinear between cell centres (continuous pixel coordinate minus a half).
        c = np.clip(col[inside] - 0.5, 0, w - 1)
        r = np.clip(row[inside] - 0.5, 0, h - 1)
        c0 = np.minimum(np.floor(c).astype(np.int64), max(w - 2, 0))
        r0 = np.minimum(np.floor(r).astype(np.int64), max(h - 2, 0))
        c1, r1 = np.minimum(c0 + 1, w - 1), np.minimum(r0 + 1, h - 1)
        tc, tr_ = c - c0, r - r0
        stencil = [
            (r0, c0, (1 - tc) * (1 - tr_)),
            (r0, c1, tc * (1 - tr_)),
            (r1, c0, (1 - tc) * tr_),
            (r1, c1, tc * tr_),
        ]
        val = np.zeros(len(c))
        bad = np.zeros(len(c), dtype=bool)
        for rr, cc, wt in stencil:
            ok = valid[rr, cc]
            bad |= ~ok & (wt > 0)
            val += np.where(ok, data[rr, cc], 0.0) * wt
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            for rr, cc, wt in stencil:
                if not valid[rr[k], cc[k]] and wt[k] > 0:
                    cx, cy = tr @ (float(cc[k]) + 0.5, float(rr[k]) + 0.5)
                    clo, cla = pyproj.Transformer.from_crs(
                        crs, "EPSG:4326", always_xy=True
                    ).transform(cx, cy)
                    raise data_error(
                        f"nodata at cell row {int(rr[k])}, column {int(cc[k])} (lon {clo:.6f}, "
                        f"lat {cla:.6f}), which the world's terrain needs; {int(bad.sum())} "
                        'nodes need nodata cells (nodata = "fill" fills them from their '
                        "neighbours)",
                        field,
                        name,
                    )
        idx = np.flatnonzero(~done.ravel())[inside]
        elev.ravel()[idx] = val
        done.ravel()[idx] = True
        if done.all():
            break
    if not done.all():
        world = extent_text(lon, lat)
        raise data_error(
            f"the terrain does not cover the world bounds (x {xs[0]:g}..{xs[-1]:g}, "
            f"y {ys[0]:g}..{ys[-1]:g}: {world}); the raster covers {'; '.join(extents)}",
            field,
            paths[0][1] if len(paths) == 1 else ", ".join(n for _, n in paths),
        )
    _, _, up = pymap3d.geodetic2enu(lat, lon, elev, *origin)
    return np.asarray(up, dtype=np.float64), filled


def resolve_terrain(
    raw: dict[str, Any], base_dir: Path | None, report: PlacesReport
) -> TerrainReport:
    """Replaces ``raw["world"]["terrain"]`` with inline heights (see the module docstring)."""
    t = raw["world"]["terrain"]
    check_keys(t, _KEYS, "world.terrain")
    if ("file" in t) == ("files" in t):
        raise InvalidValueError(
            "world.terrain: give file or files (the raster tiles), not both",
            field="world.terrain.files",
            value="file/files",
        )
    if "file" in t:
        field, names = "world.terrain.file", [t["file"]]
    else:
        field, names = "world.terrain.files", t["files"]
        if not isinstance(names, list) or not names:
            raise InvalidValueError(
                f"world.terrain.files = {names!r}: must be a non-empty list of files",
                field=field,
                value=repr(names),
            )
    nodata = t.get("nodata", "error")
    if nodata not in ("error", "fill"):
        raise InvalidValueError(
            f'world.terrain.nodata = {nodata!r}: must be "error" or "fill"',
            field="world.terrain.nodata",
            value=repr(nodata),
        )
    res = t.get("resolution", raw["world"].get("resolution", 1.0))
    if isinstance(res, bool) or not isinstance(res, (int, float)) or not res > 0:
        raise InvalidValueError(
            f"world.terrain.resolution = {res!r}: must be a number > 0",
            field="world.terrain.resolution",
            value=repr(res),
        )
    res = float(res)
    paths = [
        (file_of(n, f"{field}[{i}]" if "files" in t else field, base_dir), n)
        for i, n in enumerate(names)
    ]
    origin = origin_required(raw, field)
    xs, ys = _grid(raw, res)
    z, filled = sample_rasters(paths, field, xs, ys, origin, nodata == "fill")
    z = np.round(z, 3)  # millimetres: what the core and the report both hold
    raw["world"]["terrain"] = {"resolution": res, "heights": z.tolist()}
    tr = TerrainReport(
        files=[str(n) for n in names],
        resolution=res,
        nodes=(len(xs), len(ys)),
        filled_cells=filled,
        min_m=float(z.min()),
        max_m=float(z.max()),
        heights=z,
        origin=(float(xs[0]), float(ys[0])),
    )
    report.terrain = tr
    return tr
