// The skyroute viewer. Static (`skyroute view`): the embedded plan on a 2D map, in 3D and
// in a report. Interactive (`skyroute serve`): the same, plus dragging start and goal,
// adding / removing obstacles and no-fly polygons, choosing the planner and re-planning
// through POST /api/plan.

import "./style.css";
import { sourceColor, SOURCE_COLORS, STATUS_COLORS } from "./colors";
import { footprint, Map2D } from "./map2d";
import { renderReport } from "./report";
import type { Obstacle, PageData, Plan, ResolvedScenario, ScenarioFile, Threat, Vec } from "./types";
import { View3D, webglAvailable } from "./view3d";

const OSM = "https://tile.openstreetmap.org/{z}/{x}/{y}.png";
const OSM_ATTRIBUTION = "&copy; OpenStreetMap contributors";

/** What tests (and the curious) can read: window.__skyroute. */
interface Hook {
  ready: boolean;
  mode: string;
  planCount: number;
  pathVertices: number;
  plan: Plan | null;
  scenario: ScenarioFile | null;
  lastError: string | null;
  view3d: boolean;
  replan: () => Promise<void>;
  /** Page coordinates (CSS pixels) of a local point on the 2D map. */
  screenPoint: (x: number, y: number) => [number, number];
  /** The ground footprint the map draws for a shape (map2d.ts `footprint`). */
  footprint: (o: Obstacle | Threat) => [number, number][] | null;
}

declare global {
  interface Window {
    __skyroute: Hook;
  }
}

function readData(): PageData {
  const el = document.getElementById("skyroute-data");
  try {
    return el && el.textContent ? (JSON.parse(el.textContent) as PageData) : {};
  } catch {
    return {};
  }
}

function originOf(s: ResolvedScenario | ScenarioFile | null | undefined): Vec | null {
  if (!s) return null;
  const r = s as ResolvedScenario;
  if (Array.isArray(r.geo_origin)) return r.geo_origin;
  if (r.geo && Array.isArray(r.geo.origin)) return r.geo.origin;
  return null;
}

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

class App {
  private readonly data: PageData;
  private readonly interactive: boolean;
  private plan: Plan | null;
  private scenario: ScenarioFile | null;
  private readonly map: Map2D;
  private readonly view3d: View3D | null = null;
  private draft: Vec[] = [];
  private busy = false;
  readonly hook: Hook;

  constructor() {
    this.data = readData();
    this.interactive = this.data.mode === "serve";
    this.plan = this.data.plan ?? null;
    this.scenario = this.data.scenario ?? null;
    const origin = originOf(this.scenario) ?? originOf(this.plan?.scenario);
    const tilesCfg = this.data.tiles === undefined ? OSM : this.data.tiles;
    const tiles = tilesCfg && tilesCfg !== "none" ? tilesCfg : null;
    this.hook = {
      ready: false,
      mode: this.interactive ? "serve" : "static",
      planCount: 0,
      pathVertices: 0,
      plan: null,
      scenario: null,
      lastError: null,
      view3d: false,
      replan: () => this.replan(),
      screenPoint: (x, y) => this.map.screenPoint(x, y),
      footprint: (o) => footprint(o),
    };
    window.__skyroute = this.hook;

    this.map = new Map2D($("map"), origin, tiles, this.data.attribution ?? OSM_ATTRIBUTION, this.interactive, {
      onMoveEndpoint: (which, xy) => this.moveEndpoint(which, xy),
      onMapClick: (xy) => this.mapClick(xy),
      onObstacleClick: (i) => this.obstacleClick(i),
    });
    if (webglAvailable()) {
      this.view3d = new View3D($("view3d"));
      this.hook.view3d = true;
    } else {
      $("view3d").textContent = "3D view: WebGL is not available in this browser.";
      $("view3d").classList.add("no-webgl");
    }
    this.setupTools();
  }

  private setupTools(): void {
    if (!this.interactive) return;
    $("tools").hidden = false;
    const sel = $<HTMLSelectElement>("planner");
    const planners = this.data.planners?.length ? this.data.planners : ["astar"];
    const current = (this.scenario?.planner?.name as string | undefined) ?? this.plan?.planner ?? planners[0];
    for (const p of new Set([...planners, current])) {
      const o = document.createElement("option");
      o.value = o.textContent = p;
      o.selected = p === current;
      sel.appendChild(o);
    }
    $("replan").addEventListener("click", () => void this.replan());
    $<HTMLSelectElement>("tool").addEventListener("change", () => {
      const tool = $<HTMLSelectElement>("tool").value;
      $("finish-polygon").hidden = tool !== "polygon";
      if (tool !== "polygon") this.draft = [];
      this.render();
    });
    $("finish-polygon").addEventListener("click", () => this.finishPolygon());
  }

  private tool(): string {
    return this.interactive ? $<HTMLSelectElement>("tool").value : "pan";
  }

  private say(text: string, error = false): void {
    const m = $("message");
    m.textContent = text;
    m.classList.toggle("error", error);
  }

  private dim(): number {
    return this.scenario?.world.bounds.length ?? this.plan?.scenario?.dim ?? this.plan?.dim ?? 2;
  }

  private changed(): void {
    this.render();
    if ($<HTMLInputElement>("auto").checked) void this.replan();
  }

