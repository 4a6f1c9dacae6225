"""KML 2.2 (``lon,lat,alt`` tuples): the path, the start and the goal, and the obstacles
and threats as extruded polygons of their footprints (:mod:`skyroute.footprint`) at their
top, extruded down to the ground, all in one altitude mode (``absolute``: the origin's
altitude plus the local height, as the path's), the origin and the metrics in
``ExtendedData``.

>>> plan = {"status": "exact", "path": [[0, 0, 5], [10, 0, 5]], "scenario": {"dim": 3}}
>>> text = write_kml(plan, (47.397742, 8.545594, 488.0))
>>> [round(c, 3) + 0.0 for c in read_kml(text)["path"][1]]
[10.0, 0.0, 5.0]
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any
from xml.sax.saxutils import escape

from skyroute.export.datum import to_datum
from skyroute.export.fences import vertical_extent
from skyroute.export.geometry import (
    DEG,
    ExportError,
    M,
    geodetic,
    metrics,
    options,
    scenario_of,
    start_goal,
    waypoints,
)
from skyroute.footprint import ring
from skyroute.geo import geodetic_to_enu, parse_origin

__all__ = ["read_kml", "write_kml"]

_KML_NS = "http://www.opengis.net/kml/2.2"


def _kml_coords(points: list[list[float]]) -> str:
    return " ".join(
        ",".join(DEG.format(c) if i < 2 else M.format(c) for i, c in enumerate(p)) for p in points
    )


def write_kml(plan: dict[str, Any], origin: tuple[float, float, float], **opts: Any) -> str:
    """The plan as KML text (options: see :func:`skyroute.export.export_plan`)."""
    o = options(opts)
    sc = scenario_of(plan)
    wps = waypoints(plan, simplify=o["simplify"], altitude_m=o["altitude_m"])
    start, goal = start_goal(plan, o["altitude_m"])

    # KML's absolute altitudes are AMSL: the [geo] datum converted.
    off, geoid = to_datum(plan, origin, "amsl")

    def lla(points: Sequence[Sequence[float]]) -> list[list[float]]:
        return [[lon, lat, alt + off] for lat, lon, alt in geodetic(points, origin)]

    name = escape(str(sc.get("name", "skyroute plan")))
    m = metrics(plan)
    desc = escape(
        f"status {m.get('status', '?')}, planner {m.get('planner', '?')}, "
        f"length {float(m.get('length', 0.0)):.2f} m"
    )
    parts = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<kml xmlns="{_KML_NS}">',
        "<Document>",
        f"<name>{name}</name>",
        '<Style id="path"><LineStyle><color>ff0078ff</color><width>3</width></LineStyle></Style>',
        '<Style id="obstacle"><LineStyle><color>ff3030d0</color></LineStyle>'
        "<PolyStyle><color>663030d0</color></PolyStyle></Style>",
        '<Style id="threat"><LineStyle><color>ff00a5ff</color></LineStyle>'
        "<PolyStyle><color>4400a5ff</color></PolyStyle></Style>",
        "<ExtendedData>"
        f'<Data name="origin"><value>{",".join(repr(c) for c in origin)}</value></Data>'
        f'<Data name="altitude_offset_m"><value>{off!r}</value></Data>'
        f'<Data name="geoid"><value>{escape(geoid)}</value></Data>'
        f'<Data name="metrics"><value>{escape(json.dumps(m))}</value></Data>'
        "</ExtendedData>",
        f"<Placemark><name>path</name><description>{desc}</description><styleUrl>#path</styleUrl>"
        "<LineString><altitudeMode>absolute</altitudeMode>"
        f"<coordinates>{_kml_coords(lla(wps))}</coordinates></LineString></Placemark>",
    ]
    for role, p in (("start", start), ("goal", goal)):
        parts.append(
            f"<Placemark><name>{role}</name><Point><altitudeMode>absolute</altitudeMode>"
            f"<coordinates>{_kml_coords(lla([p]))}</coordinates></Point></Placemark>"
        )
    bounds = sc.get("bounds")
    for role, key in (("obstacle", "obstacles"), ("threat", "threats")):
        for i, ob in enumerate(sc.get(key) or []):
            r = ring(ob, o["segments"])
            if r is None:
                continue
            # One altitude mode for the path and the shapes: absolute. A shape is its
            # footprint at its top (local z, as the path's altitudes are), extruded down to
            # the ground; a slab's floor is not drawn (KML extrudes to the ground).
            world_z = (
                (float(bounds[2][0]), float(bounds[2][1]))
                if bounds and len(bounds) > 2
                else (0.0, 0.0)
            )
            if role == "threat":
                c = ob.get("center") or [0.0, 0.0]
                top = (float(c[2]) if len(c) > 2 else world_z[0]) + float(ob.get("radius", 0.0))
            else:
                top = vertical_extent(ob, world_z)[1]
            if not math.isfinite(top):
                top = world_z[1]
            pts = [
                [lon, lat, alt]
                for lat, lon, alt in geodetic([[*v, top] for v in r + r[:1]], origin)
            ]
            parts.append(
                f"<Placemark><name>{role} {i} ({escape(str(ob.get('kind')))})</name>"
                f"<styleUrl>#{role}</styleUrl><Polygon><extrude>1</extrude>"
                "<altitudeMode>absolute</altitudeMode><outerBoundaryIs><LinearRing>"
                f"<coordinates>{_kml_coords(pts)}</coordinates>"
                "</LinearRing></outerBoundaryIs></Polygon></Placemark>"
            )
    parts += ["</Document>", "</kml>"]
    return "\n".join(parts) + "\n"


def read_kml(text: str, origin: Sequence[float] | None = None) -> dict[str, Any]:
    """A KML export back: ``path``, ``start``, ``goal`` (local ``[x, y, z]``), ``polygons``
    (local ``[[x, y], ...]`` rings without the closing vertex)."""
    root = ET.fromstring(text)
    ns = {"k": _KML_NS}
    off = 0.0
    for d in root.iter(f"{{{_KML_NS}}}Data"):
        v = d.find("k:value", ns)
        if d.get("name") == "origin" and origin is None:
            origin = [float(c) for c in (v.text or "").split(",")] if v is not None else None
        if d.get("name") == "altitude_offset_m" and v is not None and v.text:
            off = float(v.text)
    if origin is None:
        raise ExportError("the KML has no origin data: pass origin=[lat, lon, alt]")
    o = parse_origin(list(origin), "origin")

    def coords(el: ET.Element | None) -> list[list[float]]:
        if el is None or not el.text:
            return []
        return [[float(c) for c in t.split(",")] for t in el.text.split()]

    res: dict[str, Any] = {"polygons": [], "origin": o}
    for pm in root.iter(f"{{{_KML_NS}}}Placemark"):
        name = (pm.findtext("k:name", default="", namespaces=ns) or "").strip()
        ls = pm.find("k:LineString/k:coordinates", ns)
        pt = pm.find("k:Point/k:coordinates", ns)
        pg = pm.find("k:Polygon/k:outerBoundaryIs/k:LinearRing/k:coordinates", ns)
        if ls is not None:
            res["path"] = [
                list(p) for p in geodetic_to_enu([[c[1], c[0], c[2] - off] for c in coords(ls)], o)
            ]
        elif pt is not None and name in ("start", "goal"):
            c = coords(pt)[0]
            res[name] = list(geodetic_to_enu([[c[1], c[0], c[2] - off]], o)[0])
        elif pg is not None:
            ring_xy = [[x, y] for x, y, _ in geodetic_to_enu([[c[1], c[0]] for c in coords(pg)], o)]
            res["polygons"].append({"name": name, "ring": ring_xy[:-1]})
    return res
