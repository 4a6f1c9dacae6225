// The shapes of the plan JSON (shared/spec/scenario.md) and of the resolved scenario that
// Plan.to_dict() adds under "scenario" (docs/architecture.md, Plan JSON).

export type Vec = number[];

export interface Obstacle {
  kind: string; // circle | sphere | hemisphere | cylinder | box | polygon | slab
  center?: Vec;
  radius?: number;
  height?: number;
  min?: Vec;
  max?: Vec;
  vertices?: Vec[];
  holes?: Vec[][]; // slab: rings cut out of its polygon
  floor?: number; // slab: the airspace's floor and ceiling (local z)
  ceiling?: number;
}

export interface Threat {
  kind: string; // radar | sam
  center: Vec;
  radius: number;
  intensity?: number;
  r50?: number | null;
  band?: number | null;
  masking?: boolean; // masked by the terrain, its antenna mast_height above the ground
  mast_height?: number;
}

export interface ResolvedScenario {
  name?: string;
  dim: number;
  bounds: Vec[];
  start: Vec;
  goal: Vec;
  obstacles?: Obstacle[];
  threats?: Threat[];
  geo_origin?: Vec | null;
  geo?: { origin?: Vec } | null;
  [key: string]: unknown;
}

export interface Constraint {
  name: string;
  limit: number;
  value: number;
  ok: boolean;
}

export interface PlanEvent {
  step: number;
  kind: string;
  criterion?: string;
  position?: Vec;
  detail?: string;
}

export interface Plan {
  status: string;
  planner: string;
  dim?: number;
  path: Vec[];
  source: string[];
  length: number;
  cost?: Record<string, number>;
  constraints?: Constraint[];
  stats?: Record<string, number>;
  events?: PlanEvent[];
  scenario?: ResolvedScenario;
}

/** The scenario-file structure (what POST /api/plan takes). */
export interface ScenarioFile {
  name?: string;
  world: { bounds: Vec[]; obstacles?: Obstacle[]; threats?: Threat[]; [key: string]: unknown };
  mission: { start: Vec; goal: Vec; [key: string]: unknown };
  planner?: { name?: string; [key: string]: unknown };
  geo?: { origin: Vec };
  [key: string]: unknown;
}

/** What the page is given in its #skyroute-data script. */
export interface PageData {
  mode?: "static" | "serve";
  plan?: Plan | null;
  scenario?: ScenarioFile | null;
  tiles?: string | null; // a {z}/{x}/{y} URL template; null or "" or "none": no tiles
  attribution?: string;
  planners?: string[];
  api?: string;
}
