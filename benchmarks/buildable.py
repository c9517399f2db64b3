"""Every block accounted for: what gets built, checked by replaying each run's log (run by hand).

    python benchmarks/buildable.py table [--robots 1,2,4,8] [--faults step=0.2,loss=0.05] [--stop]
                                         [--links paper|smac_code] [--only NAME,...] [--no-repair]
                                         [--from-rung RUNG]
    python benchmarks/buildable.py corpus [--n 200] [--robots 2]
    python benchmarks/buildable.py pyramid

``table``: the SMAC authors' blueprints (when ../shared/blueprints exists) and every built-in,
planned and simulated with each robot count (paper timing, seed 0). A plan that is refused is
planned again with temporary blocks (stairs, falsework: `smac_opt.planning.repair`; the row
names the rung). A run either completes or the plan is refused before anything is simulated
(the reason is shown); a run that starts and stops half-built is a FAILED row. ``--stop`` stops robot 0 at a third of the fault-free makespan.
``corpus``: the seeded random corpus (`smac_opt.corpus`): completed / refused at plan time
(by reason) / failed. ``pyramid``: pyramid-316 with 1-4 robots. Every simulated run is replayed
from its event log alone (`smac_opt.sim.replay`); ``replay`` says whether it came out clean.
``--jobs`` runs that many structures at once (processes).
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from smac_opt import InchwormGeometry, structures
from smac_opt.errors import SmacError
from smac_opt.planning import is_achievable, plan_construction
from smac_opt.planning.repair import RUNGS, plan_repaired
from smac_opt.sim import Faults, replay, simulate
from smac_opt.site import Site

BLUEPRINTS = Path(__file__).resolve().parents[2] / "shared" / "blueprints"


def run_one(name: str, structure, robots: int, faults: str | None = None, stop_fraction: float | None = None,
            links: str = "paper", repair: bool = True, from_rung: str = "none") -> dict:
    """Plan and simulate once (``links``: "paper" or "smac_code"; ``repair``: a refused plan is
    planned again with temporary blocks, `planning.repair`, climbing its ladder from
    ``from_rung``); a dict row for the tables."""
    row = {"name": name, "blocks": len(structure), "robots": robots, "rung": "none", "temporary": 0}
    t0 = time.perf_counter()
    geometry = getattr(InchwormGeometry, links)()
    try:
        if repair:
            repaired = plan_repaired(structure, robots, divisions="graph", name=name, geometry=geometry,
                                     rungs=RUNGS[RUNGS.index(from_rung):])
            plan = repaired.plan
            row.update(rung=repaired.rung, temporary=0 if repaired.scaffold is None else len(repaired.scaffold.cells))
        else:
            plan = plan_construction(structure, site=Site.default(structure, robots), divisions="graph", name=name,
                                     geometry=geometry)
    except SmacError as exc:
        return {**row, "outcome": "refused", "reason": str(exc), "wall_s": time.perf_counter() - t0}
    spec = Faults.parse(faults)
    if stop_fraction is not None:
        free = simulate(plan, geometry)
        spec = Faults(spec.step_failure, spec.message_loss, ((0, stop_fraction * free.makespan_s),))
    result = simulate(plan, geometry, faults=spec)
    report = replay(result.events)
    return {**row, "outcome": "completed" if result.success else "FAILED", "placed": result.blocks_placed,
            "required": result.blocks_required, "makespan_h": result.makespan_s / 3600, "steps": result.steps,
            "failure": result.failure, "replay": report.ok, "replay_first": report.first(),
            "wall_s": time.perf_counter() - t0}


def named_structures() -> list[tuple[str, object]]:
    out = []
    if (BLUEPRINTS / "manifest.json").is_file():
        from smac_opt.formats import read_npy

        for e in json.loads((BLUEPRINTS / "manifest.json").read_text())["blueprints"]:
            s = read_npy(BLUEPRINTS / e["file"], up_axis=e["up_axis"])
            if is_achievable(s):
                out.append((e["name"], s))
    out += [(name, structures.get(name)) for name in structures.BUILTINS if is_achievable(structures.get(name))]
    return out


def _row_text(r: dict) -> str:
    if r["outcome"] == "refused":
        return f"{r['name']:>16} {r['blocks']:>5} {r['robots']:>3}  refused at plan time: {_reason(r['reason'])}"
    repair = "" if r["rung"] == "none" else f"  with {r['rung']} ({r['temporary']} temporary)"
    return (f"{r['name']:>16} {r['blocks']:>5} {r['robots']:>3}  {r['outcome']:<9} {r['placed']:>5}/{r['required']:<5}"
            f" {r['makespan_h']:>7.1f} h {r['wall_s']:>7.1f} s  replay {'clean' if r['replay'] else r['replay_first']}"
            + repair
            + (f"  ({r['failure']})" if r["failure"] else ""))


def _reason(text: str) -> str:
    """The kind of refusal: the first reason after the block, shortened."""
    m = re.search(r"\((?:\d+x )?((?:grip|walk)[^;)]*)", text)
    why = m.group(1) if m else text
    why = re.sub(r"from \S+ to \S+", "", why)
    return f"{text.split(':')[0][:60]}: {why[:90]}"


def _jobs(fn, args: list[tuple], jobs: int):
    """The rows of ``fn`` over ``args``, in order, each as soon as it is done."""
    if jobs <= 1:
        yield from (fn(*a) for a in args)
        return
    with ProcessPoolExecutor(jobs) as pool:
        yield from pool.map(fn, *zip(*args))


def table(robot_counts: list[int], faults: str | None, stop: bool, jobs: int, links: str, only: str | None,
          repair: bool = True, from_rung: str = "none") -> None:
    print(f"# blueprints and built-ins x robots {robot_counts}, {links} links, faults {faults or 'none'}"
          f"{', robot 0 stops at 1/3 of the run' if stop else ''} - Python {platform.python_version()}")
    print(f"{'structure':>16} {'blocks':>5} {'n':>3}  outcome   placed/req  makespan     wall")
    names = None if only is None else set(only.split(","))
    args = [(name, s, n, faults, 1 / 3 if stop and n > 1 else None, links, repair, from_rung)
            for name, s in named_structures()
            for n in robot_counts if names is None or name in names]
    for r in _jobs(run_one, args, jobs):
        print(_row_text(r), flush=True)


def corpus_run(n: int, robots: int, jobs: int) -> None:
    from smac_opt.corpus import corpus

    items = corpus(n, seed=0)
    t0 = time.perf_counter()
    rows = []
    for r in _jobs(run_one, [(name, s, robots) for name, s in items], jobs):   # each row as it is done:
        print(_row_text(r), flush=True)                                       # a cut-short run keeps them
        rows.append(r)
    outcomes = Counter(r["outcome"] for r in rows)
    reasons = Counter(_kind_of_refusal(r["reason"]) for r in rows if r["outcome"] == "refused")
    print(f"# corpus({n}, seed=0), {robots} robots: {time.perf_counter() - t0:.0f} s wall")
    print(f"completed {outcomes['completed']}, refused at plan time {outcomes['refused']}, "
          f"failed in simulation {outcomes['FAILED']}")
    for why, k in reasons.most_common():
        print(f"  refused: {k:>4} x {why}")
    dirty = [r for r in rows if r["outcome"] != "refused" and not r["replay"]]
    print(f"replays not clean: {len(dirty)}")
    by_kind: dict = {}
    for r in rows:
        by_kind.setdefault(r["name"].rsplit("-", 1)[0], Counter())[r["outcome"]] += 1
    for kind, c in by_kind.items():
        print(f"  {kind:>10}: completed {c['completed']:>3}  refused {c['refused']:>3}  failed {c['FAILED']:>3}")
    for r in rows:
        if r["outcome"] == "FAILED":
            print("  FAILED", _row_text(r))


def _kind_of_refusal(text: str) -> str:
    if "no carrying route" in text:
        return "no carrying route (a climb higher than a robot carries a block)"
    if "out_of_reach" in text or "outside_leg_plane" in text:
        return "no stance grips the block (out of reach / outside the leg plane)"
    if "collision" in text:
        return "every grip collides"
    if "no path" in text:
        return "no walk to a gripping stance"
    return text[:80]


def pyramid(jobs: int) -> None:
    s = structures.pyramid()
    print("# pyramid-316, paper timing, seed 0 (honest carrying)")
    for r in _jobs(run_one, [("pyramid", s, n) for n in (1, 2, 3, 4)], jobs):
        print(_row_text(r) + f"  steps {r.get('steps')}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("table", "corpus", "pyramid"))
    parser.add_argument("--robots", default="1,2,4,8")
    parser.add_argument("--faults", default=None)
    parser.add_argument("--stop", action="store_true")
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--links", choices=("paper", "smac_code"), default="paper")
    parser.add_argument("--only", default=None, help="structure names, comma-separated")
    parser.add_argument("--no-repair", action="store_true", help="refuse instead of planning with temporary blocks")
    parser.add_argument("--from-rung", choices=RUNGS, default="none",
                        help="climb the repair ladder from this rung (the cheaper ones known to be refused)")
    a = parser.parse_args()
    counts = [int(v) for v in a.robots.split(",")]
    if a.what == "table":
        table(counts, a.faults, a.stop, a.jobs, a.links, a.only, not a.no_repair, a.from_rung)
    elif a.what == "corpus":
        corpus_run(a.n, counts[0], a.jobs)
    else:
        pyramid(a.jobs)


if __name__ == "__main__":
    main()
