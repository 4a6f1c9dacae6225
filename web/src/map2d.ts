// The 2D map: Leaflet with an optional tile layer (OpenStreetMap by default), always a
// local metric grid (so the map still reads with no tiles, offline), the world bounds,
// obstacles, threats, the path coloured by source, and start / goal markers that can be
// dragged when the page is interactive.

import L from "leaflet";
import "leaflet/dist/leaflet.css";
import { sourceColor } from "./colors";
import { Enu } from "./geo";
import type { Obstacle, Plan, Threat, Vec } from "./types";

export interface MapHandlers {
  onMoveEndpoint?: (which: "start" | "goal", xy: [number, number]) => void;
  onMapClick?: (xy: [number, number]) => void;
  onObstacleClick?: (index: number) => void;
}

export interface MapScene {
  bounds: Vec[];
  obstacles: Obstacle[];
  threats: Threat[];
  start: Vec;
  goal: Vec;
  plan: Plan | null;
  draft: Vec[]; // a no-fly polygon being drawn
}

function niceStep(span: number, lines: number): number {
  const raw = span / lines;
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

export function circleRing(c: Vec, r: number, n = 64): [number, number][] {
  const out: [number, number][] = [];
  for (let k = 0; k < n; k++) {
    const a = (2 * Math.PI * k) / n;
    out.push([c[0] + r * Math.cos(a), c[1] + r * Math.sin(a)]);
  }
  return out;
}

/** The kinds whose footprint is the circle of `center` and `radius` (as `ROUND_KINDS` in
 * python/skyroute/footprint.py). */
export const ROUND_KINDS = ["circle", "sphere", "hemisphere", "cylinder", "radar", "sam"];

/** The ground footprint of an obstacle or threat, as one counter-clockwise local ring (a
 * circle as 64 points, no closing vertex), or null for a shape without one. The same rule
 * as `footprint.ring` in Python (the viewer edits shapes live, so it keeps its own copy);
 * tests/browser/test_viewer_browser.py holds the two equal on every kind. */
export function footprint(o: Obstacle | Threat): [number, number][] | null {
  if (ROUND_KINDS.includes(o.kind) && o.center) return circleRing(o.center, o.radius ?? 0);
  const s = o as Obstacle;
  if (s.kind === "box" && s.min && s.max) {
    return [[s.min[0], s.min[1]], [s.max[0], s.min[1]], [s.max[0], s.max[1]], [s.min[0], s.max[1]]];
  }
  if ((s.kind === "polygon" || s.kind === "slab") && s.vertices && s.vertices.length > 0) {
    const vs: [number, number][] = s.vertices.map((v) => [v[0], v[1]]);
    let area = 0;
    vs.forEach((a, i) => {
      const b = vs[(i + 1) % vs.length];
      area += a[0] * b[1] - b[0] * a[1];
    });
    return area >= 0 ? vs : vs.reverse();
  }
  return null;
}

export class Map2D {
  readonly map: L.Map;
  private readonly enu: Enu | null;
  private readonly gridLayer = L.layerGroup();
  private readonly worldLayer = L.layerGroup(); // obstacles and the polygon being drawn
  private readonly threatLayer = L.layerGroup();
  private readonly pathLayer = L.layerGroup();
  private readonly markerLayer = L.layerGroup();
  private fitted = false;
  private gridKey = "";
  /** Vertices drawn in the path layer (the test hook reads this). */
  pathVertexCount = 0;

  constructor(
    el: HTMLElement,
    origin: Vec | null,
    tiles: string | null,
    attribution: string,
    private readonly interactive: boolean,
    private readonly handlers: MapHandlers,
  ) {
    // Geographic map when there is an origin and tiles to show; otherwise plain local
    // metres (x east -> lng, y north -> lat).
    this.enu = origin && tiles ? new Enu(origin) : null;
    this.map = L.map(el, {
      crs: this.enu ? L.CRS.EPSG3857 : L.CRS.Simple,
      preferCanvas: true,
      zoomSnap: 0.25,
      minZoom: this.enu ? 2 : -8,
      maxZoom: this.enu ? 22 : 8,
      attributionControl: !!this.enu,
    });
    if (this.enu && tiles) {
      L.tileLayer(tiles, { maxZoom: 22, maxNativeZoom: 19, attribution }).addTo(this.map);
    }
    this.gridLayer.addTo(this.map);
    this.threatLayer.addTo(this.map);
    this.worldLayer.addTo(this.map);
    this.pathLayer.addTo(this.map);
    this.markerLayer.addTo(this.map);
    L.control.scale({ imperial: false }).addTo(this.map);
    L.control
      .layers(undefined, {
        "metric grid": this.gridLayer,
        threats: this.threatLayer,
        obstacles: this.worldLayer,
        path: this.pathLayer,
        "start / goal": this.markerLayer,
      })
      .addTo(this.map);
    this.map.on("click", (e: L.LeafletMouseEvent) => this.handlers.onMapClick?.(this.toLocal(e.latlng)));
  }

  ll(x: number, y: number): L.LatLng {
    if (this.enu) {
      const [lat, lon] = this.enu.toGeodetic(x, y, 0);
      return L.latLng(lat, lon);
    }
    return L.latLng(y, x);
  }

  screenPoint(x: number, y: number): [number, number] {
    const p = this.map.latLngToContainerPoint(this.ll(x, y));
    const r = this.map.getContainer().getBoundingClientRect();
    return [r.left + p.x, r.top + p.y];
  }

  toLocal(ll: L.LatLng): [number, number] {
    if (this.enu) {
      const [x, y] = this.enu.toLocal(ll.lat, ll.lng);
      return [x, y];
    }
    return [ll.lng, ll.lat];
  }

  private drawGrid(bounds: Vec[]): void {
    const key = JSON.stringify(bounds);
    if (key === this.gridKey) return;
    this.gridKey = key;
    this.gridLayer.clearLayers();
    const [[x0, x1], [y0, y1]] = bounds;
    const step = niceStep(Math.max(x1 - x0, y1 - y0), 10);
    const style = { color: "#9aa5b1", weight: 1, opacity: 0.6, interactive: false };
    const label = (x: number, y: number, text: string) =>
      L.marker(this.ll(x, y), {
        interactive: false,
        keyboard: false,
        icon: L.divIcon({ className: "sr-grid-label", html: text, iconSize: [48, 14], iconAnchor: [-2, 14] }),
      }).addTo(this.gridLayer);
    for (let x = Math.ceil(x0 / step) * step; x <= x1 + 1e-9; x += step) {
      L.polyline([this.ll(x, y0), this.ll(x, y1)], style).addTo(this.gridLayer);
      label(x, y0, `${+x.toFixed(6)} m`);
    }
    for (let y = Math.ceil(y0 / step) * step; y <= y1 + 1e-9; y += step) {
      L.polyline([this.ll(x0, y), this.ll(x1, y)], style).addTo(this.gridLayer);
      if (Math.abs(y - y0) > 1e-9) label(x0, y, `${+y.toFixed(6)} m`);
    }
    const frame = [this.ll(x0, y0), this.ll(x1, y0), this.ll(x1, y1), this.ll(x0, y1), this.ll(x0, y0)];
    L.polyline(frame, { color: "#3d4852", weight: 2, interactive: false }).addTo(this.gridLayer);
  }

  render(scene: MapScene): void {
    this.drawGrid(scene.bounds);
    if (!this.fitted) {
      const [[x0, x1], [y0, y1]] = scene.bounds;
      this.map.fitBounds(L.latLngBounds(this.ll(x0, y0), this.ll(x1, y1)), { padding: [20, 20] });
      this.fitted = true;
    }
    this.worldLayer.clearLayers();
    this.threatLayer.clearLayers();
    scene.threats.forEach((t) => {
      const intensity = Math.min(1, Math.max(0.15, (t.intensity ?? 1) / 2));
      L.polygon((footprint(t) ?? []).map(([x, y]) => this.ll(x, y)), {
        color: t.kind === "sam" ? "#c0392b" : "#e67e22",
        weight: 1.5,
        dashArray: "6 4",
        fillOpacity: 0.12 * intensity + 0.05,
        interactive: false,
      }).addTo(this.threatLayer);
    });
    scene.obstacles.forEach((o, i) => {
      const ring = footprint(o);
      if (!ring) return;
      // A slab (an airspace) is drawn with its holes, dashed: it has a floor and a ceiling.
      const slab = o.kind === "slab";
      const rings = [ring, ...(slab ? (o.holes ?? []).map((h) => h.map((v) => [v[0], v[1]] as [number, number])) : [])];
      const layer = L.polygon(rings.map((r) => r.map(([x, y]) => this.ll(x, y))), {
        color: slab ? "#6c3483" : o.kind === "polygon" ? "#7b241c" : "#34495e",
        weight: 1.5,
        dashArray: slab ? "8 4" : undefined,
        fillColor: slab ? "#a569bd" : o.kind === "polygon" ? "#c0392b" : "#5d6d7e",
        fillOpacity: slab ? 0.2 : o.kind === "polygon" ? 0.3 : 0.45,
        bubblingMouseEvents: false,
      });
      layer.on("click", () => this.handlers.onObstacleClick?.(i));
      const what = slab ? `airspace #${i}: ${o.floor?.toFixed(0)} .. ${o.ceiling?.toFixed(0)} m` : `${o.kind} #${i}`;
      layer.bindTooltip(what, { sticky: true });
      layer.addTo(this.worldLayer);
    });
    if (scene.draft.length) {
      L.polyline(scene.draft.map((v) => this.ll(v[0], v[1])), {
        color: "#c0392b",
        dashArray: "4 4",
        interactive: false,
      }).addTo(this.worldLayer);
      scene.draft.forEach((v) =>
        L.circleMarker(this.ll(v[0], v[1]), { radius: 3, color: "#c0392b", interactive: false }).addTo(this.worldLayer),
      );
    }
    this.drawPath(scene.plan);
    this.drawMarkers(scene.start, scene.goal);
  }

  private drawPath(plan: Plan | null): void {
    this.pathLayer.clearLayers();
    this.pathVertexCount = 0;
    if (!plan || !plan.path.length) return;
    // Runs of vertices with the same source, each run one polyline; neighbouring runs
    // share their joining vertex.
    const path = plan.path;
    let runStart = 0;
    let drawn = 0;
    const flush = (end: number) => {
      const pts = path.slice(runStart, end + 1).map((p) => this.ll(p[0], p[1]));
      const src = plan.source[runStart] ?? "";
      const line = L.polyline(pts, { color: sourceColor(src), weight: 3.5, opacity: 0.95, interactive: false });
      line.addTo(this.pathLayer);
      drawn += line.getLatLngs().length - (runStart > 0 ? 1 : 0);
      runStart = end;
    };
    for (let i = 1; i < path.length; i++) {
      if ((plan.source[i] ?? "") !== (plan.source[runStart] ?? "")) flush(i);
    }
    if (path.length === 1) {
      L.circleMarker(this.ll(path[0][0], path[0][1]), { radius: 3, interactive: false }).addTo(this.pathLayer);
      drawn = 1;
    } else if (runStart < path.length - 1) {
      flush(path.length - 1);
    }
    this.pathVertexCount = drawn;
  }

  private drawMarkers(start: Vec, goal: Vec): void {
    this.markerLayer.clearLayers();
    for (const [which, p] of [["start", start], ["goal", goal]] as const) {
      const m = L.marker(this.ll(p[0], p[1]), {
        draggable: this.interactive,
        title: which,
        icon: L.divIcon({ className: `sr-marker sr-${which}`, html: which === "start" ? "S" : "G", iconSize: [24, 24] }),
      });
      m.on("dragend", () => this.handlers.onMoveEndpoint?.(which, this.toLocal(m.getLatLng())));
      m.addTo(this.markerLayer);
    }
  }
}
