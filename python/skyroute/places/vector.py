"""``[[world.import]]``: buildings and no-fly zones from vector files, as polygon
obstacles the core already has, and airspaces as polygon slabs
(:mod:`skyroute.places.airspace`).

.. code-block:: toml

    [[world.import]]
    file = "west-oakland.osm.bz2"   # .osm, .osm.bz2, .osm.pbf (osmium); else pyogrio:
    kind = "buildings"              # GeoJSON, GeoPackage, Shapefile, ... | "no_fly"
    # layer = "buildings"           # a GIS file's layer (default: the first)
    # crs = "EPSG:2056"             # only for a layer that has none
    # height_key = "height"         # metres ("12", "12 m"); else
    # levels_key = "building:levels" #   levels x m_per_level; else default_height
    # m_per_level = 3.0
    # default_height = 10.0
    # strict = false                # a bad height tag: an error, not the fallback
    # make_valid = false            # repair invalid polygons (shapely.make_valid)
    # select = { military = ["danger_area"] }  # only features whose tags match

Coordinates in any CRS go to longitude / latitude with pyproj and then to the local ENU
frame with pymap3d, each in one vectorised call over every vertex of the file
(``shapely.transform``). A building's polygon is extruded to ``ground + height``, where
``ground`` is the highest terrain node under its footprint's cells (so it stands on the
terrain, never below it; without a terrain the ground is z = 0). A ``no_fly`` polygon
covers the whole altitude range.

The core's polygon has no holes, so a polygon with holes (an OSM multipolygon's inner
rings, a courtyard) is split into hole-free pieces along vertical lines through each
hole: the pieces cover exactly the polygon minus its holes, and the report counts the
polygons split. Every polygon is checked (GEOS validity) before it goes to the core,
which validates it again (a self-intersection is rejected there as everywhere): an
invalid one is a :class:`skyroute.GeoDataError` naming the file and the feature, unless
``make_valid = true`` repairs it (counted). A feature wholly outside the world bounds is
left out (counted); a file with none inside is an error naming both extents.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from skyroute.errors import InvalidValueError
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
from skyroute.places.report import ImportReport, PlacesReport, TerrainReport

__all__ = ["parse_height", "read_features", "resolve_imports", "split_holes"]

_KEYS = {
    "file",
    "kind",
    "layer",
    "crs",
    "height_key",
    "levels_key",
    "m_per_level",
    "default_height",
    "strict",
    "make_valid",
    "select",
    "floor_key",
    "ceiling_key",
    "floor_ref",
    "ceiling_ref",
}
_KINDS = ("buildings", "no_fly", "airspace")
_REFS = ("amsl", "agl")
_OSM = (".osm", ".osm.bz2", ".osm.gz", ".osm.pbf", ".pbf", ".osc", ".o5m")
_NUMBER = re.compile(r"^\s*([-+]?\d+(?:\.\d*)?|[-+]?\.\d+)\s*(m|metres|meters)?\s*$", re.I)


def parse_height(text: Any) -> float | None:
    """A height or level count from a tag or a column: a number (or ``"12 m"``) that is
    finite and > 0; ``None`` when it is not one.

    >>> parse_height("12.5 m"), parse_height(7), parse_height("-3"), parse_height("tall")
    (12.5, 7.0, None, None)
    """
    if text is None or isinstance(text, bool):
        return None
    if isinstance(text, (int, float, np.integer, np.floating)):
        v = float(text)
    else:
        m = _NUMBER.match(str(text))
        if not m:
            return None
        v = float(m.group(1))
    return v if math.isfinite(v) and v > 0 else None


def _is_osm(path: Path) -> bool:
    return path.name.lower().endswith(_OSM)


def read_features(
    path: Path, name: str, field: str, spec: dict[str, Any]
) -> tuple[Any, list[dict[str, Any]], list[str], Any]:
    """``(geometries, tags, feature ids, crs)`` of the polygonal features of a file: OSM
    areas (closed ways and multipolygon relations; ``building=*`` for buildings) through
    osmium, other formats through pyogrio. Geometries are a shapely array."""
    shapely = gis("shapely", "vector imports")
    from skyroute.places.airspace import is_openair, read_openair

    if is_openair(path):
        geoms, tags, ids = read_openair(path, name, field)
        return geoms, tags, ids, "EPSG:4326"
    if _is_osm(path):
        osmium = gis("osmium", "OSM imports")
        wkb, tags, ids = [], [], []
        factory = osmium.geom.WKBFactory()
        try:
            fp = osmium.FileProcessor(str(path)).with_locations().with_areas()
            for o in fp:
                if not o.is_area():
                    continue
                if spec["kind"] == "buildings" and o.tags.get("building", "no") == "no":
                    continue
                try:
                    wkb.append(factory.create_multipolygon(o))
                except RuntimeError:  # an area osmium cannot assemble
                    continue
                tags.append(dict(o.tags))
                ids.append(f"{'way' if o.from_way() else 'relation'} {o.orig_id()}")
        except RuntimeError as e:
            raise data_error(f"cannot be read as OSM data: {e}", field, name) from None
        return shapely.from_wkb(wkb, on_invalid="ignore"), tags, ids, "EPSG:4326"
    pyogrio = gis("pyogrio", "vector imports")
    try:
        meta, fids, geom, fields = pyogrio.raw.read(path, layer=spec.get("layer"))
    except Exception as e:  # pyogrio's DataSourceError, DataLayerError, ...
        raise data_error(f"cannot be read as a vector layer: {e}", field, name) from None
    crs = spec.get("crs") or meta.get("crs")
    if not crs:
        raise data_error(
            'the layer has no CRS (add a .prj, or give crs = "EPSG:..." in the import)',
            f"{field.rsplit('.', 1)[0]}.crs",
            name,
        )
    names = list(meta.get("fields", []))
    cols = [np.asarray(c) for c in fields]
    tags = [{k: c[i] for k, c in zip(names, cols, strict=True)} for i in range(len(geom))]
    ids = [f"feature {int(f)}" for f in (fids if fids is not None else range(len(geom)))]
    return shapely.from_wkb(geom, on_invalid="ignore"), tags, ids, crs


def split_holes(poly: Any) -> list[Any]:
    """Hole-free polygons covering exactly ``poly`` minus its holes: each polygon with a
    hole is cut by the vertical line through the middle of its first hole's x-extent (a
    line that crosses the hole), until none has holes.

    >>> import shapely
    >>> ring = shapely.box(0, 0, 10, 10).difference(shapely.box(4, 4, 6, 6))
    >>> parts = split_holes(ring)
    >>> len(parts), round(sum(p.area for p in parts), 9), any(p.interiors for p in parts)
    (2, 96.0, False)
    """
    shapely = gis("shapely", "vector imports")
    out, stack = [], [poly]
    while stack:
        p = stack.pop()
        if not p.interiors:
            out.append(p)
            continue
        hx0, _, hx1, _ = p.interiors[0].bounds
        x = 0.5 * (hx0 + hx1)
        x0, y0, x1, y1 = p.bounds
        for half in (
            shapely.box(x0 - 1, y0 - 1, x, y1 + 1),
            shapely.box(x, y0 - 1, x1 + 1, y1 + 1),
        ):
            stack.extend(g for g in _polygons(p.intersection(half)) if g.area > 0)
    return out


def _polygons(g: Any) -> list[Any]:
    """The polygons of a geometry (a Polygon, MultiPolygon or GeometryCollection)."""
    t = g.geom_type
    if t == "Polygon":
        return [] if g.is_empty else [g]
    if t in ("MultiPolygon", "GeometryCollection"):
        return [q for part in g.geoms for q in _polygons(part)]
    return []


def _to_local(
    geoms: Any, crs: Any, origin: tuple[float, float, float], field: str, name: str
) -> Any:
    """Every vertex of ``geoms`` from ``crs`` to local ENU metres, in one call."""
    pyproj = gis("pyproj", "vector imports")
    shapely = gis("shapely", "vector imports")
    import pymap3d

    try:
        to_ll = pyproj.Transformer.from_crs(
            pyproj.CRS.from_user_input(crs), "EPSG:4326", always_xy=True
        )
    except pyproj.exceptions.CRSError as e:
        raise data_error(f"unknown CRS {crs!r}: {e}", field, name) from None

    def convert(xy: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        lon, lat = to_ll.transform(xy[:, 0], xy[:, 1])
        e, n, _ = pymap3d.geodetic2enu(
            np.asarray(lat), np.asarray(lon), np.full(len(xy), origin[2]), *origin
        )
        return np.column_stack([e, n])

    return shapely.transform(geoms, convert)


def _height(
    tags: dict[str, Any], spec: dict[str, Any], rep: ImportReport, where: str, field: str, name: str
) -> float:
    for key, rule, scale in (
        (spec["height_key"], "height", 1.0),
        (spec["levels_key"], "levels", spec["m_per_level"]),
    ):
        raw = tags.get(key)
        if raw is None or (isinstance(raw, float) and math.isnan(raw)) or raw == "":
            continue
        v = parse_height(raw)
        if v is None:
            if spec["strict"]:
                raise data_error(
                    f"{where}: {key} = {str(raw)!r} is not a height > 0 (strict = true)",
                    field,
                    name,
                )
            rep.bad_heights += 1
            continue
        rep.heights[rule] += 1
        return v * scale
    rep.heights["default"] += 1
    return float(spec["default_height"])


def _spec(item: Any, i: int) -> dict[str, Any]:
    f = f"world.import[{i}]"
    if not isinstance(item, dict):
        raise InvalidValueError(f"{f}: must be a table", field=f, value=repr(item))
    check_keys(item, _KEYS, f)
    kind = item.get("kind")
    if kind not in _KINDS:
        raise InvalidValueError(
            f"{f}.kind = {kind!r}: must be one of {', '.join(_KINDS)}",
            field=f"{f}.kind",
            value=repr(kind),
        )
    spec = {
        "kind": kind,
        "layer": item.get("layer"),
        "crs": item.get("crs"),
        "height_key": item.get("height_key", "height"),
        "levels_key": item.get("levels_key", "building:levels"),
        "m_per_level": item.get("m_per_level", 3.0),
        "default_height": item.get("default_height", 10.0),
        "strict": item.get("strict", False),
        "make_valid": item.get("make_valid", False),
        "select": item.get("select", {}),
        "floor_key": item.get("floor_key", "floor"),
        "ceiling_key": item.get("ceiling_key", "ceiling"),
        "floor_ref": item.get("floor_ref", "amsl"),
        "ceiling_ref": item.get("ceiling_ref", "amsl"),
    }
    for k in ("m_per_level", "default_height"):
        v = spec[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise InvalidValueError(
                f"{f}.{k} = {v!r}: must be a number > 0", field=f"{f}.{k}", value=repr(v)
            )
    for k in ("strict", "make_valid"):
        if not isinstance(spec[k], bool):
            raise InvalidValueError(
                f"{f}.{k} = {spec[k]!r}: must be true or false",
                field=f"{f}.{k}",
                value=repr(spec[k]),
            )
    for k in ("floor_ref", "ceiling_ref"):
        if spec[k] not in _REFS:
            raise InvalidValueError(
                f"{f}.{k} = {spec[k]!r}: must be one of {', '.join(_REFS)}",
                field=f"{f}.{k}",
                value=repr(spec[k]),
            )
    sel = spec["select"]
    if not isinstance(sel, dict) or not all(
        isinstance(v, (str, list)) and (isinstance(v, str) or all(isinstance(x, str) for x in v))
        for v in sel.values()
    ):
        raise InvalidValueError(
            f'{f}.select = {sel!r}: must be a table of tag = value or [values] ("*": any)',
            field=f"{f}.select",
            value=repr(sel),
        )
    for k in ("height_key", "levels_key", "layer", "crs", "floor_key", "ceiling_key"):
        if spec[k] is not None and not isinstance(spec[k], str):
            raise InvalidValueError(
                f"{f}.{k} = {spec[k]!r}: must be a string", field=f"{f}.{k}", value=repr(spec[k])
            )
    return spec


def _ground_range(
    terrain: TerrainReport | None, bounds: tuple[float, float, float, float]
) -> tuple[float, float]:
    """The lowest and highest terrain nodes of the cells under a footprint's bounding box
    (the bilinear ground in a cell stays between its corners); 0 without a terrain."""
    if terrain is None:
        return 0.0, 0.0
    nx, ny = terrain.heights.shape
    r, (ox, oy) = terrain.resolution, terrain.origin
    i0 = int(np.clip(np.floor((bounds[0] - ox) / r), 0, nx - 1))
    i1 = int(np.clip(np.ceil((bounds[2] - ox) / r), 0, nx - 1))
    j0 = int(np.clip(np.floor((bounds[1] - oy) / r), 0, ny - 1))
    j1 = int(np.clip(np.ceil((bounds[3] - oy) / r), 0, ny - 1))
    cells = terrain.heights[i0 : i1 + 1, j0 : j1 + 1]
    return float(cells.min()), float(cells.max())


def _ground(terrain: TerrainReport | None, bounds: tuple[float, float, float, float]) -> float:
    """The highest terrain node of the cells under a footprint's bounding box: a
    building's base."""
    return _ground_range(terrain, bounds)[1]


