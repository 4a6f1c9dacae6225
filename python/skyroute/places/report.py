"""What the places loader resolved, for the plan's report: :class:`PlacesReport`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["ImportReport", "PlacesReport", "TerrainReport", "lines_of", "plan_places"]


@dataclass
class TerrainReport:
    """The terrain raster(s) sampled into the world's height grid."""

    files: list[str]
    resolution: float
    nodes: tuple[int, int]
    filled_cells: int
    min_m: float
    max_m: float
    #: The sampled grid, ``heights[ix, iy]`` at ``origin + (ix, iy) * resolution``
    #: (not in :meth:`to_dict`: the core has its own copy).
    heights: npt.NDArray[np.float64] = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    origin: tuple[float, float] = (0.0, 0.0)

    def height_at(self, xy: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Bilinear heights at ``(N, 2)`` points, clamped to the grid as the core does.

        >>> t = TerrainReport(["a"], 10.0, (2, 2), 0, 0.0, 10.0,
        ...                   np.array([[0.0, 0.0], [10.0, 10.0]]))
        >>> t.height_at([[5.0, 5.0]]).tolist()
        [5.0]
        """
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        nx, ny = self.heights.shape
        fx = np.clip((p[:, 0] - self.origin[0]) / self.resolution, 0, nx - 1)
        fy = np.clip((p[:, 1] - self.origin[1]) / self.resolution, 0, ny - 1)
        ix = np.minimum(np.floor(fx).astype(np.int64), nx - 2)
        iy = np.minimum(np.floor(fy).astype(np.int64), ny - 2)
        tx, ty = fx - ix, fy - iy
        h = self.heights
        return np.asarray(
            (1 - tx) * (1 - ty) * h[ix, iy]
            + tx * (1 - ty) * h[ix + 1, iy]
            + (1 - tx) * ty * h[ix, iy + 1]
            + tx * ty * h[ix + 1, iy + 1]
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "files": list(self.files),
            "resolution": self.resolution,
            "nodes": list(self.nodes),
            "filled_cells": self.filled_cells,
            "min_m": self.min_m,
            "max_m": self.max_m,
        }


@dataclass
class ImportReport:
    """One ``[[world.import]]``: what was read and how the heights were found."""

    file: str
    kind: str
    features: int = 0
    polygons: int = 0
    heights: dict[str, int] = field(
        default_factory=lambda: {"height": 0, "levels": 0, "default": 0}
    )
    bad_heights: int = 0
    repaired: int = 0
    holes_split: int = 0
    outside: int = 0
    #: Features ``select`` left out, and airspaces whose floor is above the world.
    unselected: int = 0
    above: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "kind": self.kind,
            "features": self.features,
            "polygons": self.polygons,
            "heights": dict(self.heights),
            "bad_heights": self.bad_heights,
            "repaired": self.repaired,
            "holes_split": self.holes_split,
            "outside": self.outside,
            "unselected": self.unselected,
            "above": self.above,
        }


@dataclass
class PlacesReport:
    """Everything :func:`skyroute.places.resolve_places` resolved."""

    terrain: TerrainReport | None = None
    imports: list[ImportReport] = field(default_factory=list)
    #: The index in ``world.obstacles`` of the first imported polygon, and per imported
    #: polygon the file and feature it came from (to name it in an error).
    first_imported: int = 0
    sources: list[str] = field(default_factory=list, repr=False)

    def to_dict(self) -> dict[str, Any]:
        return {
            "terrain": self.terrain.to_dict() if self.terrain else None,
            "imports": [i.to_dict() for i in self.imports],
        }

    def lines(self) -> list[str]:
        """The report's text lines (``skyroute.report`` prints them).

        >>> PlacesReport(imports=[ImportReport("z.geojson", "no_fly", 3, 3)]).lines()[0]
        'import z.geojson (no_fly): 3 features -> 3 polygons'
        """
        return lines_of(self.to_dict())


def lines_of(d: dict[str, Any]) -> list[str]:
    """Text lines of a :meth:`PlacesReport.to_dict` (as a plan dict carries it)."""
    out = []
    t = d.get("terrain")
    if t:
        out.append(
            f"terrain {', '.join(t['files'])}: {t['nodes'][0]} x {t['nodes'][1]} nodes at "
            f"{t['resolution']:g} m, heights {t['min_m']:.1f}..{t['max_m']:.1f} m, "
            f"{t['filled_cells']} nodata cells filled"
        )
        if "agl_min_m" in t:
            out.append(
                f"height above the terrain along the path (vertices): "
                f"{t['agl_min_m']:.2f}..{t['agl_max_m']:.2f} m"
            )
    for i in d.get("imports") or []:
        line = (
            f"import {i['file']} ({i['kind']}): {i['features']} features -> "
            f"{i['polygons']} {'slabs' if i['kind'] == 'airspace' else 'polygons'}"
        )
        if i["kind"] == "buildings":
            h = i["heights"]
            line += (
                f"; heights from height {h['height']}, levels {h['levels']}, "
                f"default {h['default']} ({i['bad_heights']} bad tags fell back)"
            )
        extra = [
            f"{i[k]} {name}"
            for k, name in (
                ("repaired", "repaired"),
                ("holes_split", "split at holes"),
                ("outside", "outside the bounds"),
                ("unselected", "not selected"),
                ("above", "above the world"),
            )
            if i.get(k)
        ]
        out.append(line + (f"; {', '.join(extra)}" if extra else ""))
    return out


def plan_places(report: PlacesReport, path: Any, dim: int) -> dict[str, Any]:
    """The report's dict for a plan's ``scenario["places"]``, with the lowest and highest
    height above the terrain the path's vertices reach (``agl_min_m``, ``agl_max_m``)."""
    d = report.to_dict()
    t = report.terrain
    p = np.asarray(path, dtype=np.float64)
    if t is not None and dim == 3 and p.ndim == 2 and len(p):
        agl = p[:, 2] - t.height_at(p[:, :2])
        d["terrain"]["agl_min_m"] = float(agl.min())
        d["terrain"]["agl_max_m"] = float(agl.max())
    return d
