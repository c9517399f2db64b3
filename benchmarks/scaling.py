"""Throughput: more robots build faster? Prints figures, asserts nothing (run by hand).

    python benchmarks/scaling.py                                  # pyramid-316, 1-4,8,16 robots, corner and sides
    python benchmarks/scaling.py --robots 1,2,4,8 --out scaling/  # resumable: a rerun reuses finished runs
    python benchmarks/scaling.py --structure plane --feeds corner --feeds "5,-1;-1,5" --seeds 3
    python benchmarks/scaling.py --scheduler tcp://10.0.0.5:8786  # on a running dask cluster

Issue 13's table, through the same sweep as `smac study scalability` (`smac_opt.sim.sweep`): for
each feed configuration, the makespan (simulated hours, mean over the seeds) per robot count, the
speed-up over the fewest robots beside the ideal, the summary's lower bound (``lower_bound_s``)
and the ratio of the makespan to it, and the busiest robot's busy fraction (Move + Build + Ferry
over the makespan). Only runs that completed *and* whose event log replayed clean count (a run
that did not is shown as FAILED with its reason, and left out of the means). Then the speed-up
1 -> 4 per feed configuration and whether 8 robots are slower than 4, beside the issue's targets
for pyramid-316 (one feed: 1 -> 4 >= 2.8x, makespan <= 1.5x the lower bound, 8 never slower than
4; a feed on each side: 1 -> 4 >= 3.6x).
"""

from __future__ import annotations

import argparse
import logging
import math
import platform
import time

from smac_opt.cli.study import parse_robot_counts
from smac_opt.sim import SimConfig
from smac_opt.sim.sweep import feed_config, speedups, sweep

