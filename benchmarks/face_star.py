"""Face* and motion-planning speed: prints figures, asserts nothing (run by hand).

    python benchmarks/face_star.py [--queries N] [--seed S] [--only NAME,...]

For each structure: Face* queries between random standable faces (seeded),
queries per second and p50/p95/p99 latency (footsteps only, no motions),
first cold (every step check new) and then the same queries again warm (the
step checks cached, so the figure is the search itself); then on the
pyramid, a traverse with full motions: ms per novel OMPL transition and the
hit rates of the step-check and motion caches.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from smac_opt import structures
from smac_opt.errors import NoPathError
from smac_opt.kinematics import Foot, reachability_map
from smac_opt.lattice import Direction, Face
from smac_opt.navigation import FaceStar, Navigator
from smac_opt.navigation.steps import clear_step_caches

STRUCTURES = {
    "plane 10x10": lambda: structures.plane(10, 10),
    "pyramid-316": structures.pyramid,
    "hollow cube 20^3": lambda: structures.cube(20, hollow=True),
    "pyramid-11324": lambda: structures.pyramid(base=38, steps=19),
    "pyramid-17116": lambda: structures.pyramid(base=44, steps=22),
}


def queries(name: str, n: int, rng: np.random.Generator) -> None:
    s = STRUCTURES[name]()
    clear_step_caches()     # cold: no step checked before, on another structure either
    t0 = time.perf_counter()
    fs = FaceStar(s)
    build = time.perf_counter() - t0
    # where a robot walks: upward faces open to the sky (the inside of a closed shell is unreachable,
    # and proving that costs an exhaustive search, timed separately below)
    tops = {}
    for f in fs.graph.faces:
        if f.direction is Direction.PZ:
            col = f.cell[:2]
            tops[col] = max(tops.get(col, f), f, key=lambda g: g.cell[2])
    faces = sorted(tops.values())
    for foot in (Foot.ONE, Foot.TWO):  # build the cached reachability maps outside the timing
        reachability_map(fs.geometry, base_foot=foot)
    pairs = [tuple(faces[i] for i in rng.choice(len(faces), size=2, replace=False)) for _ in range(n)]
    figures = []
    for run in ("cold", "warm"):
        times, steps, failed = [], [], 0
        for a, b in pairs:
            t = time.perf_counter()
            try:
                steps.append(fs.path(a, b).inching)
            except NoPathError:
                failed += 1
            times.append(time.perf_counter() - t)
        ms = np.array(times) * 1e3
        p50, p95, p99 = np.percentile(ms, [50, 95, 99])
        figures.append(f"{run} {n / ms.sum() * 1e3:6.1f} q/s p50 {p50:6.1f} p95 {p95:7.1f} p99 {p99:7.1f} ms")
    print(f"{name:18s} {len(s):6d} blocks {len(fs.graph):6d} faces (graph {build:5.2f} s) | "
          + " | ".join(figures)
          + f" | mean {np.mean(steps) if steps else 0:.1f} steps, {failed} no path | "
          f"check cache {fs.checker.cache_hits / max(fs.checker.checks, 1):.0%}", flush=True)


def exhaustive_no_path() -> None:
    """A goal inside a closed 5^3 shell: Face* must explore every outside stance."""
    fs = FaceStar(structures.cube(5, hollow=True))
    t = time.perf_counter()
    try:
        fs.path(Face((-1, -1, -1), Direction.PZ), Face((2, 2, 0), Direction.PZ))
    except NoPathError as exc:
        print(f"no-path proof (goal inside a closed 5^3 shell): {time.perf_counter() - t:.1f} s, "
              f"{fs.checker.checks} step checks ({str(exc).split(':')[1].strip().split(';')[0]})")


def traverse() -> None:
    pyramid = structures.pyramid()
    nav = Navigator(pyramid)
    legs = [(Face((-1, -1, -1), Direction.PZ), Face((4, 4, 4), Direction.PZ)),
            (Face((4, 4, 4), Direction.PZ), Face((10, 10, -1), Direction.PZ)),
            (Face((10, 10, -1), Direction.PZ), Face((-1, 10, -1), Direction.PZ)),
            (Face((-1, 10, -1), Direction.PZ), Face((-1, -1, -1), Direction.PZ))]
    planned_ms, motions = [], 0
    orig = nav.step_motion

    def timed(step, q_from, seed=0):
        t = time.perf_counter()
        m = orig(step, q_from, seed=seed)
        if m.planned:
            planned_ms.append((time.perf_counter() - t) * 1e3)
        return m

    nav.step_motion = timed
    t0 = time.perf_counter()
    total_steps = 0
    for a, b in legs * 2:  # the second lap repeats the geometry
        r = nav.navigate(a, b)
        total_steps += r.path.inching
        motions += len(r.motions)
    wall = time.perf_counter() - t0
    ck = nav.checker
    print(f"pyramid traverse: 2 laps, {total_steps} steps in {wall:.1f} s | novel transitions {len(planned_ms)}, "
          f"{np.mean(planned_ms):.0f} ms each (OMPL + timing + checks), {nav.ompl_calls} OMPL calls | "
          f"motion cache {nav.motion_cache_hits / motions:.0%} of {motions}, "
          f"step-check cache {ck.cache_hits / ck.checks:.0%} of {ck.checks}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", help=f"structures, comma-separated, of: {', '.join(STRUCTURES)} (then no traverse)")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    for name in STRUCTURES if args.only is None else args.only.split(","):
        queries(name, args.queries, rng)
    if args.only is None:
        exhaustive_no_path()
        traverse()


if __name__ == "__main__":
    main()
