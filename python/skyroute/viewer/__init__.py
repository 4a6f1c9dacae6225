"""The web viewer: a self-contained HTML page (built from ``web/`` with Vite into
``dist/index.html``, scripts and styles inlined) into which a plan is embedded.

``skyroute view plan.json`` writes such a page (:func:`write_view`): it opens from disk,
with no server. ``skyroute serve`` (:mod:`skyroute.viewer.server`) serves the same page
with a local planning API, and the page becomes interactive.

>>> html = render_html({"status": "exact", "planner": "astar", "path": [[0, 0], [3, 4]],
...                     "source": ["astar", "astar"], "length": 5.0})
>>> '"length": 5.0' in html and "</html>" in html
True
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from skyroute.scenario_dict import file_dict

__all__ = [
    "DIST",
    "OSM_TILES",
    "page_html",
    "render_html",
    "scenario_from_resolved",
    "write_view",
]

DIST = Path(__file__).resolve().parent / "dist"
OSM_TILES = "https://tile.openstreetmap.org/{z}/{x}/{y}.png"
_PLACEHOLDER = '<script type="application/json" id="skyroute-data">{}</script>'


def _finite(obj: Any) -> Any:
    """The object with NaN / infinities as None, so that it is valid JSON for a browser."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def to_json(obj: Any, indent: int | None = None) -> str:
    """Strict JSON (no NaN) of a plan or scenario."""
    return json.dumps(_finite(obj), indent=indent, allow_nan=False)


def page_html(data: dict[str, Any]) -> str:
    """The viewer page with ``data`` (mode, plan, scenario, tiles, planners, api) embedded."""
    template = (DIST / "index.html").read_text(encoding="utf-8")
    if _PLACEHOLDER not in template:
        raise RuntimeError(f"{DIST / 'index.html'} has no data placeholder: rebuild web/")
    # "</" may not appear inside a script element; "<\/" is the same JSON string.
    payload = to_json(data).replace("</", "<\\/").replace("<!--", "<\\!--")
    script = f'<script type="application/json" id="skyroute-data">{payload}</script>'
    return template.replace(_PLACEHOLDER, script, 1)


def render_html(plan: dict[str, Any], tiles: str | None = OSM_TILES) -> str:
    """A static page showing ``plan`` (a plan dict, as ``Plan.to_dict()`` gives it).
    ``tiles``: a ``{z}/{x}/{y}`` tile URL template, or None for the metric grid alone."""
    return page_html({"mode": "static", "plan": plan, "tiles": tiles or "none"})


def write_view(plan: dict[str, Any], out: str | Path, tiles: str | None = OSM_TILES) -> Path:
    """Writes the static page of ``plan`` to ``out`` and returns its path."""
    p = Path(out)
    p.write_text(render_html(plan, tiles=tiles), encoding="utf-8")
    return p


def scenario_from_resolved(resolved: dict[str, Any]) -> dict[str, Any]:
    """A scenario-file dict (what ``POST /api/plan`` takes) from the resolved scenario of
    a plan (``Plan.to_dict()["scenario"]``): generated obstacles become explicit ones.
    The one round trip of :func:`skyroute.scenario_dict.file_dict`, less a map file
    (the server reads no file a request names)."""
    out = file_dict(resolved, generator=False)
    out["world"].pop("map", None)
    geo = resolved.get("geo")
    if "geo" not in out and isinstance(geo, dict) and geo.get("origin") is not None:
        out["geo"] = {"origin": list(geo["origin"])}
    return out
