"""Simulation speed: prints figures, asserts nothing (run by hand).

    python benchmarks/sim.py [--robots 1,2,4] [--timing paper,ompl]
    python benchmarks/sim.py --scale 3176x8[,11324x16]

Pyramid-316 (paper §V) planned and simulated with 1, 2 and 4 robots, with the paper's
40 s-per-step timing and with planned OMPL motions (every step's joint motion planned and
timed). Per run: plan wall time, simulation wall time (Face* and motion planning included;
the part spent in Face* queries and motions is shown on its own), simulated makespan, inching
steps, logged events and SimPy events (every event the engine processed), events per
wall second of simulation (and per wall second outside Face* and motion planning: "w/o nav"),
and the replay checker's verdict on the event log.

``--scale BLOCKSxROBOTS,...``: larger stepped pyramids (the size is rounded to the nearest
pyramid of 2-cell steps: 3176, 5860, 9732, 11324, 17116 ...), paper timing, graph divisions:
plan and simulation wall time, events per second, the replay verdict, peak resident memory
of the process so far, messages per placed block by kind, and per query with its mean hops.
"""

from __future__ import annotations

import argparse
import platform
import resource
import time

from smac_opt import structures
from smac_opt.planning import plan_construction
from smac_opt.sim import SimConfig, Simulation, replay
from smac_opt.site import Site


def counted_run(sim: Simulation):
    """Run ``sim`` counting the SimPy events it processes (one `Environment.step` each)."""
    env, processed = sim.env, [0]
    step = env.step

    def counting_step() -> None:
        processed[0] += 1
        step()

    env.step = counting_step  # instance attribute: Environment.run calls self.step()
    result = sim.run()
    return result, processed[0]


def verdict(result) -> str:
    """The replay checker's verdict on the run's event log alone: "clean" or the first violation."""
    checked = replay(result.events)
    return "clean" if checked.ok else checked.first()


def scale_run(blocks: int, robots: int) -> None:
    """Plan and simulate the stepped pyramid nearest ``blocks`` blocks with ``robots`` robots."""
    steps = min(range(2, 80), key=lambda k: abs(len(structures.pyramid(base=2 * k, steps=k)) - blocks))
    s = structures.pyramid(base=2 * steps, steps=steps)
    t0 = time.perf_counter()
    plan = plan_construction(s, site=Site.default(s, robots), divisions="graph", name="pyramid")
    t1 = time.perf_counter()
    result, simpy_events = counted_run(Simulation(plan, config=SimConfig()))
    t2 = time.perf_counter()
    checked = verdict(result)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB on Linux
    per_block = {k: round(v / max(result.blocks_placed, 1), 1) for k, v in result.messages_by_kind.items()}
    print(f"pyramid-{len(s)} x {robots}: plan {t1 - t0:.1f} s, simulation {t2 - t1:.1f} s "
          f"({len(result.events) / (t2 - t1):.0f} logged events/s, {simpy_events / (t2 - t1):.0f} SimPy events/s) | "
          f"{'complete' if result.success else 'FAILED'} {result.blocks_placed}/{result.blocks_required}, "
          f"makespan {result.makespan_s / 3600:.1f} h, replay {checked} | "
          f"peak RSS {peak:.2f} GiB | messages per placed block {per_block}, per query "
          f"{result.queries['messages_per_query']} over {result.queries['mean_hops']} hops on average", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="1,2,4", help="robot counts, comma-separated")
    parser.add_argument("--timing", default="paper,ompl", help="timings, comma-separated: paper, ompl")
    parser.add_argument("--scale", default="", help="BLOCKSxROBOTS runs, comma-separated, e.g. 3176x8")
    args = parser.parse_args()
    if args.scale:
        for run in args.scale.split(","):
            blocks, robots = (int(v) for v in run.lower().split("x"))
            scale_run(blocks, robots)
        return
    counts = [int(n) for n in args.robots.split(",")]
    timings = [t.strip() for t in args.timing.split(",")]
    pyramid = structures.pyramid()
    print(f"# pyramid-316 simulation speed ({platform.python_implementation()} {platform.python_version()}, "
          f"{platform.machine()})")
    print(f"{'timing':>6} {'robots':>6} | {'plan s':>7} {'sim s':>8} {'nav s':>8} | {'makespan h':>10} {'steps':>6} "
          f"{'done':>5} | {'log ev':>6} {'SimPy ev':>8} {'log ev/s':>8} {'SimPy ev/s':>10} {'w/o nav':>8} | replay")
    for timing in timings:
        for n in counts:
            t0 = time.perf_counter()
            plan = plan_construction(pyramid, site=Site.default(pyramid, n), name="pyramid")
            plan_s = time.perf_counter() - t0
            result, simpy_events = counted_run(Simulation(plan, config=SimConfig(timing=timing)))
            nav_s = result.planner_wall_s - plan.wall_time
            print(f"{timing:>6} {n:>6} | {plan_s:>7.2f} {result.wall_s:>8.2f} {nav_s:>8.2f} | "
                  f"{result.makespan_s / 3600:>10.2f} {result.steps:>6} {result.success!s:>5} | "
                  f"{len(result.events):>6} {simpy_events:>8} {len(result.events) / result.wall_s:>8.0f} "
                  f"{simpy_events / result.wall_s:>10.0f} {simpy_events / max(result.wall_s - nav_s, 1e-9):>8.0f} | "
                  f"{verdict(result)}", flush=True)


if __name__ == "__main__":
    main()
