"""A video of a `viz.scene.Scene`: frames drawn headlessly (matplotlib Agg), encoded by imageio-ffmpeg.

The same scene the HTML viewer draws (`viz.web`), seen from a fixed
isometric camera at (-1, -1, +1) (so the visible block faces are -x, -y and
+z) and painted far to near: blocks sorted by ``x + y - z`` (distance along
the view), each as its three visible faces, shaded per face, in one
``PolyCollection``. Robots are drawn over the blocks (links, joints, feet),
as `viz.robot.plot_robot` does in 3-D; a carried block hangs under its foot,
drawn axis-aligned, and a block lying in a cell it still overlaps is not drawn
(`Scene.drawn_at`). A time overlay (h:mm:ss of simulated time) and the count
of blocks per legend entry (`scene.legend`, as the page lists them) sit in
the corner; over the last ``VERDICT_SHARE`` of the run the run's verdict
(success, or the failure) is written along the bottom. The view is fitted to the floor,
feeds and structure (`Scene.structure_bounds`), not to every robot sample.

Frames are spaced evenly in simulated time from 0 to the end of the scene;
the video has exactly ``frames`` frames at ``fps`` frames per second, so it
lasts ``frames / fps`` seconds. H.264 in an MP4 container (yuv420p, readable
everywhere); the ffmpeg binary is the one the imageio-ffmpeg wheel ships.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError, SmacError
from ..formats import check_output_file
from .scene import POINTS, ROBOT_COLOURS, Scene, legend

MAX_FRAMES = 100_000
MAX_SIDE = 3840
_S3, _S6 = math.sqrt(3.0), math.sqrt(6.0)
_RIGHT = np.array([1.0, -1.0, 0.0]) / math.sqrt(2.0)
_UP = np.array([1.0, 1.0, 2.0]) / _S6
_SHADE = np.array([0.78, 0.62, 1.0])  # -x, -y, +z faces
VERDICT_SHARE = 0.1
"""The overlay gives the run's verdict over this last share of the run's time (2 s of a 20 s video)."""


def frame_times(scene: Scene, frames: int) -> np.ndarray:
    """``frames`` simulated times (s), evenly from 0 to the scene's end (both included)."""
    if frames < 1:
        raise InvalidInputError(f"a video needs at least one frame, got {frames}")
    return np.linspace(0.0, scene.t_end, frames) if frames > 1 else np.array([scene.t_end])


def _project(p: np.ndarray) -> np.ndarray:
    """Screen coordinates (..., 2) of points (..., 3) in L."""
    return np.stack([p @ _RIGHT, p @ _UP], axis=-1)


