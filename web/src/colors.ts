// One colour per path source (which planner produced a vertex) and per status.

export const SOURCE_COLORS: Record<string, string> = {
  apf: "#1f6fd1",
  astar: "#1a9e4b",
  theta_star: "#0f9b9b",
  smooth: "#8e44ad",
  approach: "#e67e22",
};

export function sourceColor(s: string): string {
  return SOURCE_COLORS[s] ?? "#444444";
}

export const STATUS_COLORS: Record<string, string> = {
  exact: "#1a9e4b",
  approximate: "#c9a400",
  local_minimum: "#e67e22",
  timeout: "#e67e22",
  infeasible: "#c0392b",
  constraint_violated: "#c0392b",
  collision: "#c0392b",
};