def _selected(tags: dict[str, Any], select: dict[str, Any]) -> bool:
    """True when every ``select`` key's tag is one of its values (``"*"``: present)."""
    for key, want in select.items():
        v = tags.get(key)
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return False
        values = [want] if isinstance(want, str) else want
        if "*" not in values and str(v) not in values:
            return False
    return True


def _world_z(raw: dict[str, Any]) -> tuple[float, float]:
    b = raw["world"].get("bounds")
    try:
        return float(b[2][0]), float(b[2][1])
    except (TypeError, ValueError, IndexError, KeyError):
        return 0.0, 0.0


def _airspace_z(
    tags: dict[str, Any],
    spec: dict[str, Any],
    where: str,
    field: str,
    name: str,
    geom: Any,
    terrain: TerrainReport | None,
    raw: dict[str, Any],
    openair: bool,
) -> tuple[float, float]:
    """The local floor and ceiling of an airspace feature (``airspace.slab_heights``)."""
    from skyroute.places.airspace import parse_altitude, slab_heights

    alts = []
    for key, ref in (
        (spec["floor_key"], spec["floor_ref"]),
        (spec["ceiling_key"], spec["ceiling_ref"]),
    ):
        text = tags.get(key)
        alt = parse_altitude(text, bare_unit_m=0.3048 if openair else 1.0)
        if alt is None:
            raise data_error(
                f"{where}: {key} = {text!r} is not an altitude (a number of metres, or "
                "SFC, UNL, FL95, 1500ft AMSL, 500 ft AGL, 300 m)",
                field,
                name,
            )
        alts.append((alt[0], alt[1] or ref))
    origin = origin_required(raw, field)
    ring = (
        np.asarray(geom.exterior.coords)
        if geom.geom_type == "Polygon"
        else np.asarray([c for p in geom.geoms for c in p.exterior.coords])
    )
    lon, lat = lonlat_of_enu(ring[:, 0], ring[:, 1], origin)
    floor, ceiling = slab_heights(
        alts[0],
        alts[1],
        np.column_stack([lon, lat]),
        _ground_range(terrain, geom.bounds),
        origin,
        _world_z(raw),
    )
    if ceiling <= floor:
        raise data_error(
            f"{where}: its ceiling (z = {ceiling:g}) is not above its floor (z = {floor:g})",
            field,
            name,
        )
    return floor, ceiling


