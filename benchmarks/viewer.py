"""Size and speed of the HTML viewer (`smac_opt.viz.web`) for a real and a large synthetic run (by hand).

    python benchmarks/viewer.py RUN_DIR [--tiles 54] [--out /tmp/viewer-bench]

RUN_DIR is a run `smac simulate --out` wrote (e.g. pyramid, 4 robots). The large log is synthetic:
``--tiles`` copies of that run side by side on one floor (12 cells apart), each with its own robots
and block ids, merged in time order; 54 copies of pyramid-316 make 17,064 blocks and 216 robots.
For each log it prints the scene build time (FK included), the file size, and, when headless
Chromium is at /usr/bin/chromium (playwright), the page's load time and the time of one frame
(state update + render) while scrubbing across the run.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from smac_opt.lattice import Face
from smac_opt.viz.scene import read_events, run_scene
from smac_opt.viz.web import write_html

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run", "--enable-unsafe-swiftshader"]


def tiled(events: list[dict], tiles: int, spacing: int = 12) -> list[dict]:
    """``tiles`` copies of a run's log side by side (x, y shifted by ``spacing`` cells), one log."""
    header, body = events[0], events[1:]
    cols = int(round(tiles ** 0.5)) or 1
    n_robots = len(header["robots"])
    n_blocks = 1 + max(int(e["block"]) for e in body if e.get("block") is not None)
    x0, y0, x1, y1 = header["floor"]
    out_header = dict(header, robots=[], feeds=[], homes=[], blueprint=[])
    merged = []
    for k in range(tiles):
        dx, dy = spacing * (k % cols), spacing * (k // cols)

        def cell(c):
            return [c[0] + dx, c[1] + dy, *c[2:]]

        def face(s):
            if s is None:
                return None
            f = Face.parse(s)
            x, y, z = f.cell
            return str(Face((x + dx, y + dy, z), f.direction))

        out_header["robots"] += [dict(r, id=r["id"] + k * n_robots, anchor=face(r["anchor"]))
                                 for r in header["robots"]]
        out_header["feeds"] += [cell(f) for f in header["feeds"]]
        out_header["homes"] += [cell(h) for h in header["homes"]]
        out_header["blueprint"] += [cell(c) for c in header["blueprint"]]
        for e in body:
            e = dict(e)
            if e.get("robot") is not None:
                e["robot"] += k * n_robots
            if e.get("block") is not None:
                e["block"] += k * n_blocks
            for key in ("cell",):
                if key in e:
                    e[key] = cell(e[key])
            for key in ("anchor", "from", "to", "face", "stance", "attach"):
                if key in e:
                    e[key] = face(e[key])
            merged.append(e)
    rows = -(-tiles // cols)
    out_header["floor"] = [x0, y0, x1 + spacing * (cols - 1), y1 + spacing * (rows - 1)]
    merged.sort(key=lambda e: e["t"])
    return [out_header] + merged


def measure(events: list[dict], name: str, out: Path) -> None:
    t = time.perf_counter()
    scene = run_scene(events, title=name)
    built = time.perf_counter() - t
    t = time.perf_counter()
    path = write_html(scene, out / f"{name}.html")
    written = time.perf_counter() - t
    samples = sum(len(r.t) for r in scene.robots)
    print(f"{name}: {len(scene.blocks)} blocks, {len(scene.robots)} robots, {samples} robot samples; "
          f"scene {built:.1f} s, html {written:.1f} s, {os.path.getsize(path) / 1e6:.2f} MB")
    if not Path(CHROMIUM).exists():
        return
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        t = time.perf_counter()
        page.goto(path.resolve().as_uri())
        page.wait_for_function("document.body.dataset.ready === '1'", timeout=300_000)
        load = time.perf_counter() - t
        ready_ms = page.evaluate("smacViewer.loadMs")      # navigation start to the first frame drawn
        marks = page.evaluate("smacViewer.marks")
        frame_ms = page.evaluate("""() => { const v = smacViewer, n = 60, t0 = performance.now();
            for (let i = 0; i <= n; i++) v.setTime(v.tEnd * i / n);
            return (performance.now() - t0) / (n + 1); }""")
        browser.close()
    print(f"{name}: load {load:.2f} s in headless Chromium (software WebGL; page ready after {ready_ms / 1000:.2f} s), "
          f"{frame_ms:.1f} ms per frame; script start {marks['start']:.0f} ms, three.js {marks['three']:.0f}, "
          f"data inflated {marks['inflated']:.0f}, decoded {marks['decoded']:.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--tiles", type=int, default=54)
    ap.add_argument("--out", type=Path, default=Path("/tmp/viewer-bench"))
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    events = read_events(a.run_dir / "events.jsonl")
    measure(events, a.run_dir.name, a.out)
    big = tiled(events, a.tiles)
    (a.out / "tiled.jsonl").write_text("".join(json.dumps(e) + "\n" for e in big))
    measure(big, f"{a.run_dir.name}-x{a.tiles}", a.out)


if __name__ == "__main__":
    main()