TARGETS = {"corner": 2.8, "sides": 3.6}
"""Issue 13's pyramid-316 targets for the speed-up 1 -> 4, by feed configuration."""
LOWER_BOUND_TARGET = 1.5
"""... and the makespan at most this many times the lower bound (one feed)."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--structure", action="append", help="built-in name or file; repeat for several (default pyramid)")
    ap.add_argument("--robots", default="1-4,8,16", help="robot counts, e.g. 1-4,8,16 (default)")
    ap.add_argument("--feeds", action="append", help="feed configuration (corner, sides, X,Y, parts joined by ';'); "
                                                     "repeat for several (default corner and sides)")
    ap.add_argument("--seeds", type=int, default=1, help="seeds per point, from --seed (default 1)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--claim", default="auction", help="auction (paper) or optimal")
    ap.add_argument("--feeding", default="brigade", help="brigade (paper) or lean (planning.plan.FEEDING)")
    ap.add_argument("--timing", default="paper", help="paper (40 s per step) or ompl")
    ap.add_argument("--out", help="folder to keep each run in (a rerun reuses them) and the table")
    ap.add_argument("--workers", type=int, help="local cluster workers (0: in this process); default one per core")
    ap.add_argument("--scheduler", help="address of a running dask scheduler instead of a local cluster")
    ap.add_argument("--fresh", action="store_true", help="run every run again, even those stored in --out")
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")

    names = args.structure or ["pyramid"]
    feeds = [feed_config(f, "--feeds").label for f in (args.feeds or ["corner", "sides"])]
    counts = parse_robot_counts(args.robots)
    t0 = time.perf_counter()
    result = sweep(names, robots=counts, feeds=feeds, seeds=args.seeds,
                   claim=args.claim, feeding=args.feeding, config=SimConfig(timing=args.timing, seed=args.seed),
                   out=args.out, client=args.scheduler, workers=args.workers, fresh=args.fresh)
    wall = time.perf_counter() - t0
    table = result.table()
    print(f"{len(table)} runs ({result.reused} reused, {result.ran} ran"
          + (f" on {result.engine}" if result.ran else "") + f") in {wall:.0f} s wall; "
          f"{args.claim} claims, {args.feeding} feeding, {args.timing} timing, "
          f"seeds {args.seed}..{args.seed + args.seeds - 1}; "
          f"python {platform.python_version()} on {platform.machine()}")
    sp = speedups(table)
    for name in dict.fromkeys(table["structure"]):
        blocks = int(table.loc[table["structure"] == name, "blocks"].iloc[0])
        print(f"\n{name} ({blocks} blocks)")
        header = f"{'feeds':<12} {'':<12}" + "".join(f"{n:>8}" for n in counts)
        print(header)
        print("-" * len(header))
        for feed in feeds:
            rows = sp[(sp["structure"] == name) & (sp["feeds"] == feed)].set_index("robots")

            def line(label: str, values, first: str = "") -> str:
                return f"{first:<12} {label:<12}" + "".join(f"{v:>8}" for v in values)

            def cell(n: int, column: str, fmt: str, scale: float = 1.0) -> str:
                if rows.loc[n, "completed"] == 0:
                    return "FAILED"
                v = rows.loc[n, column]
                return "-" if not math.isfinite(v) else format(v * scale, fmt)

            print(line("makespan h", [cell(n, "makespan_s", ".2f", 1 / 3600) for n in counts], feed))
            print(line("speed-up", [cell(n, "speedup", ".2f") for n in counts]))
            print(line("ideal", [f"{rows.loc[n, 'ideal']:.3g}" for n in counts]))
            print(line("bound h", [cell(n, "lower_bound_s", ".2f", 1 / 3600) for n in counts]))
            print(line("x bound", [cell(n, "ratio_to_lower_bound", ".2f") for n in counts]))
            if "lower_bound_binding" in table:  # which term of the bound binds (work, feed, critical path)
                runs = table[(table["structure"] == name) & (table["feeds"] == feed) & table["success"]]
                print(line("bound by", [",".join(sorted(set(runs.loc[runs["robots"] == n, "lower_bound_binding"])))
                                        or "-" for n in counts]))
            print(line("busiest", [cell(n, "busy_max", ".0%") for n in counts]))
        print()
        pyramid = name.startswith("pyramid") and blocks == 316
        for feed in feeds:
            rows = sp[(sp["structure"] == name) & (sp["feeds"] == feed)].set_index("robots")
            done = rows[rows["completed"] > 0]
            notes = []
            if {1, 4} <= set(done.index):
                s = done.loc[1, "makespan_s"] / done.loc[4, "makespan_s"]
                target = TARGETS.get(feed) if pyramid else None
                notes.append(f"speed-up 1 -> 4 {s:.2f}x" + (f" (target >= {target}x: {'met' if s >= target else 'NOT met'})"
                                                            if target else ""))
            if {4, 8} <= set(done.index):
                slower = done.loc[8, "makespan_s"] > done.loc[4, "makespan_s"]
                notes.append(f"8 robots {'SLOWER' if slower else 'not slower'} than 4 "
                             f"({done.loc[8, 'makespan_s'] / 3600:.2f} h against {done.loc[4, 'makespan_s'] / 3600:.2f} h)")
            if pyramid and feed == "corner" and len(done):
                worst = done["ratio_to_lower_bound"].max()
                notes.append(f"largest makespan / lower bound {worst:.2f} (target <= {LOWER_BOUND_TARGET}: "
                             f"{'met' if worst <= LOWER_BOUND_TARGET else 'NOT met'})")
            print(f"{feed}: " + ("; ".join(notes) if notes else "nothing to compare"))
    failed = table[~table["success"]]
    for _, r in failed.iterrows():
        print(f"FAILED {r['structure']}, {r['robots']} robots, feeds {r['feeds']}, seed {r['seed']}, "
              f"at {r['stage']}: {r['failure'][:300]}")
    if args.out:
        print(f"\ntable: {args.out}/sweep.csv, {args.out}/sweep.parquet; runs in {args.out}/runs")


if __name__ == "__main__":
    main()
