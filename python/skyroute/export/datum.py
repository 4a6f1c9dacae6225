"""Vertical datums: what the origin's altitude means (``[geo] datum = "amsl"`` (the
default) or ``"ellipsoid"``), and the constant that turns the plan's altitudes into each
export format's own datum.

QGroundControl, MAVLink missions and KML are AMSL (above mean sea level); RFC 7946
GeoJSON is ellipsoidal (WGS 84). The two differ by the geoid's height ``N`` (ellipsoid
height minus AMSL, -32 m at San Francisco, +48 m at Zurich). ``N`` comes from pyproj with
the EGM96 geoid grid when that grid is installed (``us_nga_egm96_15.tif`` in PROJ's data
directory), else from ``[geo] geoid_height_m``, a documented constant for the plan's
area (a few kilometres: the geoid varies by centimetres there); with neither, ``N`` is
taken as 0 and the export says so (``geoid`` in its report).

>>> plan = {"scenario": {"geo_datum": "ellipsoid", "geo_geoid_height_m": -32.0}}
>>> to_datum(plan, (37.8, -122.4, 0.0), "amsl")
(32.0, '[geo] geoid_height_m')
>>> to_datum(plan, (37.8, -122.4, 0.0), "ellipsoid")
(0.0, 'same datum')
"""

from __future__ import annotations

import functools
import warnings
from typing import Any

from skyroute.export.geometry import ExportError, scenario_of

__all__ = ["DATUMS", "geoid_height", "origin_datum", "to_datum"]

DATUMS = ("amsl", "ellipsoid")


def origin_datum(plan: dict[str, Any]) -> str:
    """``"amsl"`` or ``"ellipsoid"``: what the plan's origin altitude means."""
    d = scenario_of(plan).get("geo_datum") or "amsl"
    if d not in DATUMS:
        raise ExportError(f"geo.datum = {d!r}: must be 'amsl' or 'ellipsoid'", "geo.datum", d)
    return str(d)


@functools.lru_cache(maxsize=64)
def _egm96(lat: float, lon: float) -> float | None:
    """``N`` from pyproj's EGM96 geoid grid, or None when the grid is not installed."""
    try:
        from pyproj.transformer import TransformerGroup

        with warnings.catch_warnings():  # "best transformation not available": the grid
            warnings.simplefilter("ignore")
            group = TransformerGroup("EPSG:4979", "EPSG:4326+5773", always_xy=True)
        usable = [t for t in group.transformers if "ballpark" not in t.description.lower()]
        if not usable:
            return None
        _, _, h = usable[0].transform(lon, lat, 0.0)
        return -float(h)  # the AMSL height of the ellipsoid's surface is -N
    except Exception:  # no pyproj, a PROJ without the CRS
        return None


def geoid_height(plan: dict[str, Any], origin: tuple[float, float, float]) -> tuple[float, str]:
    """``(N, where it came from)`` at the origin (module doc)."""
    n = _egm96(origin[0], origin[1])
    if n is not None:
        return n, "pyproj EGM96"
    c = scenario_of(plan).get("geo_geoid_height_m")
    if c is not None:
        return float(c), "[geo] geoid_height_m"
    return 0.0, "none (no EGM96 grid, no [geo] geoid_height_m): N = 0"


def to_datum(
    plan: dict[str, Any], origin: tuple[float, float, float], target: str
) -> tuple[float, str]:
    """The metres to add to an altitude in the origin's datum to have it in ``target``
    (``"amsl"`` or ``"ellipsoid"``), and where ``N`` came from."""
    src = origin_datum(plan)
    if src == target:
        return 0.0, "same datum"
    n, why = geoid_height(plan, origin)
    return (n if target == "ellipsoid" else -n), why
