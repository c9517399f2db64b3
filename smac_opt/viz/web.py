"""Self-contained interactive 3-D HTML pages of runs, plans and navigations (three.js, offline).

`scene_html` turns a `viz.scene.Scene` into one HTML file that opens from
disk with no server and no network: three.js (r169, MIT, the ``three`` npm
package's ``build/three.module.min.js``, shipped in ``viz/viewer/`` with its
licence, gzipped) and our viewer script are inlined; the scene travels as
one JSON block whose bulk is one gzipped buffer of typed arrays (block
changes: float64 times, int32 cells; robot samples: int16 chain points on a
grid of ``pscale`` L, as differences between samples, and int8 sole axes),
inflated by the browser's own ``DecompressionStream``. The page draws every block with one ``InstancedMesh`` and every
robot's links, feet and joints with three more, so a frame costs a handful of
draw calls whatever the block count; it offers a time scrubber, play/pause
and speed, "next event" per robot and hover info, opens at ``#t=SECONDS`` if
the address ends so, shows a run's verdict under its title and the legend of
`scene.legend`, and fits its first view (and any resize before the user moves
it) to the floor, feeds and structure (`Scene.structure_bounds`).

Why three.js (measured on this machine, 2026-12):

* size: three.js r169 ``three.module.min.js`` is 687 kB (170 kB gzipped,
  230 kB as the base64 the page carries); ``plotly.min.js`` of plotly 7.2
  (pip) is 4.8 MB (1.5 MB gzipped); meshcat 0.3.2's viewer bundle
  (``main.min.js``, an older three.js inside) is 853 kB;
* scale: three.js has instanced meshes, so 17,000 blocks are one draw call
  updated in place (4-7 ms per frame, state update and render, for a
  17,064-block, 216-robot log in headless Chromium with software WebGL on 2
  shared cores; `benchmarks/viewer.py`); plotly rebuilds a mesh3d trace per animation
  frame, and meshcat's animations key one scene-graph object per block
  (17,000 tracks);
* fit: the data are ours (FK in Python), so the page needs only a
  renderer; meshcat's strength, driving a Pinocchio model live over ZeroMQ,
  needs a server, which a file sent to a colleague cannot have.

Sizes: pyramid-316 with 4 robots (2,489 steps, 24,528 robot samples) makes
a 0.51 MB page, drawn 0.35 s after it is opened in headless Chromium; the
17,064-block log (54 pyramid runs side by side, 134,406 steps, 1.3 million
samples) a 12.9 MB page, drawn after about 2 s (0.5 s to parse the HTML, 1 s
to inflate the 85 MB of arrays).

`plan_scene` and `navigation_scene` build the same kind of scene for a
`ConstructionPlan` (divisions coloured per layer, each with its claiming
robot; the "time" is the layer) and a `Navigation` (Face* footsteps and the
robot following its OMPL joint trajectories, in seconds).
"""

from __future__ import annotations

import base64
import gzip
import json
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from ..formats import atomic_write
from .poses import POINTS, RobotTrack, fk_points
from .scene import EVENT_KINDS, OVERLAP, ROBOT_COLOURS, Scene, blocks_scene, legend

SPEEDS = (1, 2, 5, 10, 30, 60, 300, 1800, 3600, 7200, 36000)
"""Playback speeds offered (simulated seconds per second)."""
PLAY_SECONDS = 60.0
"""The default speed plays the whole scene in about this many seconds."""
SHADES = ((0.0, np.ones(3)), (0.45, np.ones(3)), (0.35, np.zeros(3)))
"""Plan view: a division's colour is its robot's, mixed by this fraction toward white or black."""
LIFT = 0.08
"""Navigation view: the footstep polyline runs this far (L) off each face, so the blocks do not hide it."""


