"""What radar masking by the terrain costs the planners (issue #10, section 3): each
planner on the same world with the radar masked and unmasked, in one run, so the times
compare (a ratio, not an absolute speed: the machine's load varies).

Worlds: ``ridge`` (400 m x 400 m at 10 m, a 70 m ridge west of a radar, the world of
``tests/test_places_masking.py``) and ``sf-combined`` (the shipped scenario: SRTM terrain,
buildings, airspaces; planned at 20 m over a 10 m DEM).

    python -m skyroute.bench.masking_bench [--planners astar,theta_star] [--repeat 3]

Prints a table and, with ``--json``, the numbers as JSON. A benchmark, not a timed test.

>>> main(["--worlds", "ridge", "--planners", "astar", "--quiet"])
0
"""

from __future__ import annotations

import argparse
import json
import re
import time
from typing import Any

import numpy as np

import skyroute


def ridge_scenario(masking: bool, planner: str) -> skyroute.Scenario:
    """The ridge world (see the module doc), the radar masked or not."""
    n, res = 41, 10.0
    x = np.arange(n) * res
    gx, gy = np.meshgrid(x, x, indexing="ij")
    along = np.clip(np.minimum(gy - 60, 340 - gy) / 40, 0, 1)
    h = np.round(70.0 * np.exp(-(((gx - 120) / 18) ** 2)) * along, 3)
    threat: dict[str, Any] = {"kind": "radar", "center": [185, 200], "radius": 260}
    if masking:
        threat.update(masking=True, mast_height=10.0)
    return skyroute.Scenario.from_dict(
        {
            "name": "ridge",
            "world": {
                "bounds": [[0, 400], [0, 400], [0, 120]],
                "resolution": res,
                "terrain": {"heights": h.tolist(), "resolution": res},
                "threats": [threat],
            },
            "mission": {"start": [200, 10, 15], "goal": [200, 390, 15]},
            "constraints": {"h_min": 5.0, "h_max": 110.0},
            "cost": {"w_threat": 0.8, "w_fuel": 0.2},
            "planner": {"name": planner},
        }
    )


def combined_scenario(masking: bool, planner: str) -> skyroute.Scenario:
    """``sf-combined``, the radar masked (as shipped) or not."""
    path = skyroute.scenario_path("sf-combined")
    text = path.read_text(encoding="utf-8")
    if not masking:
        text = re.sub(r"^(masking|mast_height) = .*\n", "", text, flags=re.M)
    text = re.sub(r'^name = "astar"$', f'name = "{planner}"', text, flags=re.M)
    return skyroute.loads_scenario(text, base_dir=path.parent)


WORLDS = {"ridge": ridge_scenario, "sf-combined": combined_scenario}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m skyroute.bench.masking_bench")
    ap.add_argument("--worlds", default="ridge,sf-combined")
    ap.add_argument("--planners", default="astar,theta_star")
    ap.add_argument("--repeat", type=int, default=1, help="runs per case (the best is kept)")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON too")
    ap.add_argument("--quiet", action="store_true", help="print nothing (for the doctest)")
    a = ap.parse_args(argv)
    rows = []
    for world in a.worlds.split(","):
        for planner in a.planners.split(","):
            row: dict[str, Any] = {"world": world, "planner": planner}
            for masking in (False, True):
                scn = WORLDS[world](masking, planner)
                best, plan = float("inf"), None
                for _ in range(max(1, a.repeat)):
                    t0 = time.perf_counter()
                    plan = skyroute.plan(scn)
                    best = min(best, time.perf_counter() - t0)
                assert plan is not None
                key = "masked" if masking else "plain"
                row[f"{key}_s"] = best
                row[f"{key}_status"] = plan.status
                row[f"{key}_exposure"] = plan.cost["threat"]
            row["ratio"] = row["masked_s"] / row["plain_s"]
            rows.append(row)
    if not a.quiet:
        print(f"{'world':12} {'planner':11} {'plain s':>8} {'masked s':>9} {'ratio':>6}  exposure")
        for r in rows:
            print(
                f"{r['world']:12} {r['planner']:11} {r['plain_s']:8.3f} {r['masked_s']:9.3f} "
                f"{r['ratio']:6.1f}  {r['plain_exposure']:.1f} (unmasked world) -> "
                f"{r['masked_exposure']:.1f} (masked)"
            )
        if a.json:
            print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