  private moveEndpoint(which: "start" | "goal", xy: [number, number]): void {
    if (!this.scenario) return;
    const old = this.scenario.mission[which];
    this.scenario.mission[which] = old.length > 2 ? [xy[0], xy[1], old[2]] : [xy[0], xy[1]];
    this.say(`${which} moved to (${xy[0].toFixed(1)}, ${xy[1].toFixed(1)})`);
    this.changed();
  }

  private mapClick(xy: [number, number]): void {
    if (!this.scenario) return;
    const tool = this.tool();
    if (tool === "circle") {
      const r = Number($<HTMLInputElement>("radius").value) || 5;
      const ob: Obstacle = this.dim() === 3 ? { kind: "cylinder", center: [xy[0], xy[1]], radius: r } : { kind: "circle", center: [xy[0], xy[1]], radius: r };
      (this.scenario.world.obstacles ??= []).push(ob);
      this.say(`added ${ob.kind} r = ${r} m at (${xy[0].toFixed(1)}, ${xy[1].toFixed(1)})`);
      this.changed();
    } else if (tool === "polygon") {
      this.draft.push([xy[0], xy[1]]);
      this.say(`no-fly polygon: ${this.draft.length} vertices (finish with the button)`);
      this.render();
    }
  }

  private finishPolygon(): void {
    if (!this.scenario) return;
    if (this.draft.length < 3) {
      this.say("a no-fly polygon needs at least 3 vertices", true);
      return;
    }
    (this.scenario.world.obstacles ??= []).push({ kind: "polygon", vertices: this.draft });
    this.draft = [];
    this.say("added a no-fly polygon");
    this.changed();
  }

  private obstacleClick(i: number): void {
    if (!this.scenario || this.tool() !== "remove") return;
    const [gone] = (this.scenario.world.obstacles ?? []).splice(i, 1);
    this.say(`removed ${gone?.kind ?? "obstacle"} #${i}`);
    this.changed();
  }

  async replan(): Promise<void> {
    if (!this.interactive || !this.scenario || this.busy) return;
    this.busy = true;
    const body: ScenarioFile = JSON.parse(JSON.stringify(this.scenario));
    body.planner = { ...(body.planner ?? {}), name: $<HTMLSelectElement>("planner").value };
    this.say("planning...");
    $("replan").setAttribute("disabled", "");
    try {
      const res = await fetch(this.data.api ?? "api/plan", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify(body),
      });
      const json = await res.json().catch(() => ({ error: `HTTP ${res.status}` }));
      if (!res.ok) {
        this.hook.lastError = String(json.error ?? `HTTP ${res.status}`);
        this.say(this.hook.lastError, true);
      } else {
        this.plan = json as Plan;
        this.hook.lastError = null;
        this.say(`planned: ${this.plan.status}, ${this.plan.path.length} vertices`);
        this.render();
      }
    } catch (e) {
      this.hook.lastError = String(e);
      this.say(this.hook.lastError, true);
    } finally {
      this.busy = false;
      $("replan").removeAttribute("disabled");
      this.hook.planCount += 1;
    }
  }

  render(): void {
    const rs = this.plan?.scenario;
    const sc = this.scenario;
    const bounds: Vec[] = sc?.world.bounds ?? rs?.bounds ?? pathBounds(this.plan?.path ?? []);
    const obstacles: Obstacle[] = sc ? (sc.world.obstacles ?? []) : (rs?.obstacles ?? []);
    const threats: Threat[] = sc ? (sc.world.threats ?? []) : (rs?.threats ?? []);
    const path = this.plan?.path ?? [];
    const start = sc?.mission.start ?? rs?.start ?? path[0] ?? [0, 0];
    const goal = sc?.mission.goal ?? rs?.goal ?? path[path.length - 1] ?? [0, 0];
    this.map.render({ bounds, obstacles, threats, start, goal, plan: this.plan, draft: this.draft });
    this.view3d?.render(bounds, this.dim(), obstacles, threats, this.plan, start, goal);
    $("title").textContent = sc?.name ?? rs?.name ?? "";
    const badge = $("status-badge");
    badge.textContent = this.plan ? this.plan.status : "no plan";
    badge.style.background = this.plan ? (STATUS_COLORS[this.plan.status] ?? "#666") : "#999";
    renderReport($("report"), this.plan, legend());
    const mapEl = $("map");
    mapEl.dataset.pathVertices = String(this.map.pathVertexCount);
    mapEl.dataset.status = this.plan?.status ?? "";
    this.hook.pathVertices = this.map.pathVertexCount;
    this.hook.plan = this.plan;
    this.hook.scenario = this.scenario;
  }

  async start(): Promise<void> {
    this.render();
    if (this.interactive && !this.plan && this.scenario) await this.replan();
    this.hook.ready = true;
    document.body.dataset.ready = "true";
  }
}

/** The world bounds of a plan without a scenario (a bare grid): its path's box, padded. */
function pathBounds(path: Vec[]): Vec[] {
  if (!path.length) return [[0, 10], [0, 10]];
  const dims = path[0].length > 2 ? 3 : 2;
  return Array.from({ length: dims }, (_, k) => {
    const lo = Math.min(...path.map((p) => p[k])), hi = Math.max(...path.map((p) => p[k]));
    const pad = Math.max(1, 0.1 * (hi - lo));
    return [lo - pad, hi + pad];
  });
}

function legend(): string {
  return Object.keys(SOURCE_COLORS)
    .map((s) => `<span class="swatch" style="background:${sourceColor(s)}"></span>${s}`)
    .join(" ");
}

void new App().start();
