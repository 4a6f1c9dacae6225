// The plan report: status, planner, length, costs, the constraints table, statistics and
// events.

import type { Plan } from "./types";

const esc = (s: unknown) =>
  String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c] as string);

function num(v: unknown, digits = 3): string {
  if (typeof v !== "number" || !isFinite(v)) return esc(v ?? "");
  if (Number.isInteger(v)) return String(v);
  return Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(3) : v.toFixed(digits);
}

function table(rows: [string, string][], id: string): string {
  return `<table id="${id}">${rows.map(([k, v]) => `<tr><th>${esc(k)}</th><td>${v}</td></tr>`).join("")}</table>`;
}

export function renderReport(el: HTMLElement, plan: Plan | null, legend: string): void {
  if (!plan) {
    el.innerHTML = "<h2>Report</h2><p>No plan yet.</p>";
    el.dataset.status = "";
    return;
  }
  const cost = plan.cost ?? {};
  const stats = plan.stats ?? {};
  const cons = plan.constraints ?? [];
  const events = plan.events ?? [];
  const summary = table(
    [
      ["status", `<span class="status status-${esc(plan.status)}">${esc(plan.status)}</span>`],
      ["planner", esc(plan.planner)],
      ["vertices", String(plan.path.length)],
      ["length", `${num(plan.length)} m`],
    ],
    "report-summary",
  );
  const costs = table(
    Object.entries(cost).map(([k, v]) => [k, num(v, 4)]),
    "report-cost",
  );
  const consTable = cons.length
    ? `<table id="report-constraints"><tr><th>constraint</th><th>limit</th><th>value</th><th>ok</th></tr>${cons
        .map(
          (c) =>
            `<tr class="${c.ok ? "ok" : "fail"}"><td>${esc(c.name)}</td><td>${num(c.limit)}</td><td>${num(c.value)}</td><td>${c.ok ? "yes" : "NO"}</td></tr>`,
        )
        .join("")}</table>`
    : "<p>No constraints set.</p>";
  const statsTable = table(
    Object.entries(stats).map(([k, v]) => [k, num(v, 4)]),
    "report-stats",
  );
  const ev = events.length
    ? `<ol id="report-events">${events
        .slice(0, 30)
        .map((e) => `<li>step ${esc(e.step)}: ${esc(e.kind)}${e.criterion ? ` (${esc(e.criterion)})` : ""}${e.detail ? ` ${esc(e.detail)}` : ""}</li>`)
        .join("")}${events.length > 30 ? `<li>... ${events.length - 30} more</li>` : ""}</ol>`
    : "<p>No events.</p>";
  el.innerHTML =
    `<h2>Report</h2>${summary}<h3>Cost</h3>${costs}<h3>Constraints</h3>${consTable}` +
    `<h3>Statistics</h3>${statsTable}<h3>Events</h3>${ev}<h3>Path sources</h3><p class="legend">${legend}</p>`;
  el.dataset.status = plan.status;
  el.dataset.length = String(plan.length);
  el.dataset.vertices = String(plan.path.length);
}
