"""GeoJSON (RFC 7946): a FeatureCollection with the path as a LineString with altitude
(``[lon, lat, alt]``), start and goal Points, obstacles and threats as Polygons of their
footprints (:mod:`skyroute.footprint`, exterior rings counter-clockwise), the plan's
metrics in the path's properties, and the origin in a foreign member, ``skyroute``.

>>> plan = {"status": "exact", "path": [[0, 0, 5], [10, 0, 5]], "scenario": {"dim": 3,
...         "obstacles": [{"kind": "circle", "center": [5, 5], "radius": 1}]}}
>>> text = write_geojson(plan, (47.397742, 8.545594, 488.0), segments=16)
>>> back = read_geojson(text)
>>> max(abs(a - b) for a, b in zip(back["path"][1], [10, 0, 5])) < 0.01
True
>>> len(back["obstacles"][0]["ring"]), back["obstacles"][0]["properties"]["kind"]
(16, 'circle')
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from skyroute.export.datum import to_datum
from skyroute.export.geometry import (
    ExportError,
    dim_of,
    geodetic,
    metrics,
    options,
    scenario_of,
    start_goal,
    waypoints,
)
from skyroute.footprint import ring
from skyroute.geo import geodetic_to_enu, parse_origin

__all__ = ["read_geojson", "write_geojson"]


def _lla(
    points: Sequence[Sequence[float]], origin: Sequence[float], alt: bool = True, off: float = 0.0
) -> list[list[float]]:
    out = []
    for lat, lon, a in geodetic(points, origin):
        out.append(
            [round(lon, 10), round(lat, 10), round(a + off, 4)]
            if alt
            else [round(lon, 10), round(lat, 10)]
        )
    return out


def write_geojson(plan: dict[str, Any], origin: tuple[float, float, float], **opts: Any) -> str:
    """The plan as GeoJSON text (options: see :func:`skyroute.export.export_plan`)."""
    o = options(opts)
    sc = scenario_of(plan)
    wps = waypoints(plan, simplify=o["simplify"], altitude_m=o["altitude_m"])
    start, goal = start_goal(plan, o["altitude_m"])
    # RFC 7946 altitudes are ellipsoidal: the [geo] datum converted.
    off, geoid = to_datum(plan, origin, "ellipsoid")
    feats: list[dict[str, Any]] = []
    props = {"role": "path", **metrics(plan), "vertices": len(wps)}
    if not o["simplify"] and "source" in plan:
        props["source"] = plan["source"]
    feats.append(
        {
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": _lla(wps, origin, off=off)},
            "properties": props,
        }
    )
    for role, p in (("start", start), ("goal", goal)):
        feats.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": _lla([p], origin, off=off)[0]},
                "properties": {"role": role},
            }
        )
    for role, key in (("obstacle", "obstacles"), ("threat", "threats")):
        for i, ob in enumerate(sc.get(key) or []):
            r = ring(ob, o["segments"])
            if r is None:
                continue
            coords = _lla(r + r[:1], origin, alt=False)
            props = {"role": role, "index": i, **{k: v for k, v in ob.items() if k != "vertices"}}
            feats.append(
                {
                    "type": "Feature",
                    "geometry": {"type": "Polygon", "coordinates": [coords]},
                    "properties": props,
                }
            )
    doc = {
        "type": "FeatureCollection",
        "name": sc.get("name", "skyroute plan"),
        # A foreign member (RFC 7946 section 6.1): what a reader needs to go back to local.
        # altitude_offset_m: added to the origin datum's altitudes (the geoid's height N,
        # from `geoid`), so that they are ellipsoidal as RFC 7946 says.
        "skyroute": {
            "origin": list(origin),
            "dim": dim_of(plan),
            "altitude_offset_m": off,
            "geoid": geoid,
        },
        "features": feats,
    }
    # One feature a line: compact, and still readable and diffable.
    head = json.dumps({k: v for k, v in doc.items() if k != "features"})[:-1]
    body = ",\n".join(json.dumps(f, separators=(",", ":")) for f in feats)
    return f'{head}, "features": [\n{body}\n]}}\n'


def read_geojson(text: str, origin: Sequence[float] | None = None) -> dict[str, Any]:
    """A GeoJSON export back in local coordinates: ``path``, ``start``, ``goal``,
    ``obstacles`` / ``threats`` (local rings without the closing vertex, with their
    properties), ``properties`` (the path feature's)."""
    doc = json.loads(text)
    off = float((doc.get("skyroute") or {}).get("altitude_offset_m") or 0.0)
    if origin is None:
        origin = (doc.get("skyroute") or {}).get("origin")
    if origin is None:
        raise ExportError("the GeoJSON has no skyroute.origin: pass origin=[lat, lon, alt]")
    o = parse_origin(list(origin), "origin")

    def local(coords: list[list[float]]) -> list[list[float]]:
        pts = [[c[1], c[0], c[2] - off] if len(c) > 2 else [c[1], c[0]] for c in coords]
        out = geodetic_to_enu(pts, o)
        return [list(p) if len(c) > 2 else [p[0], p[1]] for p, c in zip(out, coords, strict=True)]

    res: dict[str, Any] = {"path": [], "obstacles": [], "threats": [], "origin": o}
    for f in doc["features"]:
        g, p = f["geometry"], f.get("properties") or {}
        role = p.get("role")
        if g["type"] == "LineString" and role == "path":
            res["path"], res["properties"] = local(g["coordinates"]), p
        elif g["type"] == "Point" and role in ("start", "goal"):
            res[role] = local([g["coordinates"]])[0]
        elif g["type"] == "Polygon" and role in ("obstacle", "threat"):
            res[role + "s"].append({"ring": local(g["coordinates"][0])[:-1], "properties": p})
    return res
