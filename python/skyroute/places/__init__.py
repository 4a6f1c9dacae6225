"""Real places: terrain rasters and building / no-fly vector files resolved into the
scenario the core reads (issue #10, sections 1 and 2).

The core never reads a GIS file. A scenario that names one (``[world.terrain] file =
"dem.tif"`` or ``files = [...]``, ``[[world.import]]``) is resolved here, by the Python
loader, before the core parses it: the terrain becomes the inline height grid
``[world.terrain] heights`` over the world bounds, and every imported polygon becomes an
ordinary ``kind = "polygon"`` obstacle, in the local ENU frame of ``[geo] origin``. What
was resolved (files, cells filled, heights by rule, polygons repaired) is the
:class:`PlacesReport` that :func:`skyroute.load_scenario` attaches to the scenario as
``scenario.places`` and that a plan's report shows.

Needs the ``gis`` extra (rasterio, osmium, pyogrio, pyproj, shapely); a missing one is a
one-line :class:`skyroute.MissingExtraError`. See ``docs/places.md``.

>>> needs_places({"world": {"terrain": {"file": "dem.npy", "resolution": 1}}})
False
>>> needs_places({"world": {"terrain": {"file": "dem.tif"}}})
True
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from skyroute.places.report import PlacesReport

__all__ = ["PlacesReport", "needs_places", "resolve_places"]


def _is_raster_terrain(terrain: Any) -> bool:
    if not isinstance(terrain, dict):
        return False
    if "files" in terrain or "nodata" in terrain:
        return True
    f = terrain.get("file")
    return isinstance(f, str) and not f.lower().endswith(".npy")


def needs_places(raw: Any) -> bool:
    """True when the raw scenario document names a terrain raster, a vector import or an
    AGL key that only this module resolves."""
    if not isinstance(raw, dict):
        return False
    world = raw.get("world")
    cons = raw.get("constraints")
    if isinstance(cons, dict) and "h_min_agl" in cons:
        return True
    if not isinstance(world, dict):
        return False
    obstacles = world.get("obstacles")
    if isinstance(obstacles, list) and any(
        isinstance(o, dict) and ({"floor_ref", "ceiling_ref"} & o.keys()) for o in obstacles
    ):
        return True
    return "import" in world or _is_raster_terrain(world.get("terrain"))


def resolve_places(
    raw: dict[str, Any], base_dir: Path | None
) -> tuple[dict[str, Any], PlacesReport]:
    """A copy of ``raw`` with its terrain raster sampled into inline heights, its imports
    appended to ``world.obstacles`` as polygons, and ``constraints.h_min_agl`` written as
    the core's ``h_min`` (which is measured above the terrain); and the report of it.

    Nothing is half-loaded: any problem raises before the copy is returned."""
    from skyroute.places.agl import resolve_agl
    from skyroute.places.airspace import resolve_inline_slabs
    from skyroute.places.terrain import resolve_terrain
    from skyroute.places.vector import resolve_imports

    out = copy.deepcopy(raw)
    report = PlacesReport()
    resolve_agl(out)
    world = out.get("world")
    if not isinstance(world, dict):
        return out, report
    terrain = None
    if _is_raster_terrain(world.get("terrain")):
        terrain = resolve_terrain(out, base_dir, report)
    resolve_inline_slabs(out, terrain)
    if "import" in world:
        resolve_imports(out, base_dir, report, terrain)
    return out, report
