"""Fault scenarios on pyramid-316 with 4 robots: each completes with a clean ledger (run by hand).

    python benchmarks/faults.py [--structure pyramid] [--robots 4] [--seed 0]

Scenarios (issue "Hardening", item 3), each against the fault-free run of the same plan:
5 % of the blocks going offline, each at a uniform random time between its placement and the
end of the fault-free run (the neighbours' heartbeats detect each one; a block nothing is set
against yet is replaced: a robot takes it out, hands it to the operator at the feed and sets a
fresh block in; one built upon keeps its place, messages route around it, and a robot anchored
where no route reaches the home block goes on without the update); one robot stopping while
it holds a block (the operator takes the block and feeds it again, another robot takes over);
20 % of carrying steps failing (repeated); 10 % of messages lost (resent); and all of them at
once. Every run is replayed from its event log alone (`smac_opt.sim.replay`).
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from smac_opt import structures
from smac_opt.planning import plan_construction
from smac_opt.sim import Faults, replay, simulate
from smac_opt.site import Site


def scenarios(structure, free, robot: int, seed: int) -> dict[str, Faults]:
    """The named fault sets; the stop falls inside a pick of ``robot`` a third of the way in."""
    picks = [e for e in free.events if e["event"] == "picked" and e["robot"] == robot]
    pick = picks[len(picks) // 3]
    stop = Faults(robot_stops=((robot, (pick["start"] + pick["t"]) / 2),))
    offline = Faults().with_offline(structure.cells, 0.05, free.makespan_s, np.random.default_rng(seed),
                                    after={tuple(e["cell"]): e["t"] for e in free.events if e["event"] == "placed"})
    every = Faults(0.2, 0.1, stop.robot_stops, offline.block_offline)
    return {"none": Faults(), "5% blocks offline": offline, "robot stops carrying": stop,
            "20% step failure": Faults(step_failure=0.2), "10% message loss": Faults(message_loss=0.1),
            "all of them": every}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--structure", default="pyramid")
    parser.add_argument("--robots", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    a = parser.parse_args()
    s = structures.get(a.structure)
    plan = plan_construction(s, site=Site.default(s, a.robots), divisions="graph", name=a.structure)
    free = simulate(plan)
    print(f"# {a.structure}-{len(s)}, {a.robots} robots, paper timing, seed {a.seed} - Python {platform.python_version()}")
    print(f"{'scenario':>22} {'outcome':>9} {'placed':>9} {'makespan':>9} {'vs free':>8} {'offline':>7} "
          f"{'detected':>8} {'replaced':>8} {'kept':>4} {'recovered':>9} {'replay':>6} {'wall':>6}")
    for name, faults in scenarios(s, free, 1, a.seed).items():
        t0 = time.perf_counter()
        r = free if name == "none" else simulate(plan, faults=faults)
        wall = time.perf_counter() - t0
        count = {k: sum(1 for e in r.events if e["event"] == k)
                 for k in ("block-offline", "block-failure-detected", "removed", "failed-block-kept")}
        recovered = sum(1 for e in r.events if e["event"] == "robot-stopped" and e.get("recovered") is not None)
        rep = replay(r.events)
        print(f"{name:>22} {'completed' if r.success else 'FAILED':>9} {r.blocks_placed:>4}/{r.blocks_required:<4} "
              f"{r.makespan_s / 3600:>7.1f} h {100 * (r.makespan_s / free.makespan_s - 1):>+7.0f}% "
              f"{count['block-offline']:>7} {count['block-failure-detected']:>8} {count['removed']:>8} "
              f"{count['failed-block-kept']:>4} {recovered:>9} "
              f"{'clean' if rep.ok else 'DIRTY':>6} {wall:>5.1f}s" + (f"  ({r.failure})" if r.failure else ""),
              flush=True)


if __name__ == "__main__":
    main()