def _cube_faces(corner: np.ndarray) -> np.ndarray:
    """The -x, -y, +z faces (n, 3, 4, 3) of unit cubes with min corners ``corner`` (n, 3)."""
    o = corner[:, None, None, :]
    fx = np.array([[0, 0, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1]], dtype=float)
    fy = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 1], [0, 0, 1]], dtype=float)
    fz = np.array([[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], dtype=float)
    return o + np.stack([fx, fy, fz])[None]


def _fmt(t: float) -> str:
    s = int(round(max(t, 0.0)))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


class FrameRenderer:
    """Draws frames of ``scene`` at ``size`` = (width, height) pixels; `frame` returns RGB uint8 (h, w, 3)."""

    def __init__(self, scene: Scene, size: tuple[int, int] = (1280, 720)):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection, PolyCollection
        from matplotlib.colors import to_rgb
        from matplotlib.figure import Figure

        w, h = size
        if not (16 <= w <= MAX_SIDE and 16 <= h <= MAX_SIDE) or w % 2 or h % 2:
            raise InvalidInputError(f"video size must be even numbers of pixels, 16..{MAX_SIDE}, got {w}x{h}")
        self.scene, self.size = scene, (w, h)
        self.fig = Figure(figsize=(w / 100, h / 100), dpi=100)
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.ax = self.fig.add_axes((0, 0, 1, 1))
        ax.set_axis_off()
        ax.set_aspect("equal")
        self.colours = np.array([to_rgb(c) for _, c in scene.palette])
        lo, hi = scene.structure_bounds(headroom=1.0 if scene.robots else 0.0)
        box = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        xy = _project(box)
        (x0, y0), (x1, y1) = xy.min(axis=0), xy.max(axis=0)
        if scene.verdict is not None:  # room for the verdict along the bottom (13 pt lines of h px)
            lines = len(textwrap.wrap(scene.verdict[1], max(20, w // 9)))
            y0 -= (y1 - y0) * min(0.5, (lines * 20 + 16) / h)
        pad = 0.04 * max(x1 - x0, y1 - y0, 1.0)
        cx, cy, half_w = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2 + pad
        half_h = max((y1 - y0) / 2 + pad, half_w * h / w)
        half_w = half_h * w / h
        ax.set_xlim(cx - half_w, cx + half_w)
        ax.set_ylim(cy - half_h, cy + half_h)
        if scene.floor is not None:
            fx0, fy0, fx1, fy1 = scene.floor
            quad = np.array([[fx0, fy0, 0], [fx1 + 1, fy0, 0], [fx1 + 1, fy1 + 1, 0], [fx0, fy1 + 1, 0]], float)
            ax.add_collection(PolyCollection([_project(quad)], facecolors="#c9ccd1", edgecolors="#a9adb3"))
            feeds = [_project(np.array([[x, y, 0], [x + 1, y, 0], [x + 1, y + 1, 0], [x, y + 1, 0]], float))
                     for x, y in scene.feeds]
            if feeds:
                ax.add_collection(PolyCollection(feeds, facecolors="#b8860b", edgecolors="none"))
        self.blocks = PolyCollection([], edgecolors="#333333", linewidths=0.3)
        ax.add_collection(self.blocks)
        for _, colour, p in scene.paths:
            q = _project(np.asarray(p, float))
            ax.plot(q[:, 0], q[:, 1], "--", color=colour, lw=1.2, zorder=5)
        self.links = LineCollection([], linewidths=4.0, capstyle="round", zorder=10)
        self.feet = LineCollection([], linewidths=6.0, colors="#444444", capstyle="butt", zorder=11)
        ax.add_collection(self.links)
        ax.add_collection(self.feet)
        self.joints = ax.scatter([], [], s=14, c="#222222", zorder=12)
        self.legend = legend(scene)[0]
        self.robot_colours = [to_rgb(ROBOT_COLOURS[k % len(ROBOT_COLOURS)]) for k in range(len(scene.robots))]
        self.clock = ax.text(0.015, 0.975, "", transform=ax.transAxes, va="top", ha="left", fontsize=13,
                             family="monospace", bbox={"fc": "white", "ec": "#cccccc", "alpha": 0.9})
        status, _ = scene.verdict or ("unknown", "")
        self.verdict = ax.text(0.5, 0.02, "", transform=ax.transAxes, va="bottom", ha="center", fontsize=13,
                               color={"success": "#1a7f1a", "failed": "#c62828"}.get(status, "#555555"),
                               bbox={"fc": "white", "ec": "#cccccc", "alpha": 0.9}, zorder=20)
        self.title = ax.text(0.985, 0.975, scene.title, transform=ax.transAxes, va="top", ha="right", fontsize=11)

    def frame(self, t: float) -> np.ndarray:
        """The picture at simulated time ``t`` (s): RGB uint8 (height, width, 3)."""
        scene = self.scene
        centre, state, drawn = scene.drawn_at(t)
        shown = np.flatnonzero(drawn)
        corner = centre[shown] - 0.5
        order = np.argsort(-(corner[:, 0] + corner[:, 1] - corner[:, 2]), kind="stable")  # far first
        faces = _cube_faces(corner[order])                               # (n, 3, 4, 3)
        polys = _project(faces).reshape(-1, 4, 2)
        base = self.colours[state[shown][order]]                         # (n, 3)
        cols = np.clip(base[:, None, :] * _SHADE[None, :, None], 0, 1).reshape(-1, 3)
        self.blocks.set_verts(polys)
        self.blocks.set_facecolor(cols)
        segs, colours, feet, joints = [], [], [], []
        for k, r in enumerate(scene.robots):
            if t >= r.stopped_at:
                continue
            pts, axes = r.at(t)
            p2 = _project(pts)
            segs += [p2[j:j + 2] for j in range(POINTS - 1)]
            colours += [self.robot_colours[k]] * (POINTS - 1)
            for f, sole in ((0, pts[0]), (1, pts[-1])):
                x, z = axes[f]
                y = np.cross(z, x)
                for v in (x, y):
                    feet.append(_project(np.array([sole - 0.4 * v, sole + 0.4 * v])))
            joints += list(p2[2:5])
        self.links.set_segments(segs)
        self.links.set_color(colours)
        self.feet.set_segments(feet)
        self.joints.set_offsets(np.array(joints).reshape(-1, 2))
        counts = np.bincount(state, minlength=len(scene.palette))
        text = [f"{scene.time_label if scene.time_label != 'time' else 't'} "
                f"{_fmt(t) if scene.time_label == 'time' else f'{t:.1f}'}"]
        text += [f"{name.split(' (')[0]}: {counts[list(codes)].sum()}" for name, _, codes in self.legend]
        end = scene.verdict is not None and t >= scene.t_end * (1 - VERDICT_SHARE)
        self.verdict.set_text(textwrap.fill(scene.verdict[1], max(20, self.size[0] // 9)) if end else "")
        self.clock.set_text("\n".join(text))
        self.canvas.draw()
        rgba = np.asarray(self.canvas.buffer_rgba())
        return np.ascontiguousarray(rgba[:, :, :3])


def write_video(scene: Scene, path: str | Path, *, fps: float = 30.0, frames: int | None = None,
                duration_s: float = 20.0, size: tuple[int, int] = (1280, 720),
                progress: Callable[[int, int], None] | None = None) -> Path:
    """Render ``frames`` frames (default ``fps * duration_s``, rounded) and encode them to ``path``
    (MP4, H.264) at ``fps``; written atomically (a temporary file renamed at the end). ``progress(done,
    total)`` is called after each frame."""
    import imageio_ffmpeg

    out = Path(path)
    if not (0 < fps <= 240) or not math.isfinite(fps):
        raise InvalidInputError(f"--fps must be in (0, 240], got {fps}")
    if frames is None:
        if not (0 < duration_s <= 36_000) or not math.isfinite(duration_s):
            raise InvalidInputError(f"--duration must be in (0, 36000] s, got {duration_s}")
        frames = max(1, int(round(fps * duration_s)))
    if not 1 <= frames <= MAX_FRAMES:
        raise InvalidInputError(f"--frames must be 1..{MAX_FRAMES}, got {frames}")
    if out.suffix.lower() not in (".mp4", ".m4v", ".mov"):
        raise InvalidInputError(f"video file must end in .mp4 (or .m4v, .mov), got {out.name!r}")
    check_output_file(out)
    renderer = FrameRenderer(scene, size)
    times = frame_times(scene, frames)
    made = [f for f in (out.parent, *out.parent.parents) if not f.exists()]  # deepest first
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.part{out.suffix}")
    writer = imageio_ffmpeg.write_frames(str(tmp), renderer.size, fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                         macro_block_size=2, quality=7, ffmpeg_log_level="error",
                                         output_params=["-movflags", "+faststart"])
    try:
        writer.send(None)
        for k, t in enumerate(times):
            writer.send(renderer.frame(float(t)))
            if progress is not None:
                progress(k + 1, frames)
        writer.close()
        tmp.replace(out)
    except BaseException as exc:
        try:
            writer.close()
        except Exception:  # noqa: BLE001 - the first error is the one to report
            pass
        tmp.unlink(missing_ok=True)
        for folder in made:  # the folders made for the video, while empty
            try:
                folder.rmdir()
            except OSError:
                break
        if isinstance(exc, OSError):
            raise SmacError(f"cannot write {out}: {exc.strerror or exc}") from None
        raise
    return out