def _import_one(
    raw: dict[str, Any],
    i: int,
    item: Any,
    base_dir: Path | None,
    terrain: TerrainReport | None,
) -> tuple[list[dict[str, Any]], ImportReport, list[str]]:
    shapely = gis("shapely", "vector imports")
    from skyroute.places.airspace import is_openair

    spec = _spec(item, i)
    field = f"world.import[{i}].file"
    name = item.get("file")
    path = file_of(name, field, base_dir)
    origin = origin_required(raw, field)
    rep = ImportReport(file=str(name), kind=spec["kind"])
    geoms, tags, ids, crs = read_features(path, name, field, spec)
    rep.features = len(tags)
    geoms = _to_local(geoms, crs, origin, field, name)
    x0, y0, x1, y1 = world_rect(raw)
    world = shapely.box(x0, y0, x1, y1)
    obstacles: list[dict[str, Any]] = []
    sources: list[str] = []
    keep = shapely.intersects(geoms, world)
    valid = shapely.is_valid(geoms)
    for k in range(len(tags)):
        g = geoms[k]
        if g is None or g.is_empty:
            continue
        if not keep[k]:
            rep.outside += 1
            continue
        if not _selected(tags[k], spec["select"]):
            rep.unselected += 1
            continue
        if not valid[k]:
            if not spec["make_valid"]:
                raise data_error(
                    f"{ids[k]}: invalid polygon ({shapely.is_valid_reason(g)}); make_valid = "
                    "true repairs it",
                    field,
                    name,
                )
            g = shapely.make_valid(g)
            rep.repaired += 1
        polys = _polygons(g)
        if not polys:
            continue
        if spec["kind"] == "airspace":
            floor, ceiling = _airspace_z(
                tags[k], spec, ids[k], field, name, g, terrain, raw, is_openair(path)
            )
            if floor >= _world_z(raw)[1]:
                rep.above += 1
                continue
            for p in polys:
                q = shapely.remove_repeated_points(p, 1e-6)
                obstacles.append(
                    {
                        "kind": "slab",
                        "vertices": np.round(np.asarray(q.exterior.coords)[:-1], 4).tolist(),
                        "holes": [
                            np.round(np.asarray(h.coords)[:-1], 4).tolist() for h in q.interiors
                        ],
                        "floor": floor,
                        "ceiling": ceiling,
                    }
                )
                sources.append(f"{name}: {ids[k]}")
            continue
        top = None
        if spec["kind"] == "buildings":
            h = _height(tags[k], spec, rep, ids[k], field, name)
            top = round(_ground(terrain, g.bounds) + h, 3)
            if top <= 0:
                # The core's polygon rises to z = height > 0 (from below the ground).
                raise data_error(
                    f"{ids[k]}: its top is at z = {top:g}, not above the local frame's "
                    "z = 0: the ground there lies below [geo] origin's altitude; put the "
                    "origin's altitude at or below the lowest ground",
                    field,
                    name,
                )
        for p in polys:
            pieces = split_holes(p) if p.interiors else [p]
            if len(pieces) > 1 or p.interiors:
                rep.holes_split += 1
            for q in pieces:
                q = shapely.remove_repeated_points(
                    shapely.orient_polygons(q) if hasattr(shapely, "orient_polygons") else q, 1e-6
                )
                ring = np.asarray(q.exterior.coords)[:-1]
                ob: dict[str, Any] = {"kind": "polygon", "vertices": np.round(ring, 4).tolist()}
                if top is not None:
                    ob["height"] = top
                obstacles.append(ob)
                sources.append(f"{name}: {ids[k]}")
    if keep.size and not keep.any():
        gx0, gy0, gx1, gy1 = shapely.total_bounds(geoms)
        glon, glat = lonlat_of_enu([gx0, gx1], [gy0, gy1], origin)
        wlon, wlat = lonlat_of_enu([x0, x1], [y0, y1], origin)
        raise data_error(
            f"no feature lies inside the world bounds (x {x0:g}..{x1:g}, y {y0:g}..{y1:g}: "
            f"{extent_text(wlon, wlat)}); the file covers {extent_text(glon, glat)}",
            field,
            name,
        )
    rep.polygons = len(obstacles)
    return obstacles, rep, sources


def resolve_imports(
    raw: dict[str, Any],
    base_dir: Path | None,
    report: PlacesReport,
    terrain: TerrainReport | None,
) -> list[str]:
    """Appends every import's polygons to ``raw["world"]["obstacles"]`` and removes
    ``world.import``; returns, per appended obstacle, the file and feature it came from
    (for the error that names a polygon the core rejects)."""
    world = raw["world"]
    items = world.pop("import")
    if not isinstance(items, list):
        raise InvalidValueError(
            "world.import: must be an array of tables ([[world.import]])",
            field="world.import",
            value=repr(items),
        )
    obstacles = world.setdefault("obstacles", [])
    if not isinstance(obstacles, list):
        return []
    first = len(obstacles)
    sources: list[str] = []
    for i, item in enumerate(items):
        obs, rep, src = _import_one(raw, i, item, base_dir, terrain)
        obstacles.extend(obs)
        sources.extend(src)
        report.imports.append(rep)
    report.first_imported = first
    report.sources = sources
    return sources
