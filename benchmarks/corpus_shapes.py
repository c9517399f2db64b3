"""Random-corpus shapes: prints a table, asserts only that every structure is achievable (run by hand).

    python benchmarks/corpus_shapes.py [--n 200] [--seed 0]

For ``corpus(n, seed)``, per kind: how many structures, their block counts
(min / median / max), the largest bounding box along each axis (x y z
cells), how many raw draws the repair had to trim (unsupported cells
dropped), and the generation time (total and per structure), each structure
timed by redrawing it from its documented sub-generator. A structure is
counted only after `is_achievable` confirms it and it equals the corpus's own.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections import defaultdict

import numpy as np

from smac_opt import corpus as corpus_module
from smac_opt.corpus import KINDS, corpus, random_structure
from smac_opt.lattice import Structure
from smac_opt.planning import is_achievable


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200, help="corpus size")
    parser.add_argument("--seed", type=int, default=0, help="corpus seed")
    args = parser.parse_args()
    t0 = time.perf_counter()
    bank = corpus(args.n, seed=args.seed)
    total_s = time.perf_counter() - t0
    blocks, dims, repaired, wall = defaultdict(list), defaultdict(list), defaultdict(int), defaultdict(float)
    for i, (name, s) in enumerate(bank):
        kind = name.rsplit("-", 1)[0]
        seq = np.random.SeedSequence(args.seed, spawn_key=(i,))
        t = time.perf_counter()
        again = random_structure(kind, np.random.default_rng(seq))
        wall[kind] += time.perf_counter() - t
        assert again == s and is_achievable(s), name  # count only what is valid and reproducible
        raw = Structure(corpus_module._DRAWS[kind](np.random.default_rng(seq)))
        repaired[kind] += len(raw) != len(s)
        blocks[kind].append(len(s))
        dims[kind].append(s.dims)
    print(f"# corpus({args.n}, seed={args.seed}) shapes - Python {platform.python_version()} on {platform.machine()}")
    print(f"{'kind':>10} {'count':>5} | {'blocks min':>10} {'median':>6} {'max':>5} | {'dims max':>10} | "
          f"{'repaired':>8} | {'gen ms':>7} {'ms each':>7}")
    for kind in KINDS:
        if not blocks[kind]:
            continue
        b, d = np.array(blocks[kind]), np.array(dims[kind]).max(axis=0)
        print(f"{kind:>10} {len(b):>5} | {b.min():>10} {np.median(b):>6g} {b.max():>5} | "
              f"{'x'.join(map(str, d)):>10} | {repaired[kind]:>8} | {1000 * wall[kind]:>7.2f} "
              f"{1000 * wall[kind] / len(b):>7.3f}")
    allb = np.array([len(s) for _, s in bank])
    if bank:
        print(f"{'all':>10} {len(bank):>5} | {allb.min():>10} {np.median(allb):>6g} {allb.max():>5} | "
              f"{'':>10} | {sum(repaired.values()):>8} | {1000 * sum(wall.values()):>7.2f} "
              f"{1000 * sum(wall.values()) / len(bank):>7.3f}")
    print(f"corpus({args.n}, seed={args.seed}) itself: {1000 * total_s:.1f} ms")


if __name__ == "__main__":
    main()
