"""Fuzz the CLI with malformed input and count what goes wrong (run by hand; prints counts).

    python benchmarks/fuzz_cli.py                 # about 1,500 cases, 2 workers, 40 s per case
    python benchmarks/fuzz_cli.py --per-format 600 --timeout 20 --jobs 2

Cases: the deterministic corpus of `tests/test_fuzz_inputs.py` (malformed
files and argument lists, each with its documented exit code), every option
of every command given each of its nasty values (exit 0, 1 or 2), inputs drawn
from its hypothesis strategies for .npy, .json, .vox and .stl (derandomized,
so every run draws the same ones), and seeded byte mutations of valid files
the project writes. Each case runs in-process (Typer's CliRunner) in a
forked worker, in an empty working folder; a case over the timeout is a
hang and its worker is replaced. A worker's address space is capped, so
memory exhaustion shows up as a traceback (MemoryError), not a dead machine.

Counts: cases, tracebacks, hangs, wrong exit codes, partial outputs (files
left by a failed command), error messages that are not one line, worker
crashes. All should be zero.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import resource
import shutil
import signal
import sys
import tempfile
import time
from collections import Counter
from multiprocessing.connection import wait
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import test_fuzz_inputs as corpus  # noqa: E402  (the corpus and strategies live with the test)
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402

from smac_opt import structures  # noqa: E402
from smac_opt.formats import write_json, write_npy, write_vox  # noqa: E402

MEMORY_CAP = 8 * 2**30
"""Address space per worker (bytes)."""
CATEGORIES = ("traceback", "hang", "exit", "partial output", "error lines", "crash")
LABELS = {"traceback": "tracebacks", "hang": "hangs", "exit": "wrong exit codes", "partial output": "partial outputs",
          "error lines": "errors not on one line", "crash": "worker crashes"}


def drawn(strategy, n: int) -> list:
    """``n`` examples of ``strategy``, the same ones every run."""
    out: list = []

    @settings(max_examples=n, database=None, derandomize=True, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def collect(value):
        out.append(value)

    collect()
    return out[:n]


def mutations(rng: np.random.Generator, data: bytes, n: int) -> list[bytes]:
    """Seeded byte-level mutations: flips, overwrites with extreme ints, cuts, splices, repeats."""
    out = []
    extremes = [b"\xff\xff\xff\x7f", b"\x00\x00\x00\x80", b"\xff\xff\xff\xff", b"\x00" * 4, b"\xf4\xff\xff\xff"]
    for _ in range(n):
        b = bytearray(data)
        for _ in range(int(rng.integers(1, 4))):
            op = rng.integers(5)
            at = int(rng.integers(0, max(1, len(b))))
            if op == 0 and b:
                b[at] ^= 1 << int(rng.integers(8))
            elif op == 1:
                b[at:at + 4] = extremes[int(rng.integers(len(extremes)))]
            elif op == 2:
                del b[at:]
            elif op == 3:
                b[at:at] = bytes(rng.integers(0, 256, int(rng.integers(1, 9)), dtype=np.uint8))
            else:
                b[at:at] = b[at:at + 16] * int(rng.integers(2, 6))
        out.append(bytes(b))
    return out


def build_cases(inputs: Path, per_format: int, seed: int) -> list[corpus.Case]:
    corpus.write_corpus(inputs)
    cases = list(corpus.bad_arguments()) + corpus.argument_cases()
    generated: dict[str, list[bytes]] = {
        ".npy": drawn(corpus.npy_bytes(), per_format),
        ".json": drawn(corpus.json_text(), per_format),
        ".vox": drawn(corpus.vox_bytes(), per_format),
        ".stl": drawn(corpus.stl_bytes(), per_format // 2),
    }
    rng = np.random.default_rng(seed)
    valid = inputs / "valid"
    valid.mkdir()
    for suffix, write in ((".npy", write_npy), (".json", write_json), (".vox", write_vox)):
        write(structures.temple(), valid / f"temple{suffix}")
        generated[suffix] += mutations(rng, (valid / f"temple{suffix}").read_bytes(), per_format // 3)
    stl = corpus.stl_ascii(corpus.box_triangles(scale=3.0))
    generated[".stl"] += mutations(rng, stl, per_format // 6)
    for suffix, blobs in generated.items():
        for k, data in enumerate(blobs):
            name = f"gen-{k:04d}{suffix}"
            (inputs / name).write_bytes(data)
            cases.append(corpus.case("check", f"{{in}}/{name}", code=(0, 1, 2)))
    return cases


def worker(conn, cases: list[corpus.Case], inputs: Path) -> None:
    """Run the cases the parent sends, each in a fresh empty folder; reply with the problems."""
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        k = conn.recv()
        if k is None:
            return
        work = Path(tempfile.mkdtemp(prefix="fuzz-"))
        t0 = time.perf_counter()
        try:
            wrong = corpus.run_case(cases[k].argv(inputs), cases[k].codes, work)
        except BaseException as exc:  # the runner itself failed: count it, keep going
            wrong = [f"traceback: {type(exc).__name__} outside the CLI: {exc}"]
        shutil.rmtree(work, ignore_errors=True)
        conn.send((k, wrong, time.perf_counter() - t0))


class Pool:
    """Forked workers, one case at a time each, killed and replaced when a case overruns."""

    def __init__(self, jobs: int, cases, inputs: Path, timeout: float):
        self.ctx = mp.get_context("fork")
        self.cases, self.inputs, self.timeout = cases, inputs, timeout
        self.slots = [self._start() for _ in range(jobs)]

    def _start(self):
        parent, child = self.ctx.Pipe()
        proc = self.ctx.Process(target=worker, args=(child, self.cases, self.inputs), daemon=True)
        proc.start()
        return {"proc": proc, "conn": parent, "case": None, "since": 0.0}

    def run(self, on_result) -> None:
        todo = list(range(len(self.cases)))[::-1]
        while todo or any(s["case"] is not None for s in self.slots):
            for i, s in enumerate(self.slots):
                if s["case"] is None and todo:
                    s["case"], s["since"] = todo.pop(), time.perf_counter()
                    s["conn"].send(s["case"])
            busy = [s for s in self.slots if s["case"] is not None]
            ready = wait([s["conn"] for s in busy] + [s["proc"].sentinel for s in busy], timeout=0.5)
            now = time.perf_counter()
            for i, s in enumerate(self.slots):
                if s["case"] is None:
                    continue
                if s["conn"] in ready and s["conn"].poll():
                    k, wrong, wall = s["conn"].recv()
                    on_result(k, wrong, wall)
                    s["case"] = None
                elif not s["proc"].is_alive():
                    on_result(s["case"], [f"crash: worker died with exit code {s['proc'].exitcode}"], now - s["since"])
                    self.slots[i] = self._start()
                elif now - s["since"] > self.timeout:
                    os.kill(s["proc"].pid, signal.SIGKILL)
                    s["proc"].join()
                    on_result(s["case"], [f"hang: over {self.timeout:g} s"], now - s["since"])
                    self.slots[i] = self._start()

    def close(self) -> None:
        for s in self.slots:
            s["conn"].send(None)
            s["proc"].join(timeout=5)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-format", type=int, default=300, help="inputs drawn per file format")
    ap.add_argument("--timeout", type=float, default=40.0, help="seconds per case before it counts as a hang")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0, help="seed of the byte mutations")
    ap.add_argument("--show", type=int, default=5, help="examples printed per problem kind")
    args = ap.parse_args()

    inputs = Path(tempfile.mkdtemp(prefix="fuzz-inputs-"))
    t0 = time.perf_counter()
    cases = build_cases(inputs, args.per_format, args.seed)
    print(f"{len(cases)} cases ({time.perf_counter() - t0:.1f} s to build), {args.jobs} workers, "
          f"{args.timeout:g} s per case")
    counts: Counter = Counter()
    examples: dict[str, list[str]] = {c: [] for c in CATEGORIES}
    walls: list[float] = []

    def on_result(k: int, wrong: list[str], wall: float) -> None:
        walls.append(wall)
        for w in wrong:
            kind = next(c for c in CATEGORIES if w.startswith(c)) if any(w.startswith(c) for c in CATEGORIES) \
                else "error lines"
            counts[kind] += 1
            if len(examples[kind]) < args.show:
                examples[kind].append(f"smac {' '.join(cases[k].argv(inputs))[:150]}: {w[:200]}")
        done = len(walls)
        if done % 250 == 0:
            print(f"  {done}/{len(cases)} cases, {sum(counts.values())} problems", flush=True)

    pool = Pool(args.jobs, cases, inputs, args.timeout)
    try:
        pool.run(on_result)
    finally:
        pool.close()
        shutil.rmtree(inputs, ignore_errors=True)
    wall = time.perf_counter() - t0
    print(f"\n{'cases':<24}{len(cases):>7}")
    for c in CATEGORIES:
        print(f"{LABELS[c]:<24}{counts[c]:>7}")
    print(f"{'slowest case s':<24}{max(walls):>7.2f}   (median {np.median(walls) * 1000:.0f} ms, "
          f"total {wall:.0f} s)")
    for c in CATEGORIES:
        for e in examples[c]:
            print(f"  {LABELS[c]}: {e}")
    sys.exit(1 if sum(counts.values()) else 0)


if __name__ == "__main__":
    main()
