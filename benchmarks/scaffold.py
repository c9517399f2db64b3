"""Smart scaffolding: how many temporary blocks, how fast, and whether the build then completes (run by hand).

    python benchmarks/scaffold.py [--robots 4] [--simulate] [--stairs] [--only NAME,...] [--time-limit 10]

For every structure the bottom-up rule refuses (the SMAC authors' blueprints, named smac-*, when
../shared/blueprints exists, the built-ins, and two synthetic ones), and the built-ins the
paper's robot cannot build without help (arch, bridge, tower), it prints the scaffold of each
method: temporary blocks, props (floating parts joined for good), the provable lower bound, the
MILP's status and gap, and the solve time. ``--stairs`` adds stairs for carrying robots.
``--simulate`` also plans and simulates the build with each method but greedy (paper timing,
seed 0) and replays the event log: completed, refused at plan time (the reason), or FAILED.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from smac_opt import structures
from smac_opt.errors import SmacError
from smac_opt.formats import load_structure
from smac_opt.lattice import Structure
from smac_opt.planning import is_achievable, plan_construction
from smac_opt.planning.plan import SCAFFOLD_MARGIN
from smac_opt.navigation.worksite import carry_climb
from smac_opt.planning.scaffold import METHODS, plan_scaffold
from smac_opt.sim import replay, simulate
from smac_opt.site import Site

BLUEPRINTS = Path(__file__).resolve().parents[2] / "shared" / "blueprints"


def refused() -> dict[str, Structure]:
    """Every structure the bottom-up rule refuses that this benchmark knows."""
    out = {}
    manifest = BLUEPRINTS / "manifest.json"
    if manifest.exists():
        for b in json.loads(manifest.read_text())["blueprints"]:
            s = load_structure(str(BLUEPRINTS / b["file"]), up_axis=b["up_axis"])
            if not is_achievable(s):
                out["smac-" + b["name"]] = s
    for name, b in structures.BUILTINS.items():
        s = b.factory()
        if not is_achievable(s) or name in ("arch", "bridge", "tower"):
            out[name] = s
    # a deck two blocks deep hanging under a 3-wide bridge between two towers
    towers = [(x, y, z) for x in (0, 1, 6, 7) for y in range(2) for z in range(4)]
    deck = [(x, y, 3) for x in range(2, 6) for y in range(2)] + [(x, y, z) for x in (3, 4) for y in range(2)
                                                                 for z in (1, 2)]
    out["hanging-deck"] = Structure.from_cells(towers + deck)
    # a ring on four 2 x 2 corner pillars with two lips hanging under its sides
    pillars = [(x, y, z) for x in (0, 1, 6, 7) for y in (0, 1, 6, 7) for z in range(3)]
    ring = [(x, y, 3) for x in range(8) for y in range(8) if x in (0, 7) or y in (0, 7)]
    out["ring-lips"] = Structure.from_cells(pillars + ring + [(3, 0, 2), (4, 7, 2)])
    return out


def row(name: str, s: Structure, method: str, time_limit: float, stairs: bool) -> dict:
    r = {"name": name, "blocks": len(s), "method": method}
    try:
        sc = plan_scaffold(s, method=method, props=True, time_limit=time_limit, name=name,
                           stairs=carry_climb() if stairs else None)
    except SmacError as exc:
        return {**r, "error": str(exc)}
    return {**r, "temporary": len(sc.cells) - len(sc.props), "props": len(sc.props), "bound": sc.lower_bound,
            "status": sc.status, "gap": sc.gap, "solve_s": sc.solve_s, "scaffold": sc}


def build(name: str, s: Structure, sc, robots: int) -> dict:
    t0 = time.perf_counter()
    try:
        site = Site.default(sc.with_structure(s), robots, margin=SCAFFOLD_MARGIN)
        plan = plan_construction(s, site=site, divisions="graph", name=name, scaffold=sc)
    except SmacError as exc:
        return {"outcome": "refused", "reason": str(exc)[:160], "wall_s": time.perf_counter() - t0}
    result = simulate(plan)
    report = replay(result.events)
    return {"outcome": "completed" if result.success else "FAILED", "makespan_h": result.makespan_s / 3600,
            "placed": result.blocks_placed, "required": result.blocks_required,
            "scaffold": f"{result.scaffold_placed}/{result.scaffold_removed}", "replay": report.ok,
            "failure": result.failure, "wall_s": time.perf_counter() - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--simulate", action="store_true")
    ap.add_argument("--only", default="")
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--stairs", action="store_true")
    args = ap.parse_args()
    only = set(filter(None, args.only.split(",")))
    print(f"{'structure':14} {'blocks':>6} {'method':9} {'temp':>4} {'props':>5} {'bound':>5} "
          f"{'status':10} {'gap':>5} {'solve s':>8}")
    for name, s in refused().items():
        if only and name not in only:
            continue
        rows = [row(name, s, m, args.time_limit, args.stairs) for m in METHODS]
        for r in rows:
            if "error" in r:
                print(f"{name:14} {r['blocks']:6d} {r['method']:9} refused: {r['error'][:100]}")
                continue
            gap = "-" if r["gap"] is None else f"{r['gap']:.0%}"
            print(f"{name:14} {r['blocks']:6d} {r['method']:9} {r['temporary']:4d} {r['props']:5d} {r['bound']:5d} "
                  f"{r['status'][:10]:10} {gap:>5} {r['solve_s']:8.3f}")
        for r in rows if args.simulate else ():
            if "scaffold" not in r or r["method"] == "greedy":
                continue
            b = build(name, s, r["scaffold"], args.robots)
            if b["outcome"] == "refused":
                print(f"  {r['method']} x{args.robots} build refused at plan time ({b['wall_s']:.0f} s): {b['reason']}")
            else:
                print(f"  {r['method']} x{args.robots} build {b['outcome']}: {b['placed']}/{b['required']} blocks, "
                      f"{b['makespan_h']:.2f} h, scaffold placed/removed {b['scaffold']}, replay "
                      f"{'clean' if b['replay'] else 'NOT clean'}, {b['wall_s']:.0f} s wall"
                      + (f"; {b['failure']}" if b["failure"] else ""))


if __name__ == "__main__":
    main()