class _Packer:
    """Arrays packed into one buffer (8-byte aligned, little-endian), gzipped and base64 encoded; the
    page inflates it with the browser's own ``DecompressionStream`` (no library)."""

    def __init__(self):
        self.parts: list[bytes] = []
        self.size = 0

    def add(self, a, dtype: str) -> dict:
        raw = np.ascontiguousarray(np.asarray(a).reshape(-1), dtype=np.dtype(dtype).newbyteorder("<")).tobytes()
        desc = {"o": self.size, "n": len(raw) // np.dtype(dtype).itemsize, "d": np.dtype(dtype).name}
        pad = (-len(raw)) % 8
        self.parts.append(raw + b"\0" * pad)
        self.size += len(raw) + pad
        return desc

    def blob(self) -> str:
        # level 6: 1.3 s for the 85 MB of a 17,000-block run, 2 % larger than level 9's 17 s
        return base64.b64encode(gzip.compress(b"".join(self.parts), compresslevel=6, mtime=0)).decode("ascii")


def _deltas(q: np.ndarray) -> np.ndarray:
    """int16 samples (n, k) as differences along n, wrapping mod 2**16 (the page sums them back)."""
    d = q.astype(np.int64)
    d[1:] -= q[:-1].astype(np.int64)
    return ((d + 32768) % 65536 - 32768).astype(np.int16)


def _asset(name: str) -> str:
    return resources.files("smac_opt.viz").joinpath("viewer", name).read_text(encoding="utf-8")


@lru_cache(maxsize=1)
def _three_gz() -> str:
    """three.module.min.js gzipped and base64 encoded: 687 kB -> 230 kB."""
    return base64.b64encode(gzip.compress(_asset("three.module.min.js").encode("utf-8"), compresslevel=9,
                                          mtime=0)).decode("ascii")


def scene_payload(scene: Scene) -> dict:
    """The JSON the page reads: small fields as JSON; arrays as {offset, count, dtype} into ``bin``,
    one gzipped, base64-encoded buffer (robot points as wrapped int16 differences between samples)."""
    lo, hi = scene.bounds()
    flo, fhi = scene.structure_bounds(headroom=2.0 if scene.robots else 0.0)  # a robot on top, arm up
    entries, note = legend(scene)
    peak = max([float(np.abs(r.points).max()) for r in scene.robots if len(r.points)] + [1.0])
    pscale = peak / 32000.0  # L per int16 unit: about 3e-5 L for a 1 L scene
    c = scene.changes
    pk = _Packer()
    robots = []
    for k, r in enumerate(scene.robots):
        q = np.round(r.points.reshape(len(r.t), -1) / pscale).astype(np.int16)
        robots.append({"id": int(r.id), "colour": ROBOT_COLOURS[k % len(ROBOT_COLOURS)],
                       "t": pk.add(r.t, "f8"), "p": pk.add(_deltas(q), "i2"),
                       "a": pk.add(np.round(np.clip(r.axes.reshape(-1), -1, 1) * 127), "i1"),
                       "stopped_at": None if not np.isfinite(r.stopped_at) else float(r.stopped_at)})
    wanted = scene.t_end / PLAY_SECONDS if scene.t_end > 0 else 1
    speed = min(SPEEDS, key=lambda s: abs(np.log(s / max(wanted, 1e-9))))
    n = len(scene.blocks)
    out = {
        "title": scene.title, "kind": scene.kind, "t_end": float(scene.t_end), "time_label": scene.time_label,
        "palette": [list(p) for p in scene.palette], "floor": None if scene.floor is None else list(scene.floor),
        "feeds": [list(f) for f in scene.feeds], "bounds": [lo.tolist(), hi.tolist()],
        "frame": [flo.tolist(), fhi.tolist()], "overlap": OVERLAP,
        "legend": [[name, col, list(codes)] for name, col, codes in entries], "note": note,
        "verdict": None if scene.verdict is None else list(scene.verdict),
        "speeds": list(SPEEDS) if scene.time_label == "time" else [0.5, 1, 2, 5],
        "speed": speed if scene.time_label == "time" else 1,
        "blocks": pk.add(scene.blocks, "i4"),
        "ch": {"t": pk.add(c["t"], "f8"), "b": pk.add(c["block"], "i4"), "s": pk.add(c["state"], "u1"),
               "x": pk.add(c["cell"][:, 0], "i4"), "y": pk.add(c["cell"][:, 1], "i4"),
               "z": pk.add(c["cell"][:, 2], "i4"), "r": pk.add(c["carrier"], "i2")},
        "info": {"placed_t": pk.add(scene.info.get("placed_t", np.full(n, np.nan)), "f8"),
                 "placed_by": pk.add(scene.info.get("placed_by", np.full(n, -1)), "i2")},
        "labels": None if scene.labels is None else list(scene.labels),
        "pscale": pscale, "robots": robots,
        "events": [{"t": pk.add(e["t"], "f8"), "k": pk.add(e["kind"], "u1"), "b": pk.add(e["block"], "i4")}
                   for e in scene.events],
        "event_kinds": list(EVENT_KINDS),
        "paths": [{"name": name, "colour": col, "p": pk.add(np.asarray(p), "f4")} for name, col, p in scene.paths],
    }
    out["bin"] = pk.blob()
    return out


def scene_html(scene: Scene) -> str:
    """The whole page for ``scene``: one string, no external reference."""
    data = json.dumps(scene_payload(scene), separators=(",", ":"), allow_nan=False)
    data = data.replace("</", "<\\/")  # nothing in the data may close the script tag
    three = _three_gz()
    title = (scene.title.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;"))
    page = _asset("viewer.html")
    # fill the small slots first: the big ones could contain the slot names
    page = page.replace("__TITLE__", f"smac: {title}").replace("__VIEWER__", _asset("viewer.js"))
    head, rest = page.split("__DATA__")
    mid, tail = rest.split("__THREE__")
    return head + data + mid + three + tail


def write_html(scene: Scene, path: str | Path) -> Path:
    """`scene_html` written atomically to ``path``; returns the path."""
    out = Path(path)
    with atomic_write(out) as fh:
        fh.write(scene_html(scene))
    return out


# ---- plan and navigation scenes ----------------------------------------------------------------------

def plan_scene(plan, *, title: str | None = None) -> Scene:
    """Every planned cell as a block coloured by its division (neighbours in a layer differ), appearing
    layer by layer ("time" = layer z); hover names layer, division, rank, claiming robot and round."""
    from .plan import _colours

    from matplotlib.colors import to_hex, to_rgb

    palette = [("gone", "#000000")]
    for r in range(plan.robots):  # the robot's colour (as in the run viewer), in three shades
        base = np.array(to_rgb(ROBOT_COLOURS[r % len(ROBOT_COLOURS)]))
        for k, (mix, towards) in enumerate(SHADES):
            palette.append((f"claimed by R{r}" + (f" (shade {k + 1})" if k else ""),
                            to_hex((1 - mix) * base + mix * towards)))
    cells, states, times, labels = [], [], [], []
    for layer in plan.layers:
        shade = _colours(layer)  # neighbouring divisions differ in shade (or in robot)
        for d in layer.divisions:
            for c in d.cells:
                cells.append(c)
                states.append(1 + len(SHADES) * d.robot + shade.get(d.id, 0) % len(SHADES))
                times.append(float(layer.z))
                labels.append(f"cell ({c[0]}, {c[1]}, {c[2]}) · layer {layer.z} · division {d.id} "
                              f"(rank {d.rank}, {len(d.cells)} cells)<br>claimed by R{d.robot} in round {d.round}")
    site = plan.site
    floor = (site.floor.x0, site.floor.y0, site.floor.x1, site.floor.y1)
    top = max((layer.z for layer in plan.layers), default=0)
    return blocks_scene(cells, states, palette, title=title or f"plan: {plan.name}, {plan.robots} robots",
                        t=times, labels=labels, floor=floor, feeds=[tuple(f) for f in site.feeds],
                        t_end=float(top), time_label="layer", kind="plan")


def navigation_scene(structure, navigation, geometry, *, title: str | None = None,
                     samples_per_step: int = 24) -> Scene:
    """The structure, the Face* footsteps (a polyline through the face centres) and the robot moving
    along each step's OMPL joint trajectory (FK at up to ``samples_per_step`` points per step), with the
    engage (and disengage) times between motions; "time" in s."""
    from ..kinematics.docking import Carry

    cells = sorted(structure.cells, key=lambda c: (c[2], c[1], c[0]))
    palette = [("gone", "#000000"), ("structure", "#9aa7b8")]
    labels = [f"cell ({c[0]}, {c[1]}, {c[2]})" for c in cells]
    L = geometry.block_side
    path = navigation.path
    centres = np.array([np.asarray(f.centre(L)) / L + LIFT * np.asarray(f.direction.vector) for f in path.faces])
    t, pts, axes = 0.0, [], []
    times = []
    for m in navigation.motions:
        s = m.step
        if s.source is not None:
            t += navigation.disengage_s
        traj = m.trajectory
        k = np.unique(np.linspace(0, len(traj.t) - 1, max(2, samples_per_step)).round().astype(int))
        for i in k:
            p, a = fk_points(geometry, s.anchor, int(s.base_foot), traj.q[i], s.carrying is Carry.BASE)
            times.append(t + float(traj.t[i]))
            pts.append(p)
            axes.append(a)
        t += traj.duration + navigation.engage_s
        p, a = fk_points(geometry, s.anchor, int(s.base_foot), s.q_engaged, s.carrying is Carry.BASE)
        times.append(t)
        pts.append(p)
        axes.append(a)
    robots = ()
    if times:
        order = np.argsort(np.asarray(times), kind="stable")
        robots = (RobotTrack(0, np.asarray(times)[order], np.asarray(pts).reshape(-1, POINTS, 3)[order],
                             np.asarray(axes).reshape(-1, 2, 2, 3)[order]),)
    (x0, y0, _), (x1, y1, _) = structure.bounding_box
    lo = centres.min(axis=0) if len(centres) else np.array([x0, y0, 0])
    hi = centres.max(axis=0) if len(centres) else np.array([x1, y1, 0])
    floor = (int(min(x0, np.floor(lo[0]))) - 1, int(min(y0, np.floor(lo[1]))) - 1,
             int(max(x1, np.ceil(hi[0]))) + 1, int(max(y1, np.ceil(hi[1]))) + 1)
    return blocks_scene(cells, [1] * len(cells), palette, title=title or (
        f"{path.start} -> {path.goal}: {path.inching} steps, {navigation.total_time_s:.0f} s"),
        labels=labels, floor=floor, robots=robots, paths=[("Face* footsteps", "#d62728", centres)],
        t_end=t, kind="navigation")
