"""``[[world.import]] kind = "airspace"``: polygons with a floor and a ceiling, as the
core's polygon slabs (``kind = "slab"``), from GIS layers, OSM areas or OpenAir files.

.. code-block:: toml

    [[world.import]]
    file = "airspace.txt"        # OpenAir (.txt, .openair; read with aerofiles), or any
    kind = "airspace"            # vector file buildings are read from
    # floor_key = "floor"        # a GIS layer's / OSM area's attribute names; a number
    # ceiling_key = "ceiling"    #   is metres, a text may carry its unit and reference
    # floor_ref = "amsl"         # "amsl" | "agl": the reference of a bare number
    # ceiling_ref = "amsl"
    # select = { class = ["R", "P", "D"] }   # keep the features whose tags match

Heights are read by :func:`parse_altitude` (OpenAir's forms and metres): ``SFC`` /
``GND`` (the ground), ``UNL`` (unlimited), ``FL95`` (pressure altitude in the standard
atmosphere: 9,500 ft, taken as AMSL, an approximation of up to the day's QNH offset),
``1500ft``, ``1500 ft AMSL``, ``500ft AGL``, ``300 m``, ``2000`` (OpenAir: feet; a GIS
attribute: metres).

A slab's floor and ceiling are single altitudes in the local frame, chosen so that the
slab contains the whole airspace (never smaller):

- AMSL ``h``: the floor is the lowest local ``z`` of the altitude ``h`` over the
  footprint's vertices (the earth curves away from the tangent plane, most at the vertex
  farthest from the origin), the ceiling ``h - origin altitude`` (the highest).
- AGL ``h``: the floor is ``h`` above the lowest terrain node under the footprint, the
  ceiling ``h`` above the highest (without a terrain the ground is ``z = 0``).
- ``SFC`` / ``GND`` floors start at the world's floor; ``UNL`` ceilings end at its top.

An airspace whose floor is above the world's top is left out (counted). Holes stay holes
(the slab has them): no splitting.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from skyroute.places.common import data_error, gis

__all__ = ["Altitude", "parse_altitude", "read_openair", "slab_heights"]

_FT = 0.3048
_NM = 1852.0
_OPENAIR = (".txt", ".openair", ".air")

#: ``(metres or None, reference)``: reference ``"amsl"``, ``"agl"``, ``"sfc"`` (the
#: ground, metres None), ``"unl"`` (unlimited, metres None) or ``None`` (a bare number:
#: the import's ``floor_ref`` / ``ceiling_ref`` says).
Altitude = tuple[float | None, str | None]

_ALT = re.compile(
    r"^\s*(?P<num>[-+]?\d+(?:\.\d*)?|[-+]?\.\d+)\s*(?P<unit>ft|feet|f|m|meters|metres)?\s*"
    r"(?P<ref>amsl|msl|agl|asfc|sfc|gnd|alt)?\s*$",
    re.I,
)
_FL = re.compile(r"^\s*FL\s*(\d+(?:\.\d*)?)\s*$", re.I)


def parse_altitude(text: Any, bare_unit_m: float = 1.0) -> Altitude | None:
    """An altitude of an airspace: ``(metres, reference)``, or ``None`` when ``text`` is
    not one. A bare number is in ``bare_unit_m`` metres (1 for GIS attributes, 0.3048
    for OpenAir's feet).

    >>> parse_altitude("SFC"), parse_altitude("UNLIM"), parse_altitude("FL65")
    ((None, 'sfc'), (None, 'unl'), (1981.2, 'amsl'))
    >>> parse_altitude("1500ft MSL"), parse_altitude("500 ft AGL"), parse_altitude(120)
    ((457.2, 'amsl'), (152.4, 'agl'), (120.0, None))
    >>> parse_altitude("2000", bare_unit_m=0.3048), parse_altitude("high")
    ((609.6, None), None)
    """
    if text is None or isinstance(text, bool):
        return None
    if isinstance(text, (int, float, np.integer, np.floating)):
        v = float(text)
        return (v * bare_unit_m, None) if math.isfinite(v) else None
    s = str(text).strip()
    u = s.upper()
    if u in ("SFC", "GND", "GROUND", "0 AGL", "0AGL"):
        return None, "sfc"
    if u in ("UNL", "UNLIM", "UNLIMITED", "UNLTD"):
        return None, "unl"
    m = _FL.match(s)
    if m:
        return round(float(m.group(1)) * 100 * _FT, 6), "amsl"
    m = _ALT.match(s)
    if not m:
        return None
    v = float(m.group("num"))
    unit = (m.group("unit") or "").lower()
    scale = _FT if unit in ("ft", "feet", "f") else 1.0 if unit else bare_unit_m
    ref = (m.group("ref") or "").lower()
    refs = {"amsl": "amsl", "msl": "amsl", "alt": "amsl", "agl": "agl", "asfc": "agl"}
    r = refs.get(ref)
    if ref in ("sfc", "gnd"):
        r = "agl"
    return round(v * scale, 6), r


def is_openair(path: Path) -> bool:
    """True for the file names read as OpenAir text."""
    return path.name.lower().endswith(_OPENAIR)


def _arc_points(
    center: list[float], a0: float, a1: float, r0: float, r1: float, clockwise: bool
) -> list[tuple[float, float]]:
    """``(lon, lat)`` points of a geodesic arc about ``center`` (lat, lon) from the
    azimuth ``a0`` to ``a1`` (degrees, clockwise from north) in the given direction,
    the radius going linearly from ``r0`` to ``r1`` metres, at most 2 degrees apart."""
    pyproj = gis("pyproj", "OpenAir imports")
    sweep = (a1 - a0) % 360.0 if clockwise else -((a0 - a1) % 360.0)
    if sweep == 0.0 and r0 > 0:
        sweep = 360.0 if clockwise else -360.0
    n = max(2, math.ceil(abs(sweep) / 2.0) + 1)
    t = np.linspace(0.0, 1.0, n)
    az = a0 + sweep * t
    r = r0 + (r1 - r0) * t
    geod = pyproj.Geod(ellps="WGS84")
    lon, lat, _ = geod.fwd(np.full(n, center[1]), np.full(n, center[0]), az, r)
    return list(zip(np.asarray(lon).tolist(), np.asarray(lat).tolist(), strict=True))


def _ring_of(elements: list[dict[str, Any]]) -> list[tuple[float, float]]:
    """The ``(lon, lat)`` outline of an OpenAir airspace's elements (DP points, DA / DB
    arcs and DC circles, arcs as points at most 2 degrees apart)."""
    pyproj = gis("pyproj", "OpenAir imports")
    geod = pyproj.Geod(ellps="WGS84")
    ring: list[tuple[float, float]] = []
    for e in elements:
        kind = e["type"]
        if kind == "point":
            lat, lon = e["location"]
            ring.append((lon, lat))
        elif kind == "circle":
            pts = _arc_points(e["center"], 0.0, 0.0, e["radius"] * _NM, e["radius"] * _NM, True)
            ring.extend(pts[:-1])
        elif kind == "arc":
            c = e["center"]
            if "radius" in e:  # DA: radius (NM) and the start and end bearings
                r = float(e["radius"]) * _NM
                ring.extend(
                    _arc_points(c, float(e["start"]), float(e["end"]), r, r, e["clockwise"])
                )
            else:  # DB: from one point to another about the centre
                (la0, lo0), (la1, lo1) = e["start"], e["end"]
                a0, _, r0 = geod.inv(c[1], c[0], lo0, la0)
                a1, _, r1 = geod.inv(c[1], c[0], lo1, la1)
                pts = _arc_points(c, a0, a1, r0, r1, e["clockwise"])
                ring.extend([(lo0, la0), *pts[1:-1], (lo1, la1)])
        else:
            raise ValueError(f"line {e.get('lineno')}: a {kind} element is not an area")
    return ring


def read_openair(path: Path, name: str, field: str) -> tuple[Any, list[dict[str, Any]], list[str]]:
    """``(geometries, tags, ids)`` of an OpenAir file's airspaces, in longitude /
    latitude: tags ``class``, ``name``, ``floor``, ``ceiling`` (the AL and AH texts).
    A record aerofiles cannot parse, or one that is not an area, is an error naming its
    line."""
    gis("aerofiles", "OpenAir imports")
    shapely = gis("shapely", "OpenAir imports")
    from aerofiles.openair import Reader

    geoms, tags, ids = [], [], []
    try:
        with open(path, encoding="utf-8", errors="replace") as fp:
            for rec, err in Reader(fp):
                if err is not None:
                    raise data_error(
                        f"line {getattr(err, 'lineno', '?')}: not OpenAir: {err}", field, name
                    )
                if rec.get("type") != "airspace":
                    continue
                where = f"airspace {rec.get('name') or '?'!r}"
                try:
                    ring = _ring_of(rec["elements"])
                except (ValueError, KeyError, TypeError) as e:
                    raise data_error(f"{where}: {e}", field, name) from None
                if len(ring) < 3:
                    raise data_error(f"{where}: fewer than 3 points", field, name)
                geoms.append(shapely.Polygon(ring))
                tags.append(
                    {
                        "class": rec.get("class"),
                        "name": rec.get("name"),
                        "floor": rec.get("floor"),
                        "ceiling": rec.get("ceiling"),
                    }
                )
                ids.append(where)
    except OSError as e:
        raise data_error(f"cannot be read: {e.strerror or e}", field, name) from None
    return np.array(geoms, dtype=object), tags, ids


def slab_heights(
    floor: Altitude,
    ceiling: Altitude,
    vertices_lonlat: np.ndarray,
    ground: tuple[float, float],
    origin: tuple[float, float, float],
    world_z: tuple[float, float],
) -> tuple[float, float]:
    """The local ``(floor, ceiling)`` of a slab that contains the airspace (module doc):
    ``ground`` is the (lowest, highest) terrain under the footprint, ``world_z`` the
    world's z bounds.

    >>> slab_heights((100.0, "agl"), (300.0, "amsl"), np.array([[0.0, 0.0]]),
    ...              (20.0, 35.0), (0.0, 0.0, 50.0), (0.0, 500.0))
    (120.0, 250.0)
    """
    import pymap3d

    def z_of(alt: Altitude, low: bool) -> float:
        v, ref = alt
        if ref == "sfc":
            return world_z[0] if low else ground[1]
        if ref == "unl" or v is None:
            return world_z[1] if not low else world_z[0]
        if ref == "agl":
            return (ground[0] if low else ground[1]) + v
        if not low:
            return v - origin[2]
        lon, lat = vertices_lonlat[:, 0], vertices_lonlat[:, 1]
        _, _, up = pymap3d.geodetic2enu(lat, lon, np.full(len(lat), v), *origin)
        return float(np.min(up))

    return round(z_of(floor, True), 4), round(z_of(ceiling, False), 4)


def resolve_inline_slabs(raw: dict[str, Any], terrain: Any) -> int:
    """Inline ``kind = "slab"`` obstacles whose ``floor_ref`` / ``ceiling_ref`` is
    ``"agl"`` or ``"amsl"``: their ``floor`` / ``ceiling`` (metres, or ``"SFC"``,
    ``"UNL"``, ...) become the local altitudes the core reads, as an import's are (module
    doc); the reference keys are removed. Returns how many were resolved.

    >>> raw = {"world": {"bounds": [[0, 10], [0, 10], [0, 200]], "obstacles": [
    ...     {"kind": "slab", "vertices": [[0, 0], [5, 0], [5, 5]], "floor": 30,
    ...      "floor_ref": "agl", "ceiling": "UNL"}]}}
    >>> resolve_inline_slabs(raw, None), raw["world"]["obstacles"][0]
    (1, {'kind': 'slab', 'vertices': [[0, 0], [5, 0], [5, 5]], 'floor': 30.0, 'ceiling': 200.0})
    """
    world = raw.get("world") or {}
    obstacles = world.get("obstacles") if isinstance(world, dict) else None
    if not isinstance(obstacles, list):
        return 0  # absent, or not a list: the core's loader names the field
    t = world.get("terrain")
    if terrain is None and isinstance(t, dict) and isinstance(t.get("heights"), list):
        terrain = _inline_terrain(world, t)
    return _resolve_slabs(raw, obstacles, terrain)


def _inline_terrain(world: dict[str, Any], t: dict[str, Any]) -> Any:
    """The inline heights of ``[world.terrain]`` as a terrain report, for the ground under
    a slab; ``None`` when they are malformed (the core's loader then names the field)."""
    try:
        # Inline heights (the core's own table): the same grid, for the ground under a slab.
        from skyroute.places.report import TerrainReport

        b = world.get("bounds") or [[0, 0], [0, 0]]
        h = np.asarray(t["heights"], dtype=np.float64)
        if h.ndim != 2 or min(h.shape) < 2 or not np.isfinite(h).all():
            return None
        res = float(t.get("resolution", world.get("resolution", 1.0)))
        return TerrainReport(
            ["inline"],
            res,
            h.shape,
            0,
            float(h.min()),
            float(h.max()),
            h,
            (float(b[0][0]), float(b[1][0])),
        )
    except (TypeError, ValueError, IndexError, KeyError):
        return None


def _resolve_slabs(raw: dict[str, Any], obstacles: list[Any], terrain: Any) -> int:
    """The loop of :func:`resolve_inline_slabs` over the inline obstacles."""
    from skyroute.errors import InvalidValueError
    from skyroute.places.common import lonlat_of_enu, origin_required
    from skyroute.places.vector import _ground_range, _world_z

    n = 0
    for i, ob in enumerate(obstacles):
        if not isinstance(ob, dict) or not ({"floor_ref", "ceiling_ref"} & ob.keys()):
            continue
        f = f"world.obstacles[{i}]"
        if ob.get("kind") != "slab":
            raise InvalidValueError(
                f"{f}.floor_ref: only a slab has a floor and a ceiling",
                field=f"{f}.floor_ref",
                value=repr(ob.get("kind")),
            )
        alts: list[Altitude] = []
        for key, default in (("floor", "SFC"), ("ceiling", "UNL")):
            ref = ob.pop(f"{key}_ref", "local")
            if ref not in ("agl", "amsl", "local"):
                raise InvalidValueError(
                    f"{f}.{key}_ref = {ref!r}: must be agl or amsl",
                    field=f"{f}.{key}_ref",
                    value=repr(ref),
                )
            alt = parse_altitude(ob.get(key, default))
            if alt is None:
                raise InvalidValueError(
                    f"{f}.{key} = {ob.get(key)!r}: not an altitude",
                    field=f"{f}.{key}",
                    value=repr(ob.get(key)),
                )
            if ref == "local" and alt[1] is None:
                alt = (alt[0], "local")
            alts.append((alt[0], alt[1] or ref))
        try:
            verts = np.asarray(ob.get("vertices") or [[0.0, 0.0]], dtype=np.float64)
            xs, ys = verts[:, 0], verts[:, 1]
        except (TypeError, ValueError, IndexError):
            raise InvalidValueError(
                f"{f}.vertices: expected a list of [x, y] points",
                field=f"{f}.vertices",
                value=repr(ob.get("vertices"))[:200],
            ) from None
        bounds = (float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max()))
        ground = _ground_range(terrain, bounds)
        world_z = _world_z(raw)
        needs_origin = any(r == "amsl" for _, r in alts)
        origin = origin_required(raw, f"{f}.floor_ref") if needs_origin else (0.0, 0.0, 0.0)
        lon, lat = lonlat_of_enu(xs, ys, origin) if needs_origin else (xs, ys)
        # A bare number without a reference stays a local altitude, as written.
        stand_in: Altitude = (0.0, "agl")
        z = list(
            slab_heights(
                stand_in if alts[0][1] == "local" else alts[0],
                stand_in if alts[1][1] == "local" else alts[1],
                np.column_stack([lon, lat]),
                ground,
                origin,
                world_z,
            )
        )
        for k, (v, r) in enumerate(alts):
            if r == "local" and v is not None:
                z[k] = float(v)
        ob["floor"], ob["ceiling"] = float(z[0]), float(z[1])
        n += 1
    return n
