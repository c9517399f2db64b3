"""The video (`viz.video`, `smac view --video`): frame count, duration, the time overlay."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest
from typer.testing import CliRunner

from smac_opt.cli import app
from smac_opt.errors import InvalidInputError
from smac_opt.viz.scene import load_run
from smac_opt.viz.video import FrameRenderer, _project, frame_times, write_video


def test_the_video_has_the_frames_asked_for_at_the_fps_asked_for(cube_run, tmp_path):
    scene = load_run(cube_run)
    seen = []
    path = write_video(scene, tmp_path / "cube.mp4", fps=8, frames=20, size=(320, 240),
                       progress=lambda done, total: seen.append((done, total)))
    frames = list(iio.imiter(path, plugin="FFMPEG"))
    meta = iio.immeta(path, plugin="FFMPEG")
    assert len(frames) == 20 and frames[0].shape == (240, 320, 3)
    assert meta["fps"] == 8 and meta["duration"] == pytest.approx(20 / 8, abs=0.01)
    assert seen == [(k, 20) for k in range(1, 21)]
    assert not np.array_equal(frames[0], frames[-1])                      # the structure grew
    assert [p.name for p in tmp_path.iterdir()] == ["cube.mp4"]            # no temporary file left


def test_frames_span_the_run_and_the_overlay_shows_the_time(cube_run):
    scene = load_run(cube_run)
    times = frame_times(scene, 5)
    assert times[0] == 0.0 and times[-1] == scene.t_end and np.all(np.diff(times) > 0)
    r = FrameRenderer(scene, size=(320, 240))
    a, b = r.frame(0.0), r.frame(scene.t_end)
    corner = (slice(0, 40), slice(0, 90))                                  # the clock's box
    assert not np.array_equal(a[corner], b[corner])
    assert r.clock.get_text().splitlines()[0] == f"t {int(scene.t_end) // 3600}:" \
        f"{int(round(scene.t_end)) % 3600 // 60:02d}:{int(round(scene.t_end)) % 60:02d}"
    assert "placed: 27" in r.clock.get_text()


def test_bad_video_options_are_refused_before_rendering(cube_run, tmp_path):
    scene = load_run(cube_run)
    for kwargs, message in (({"fps": 0}, "--fps"), ({"frames": 0}, "--frames"), ({"size": (321, 240)}, "even"),
                            ({"duration_s": -1}, "--duration")):
        with pytest.raises(InvalidInputError, match=message):
            write_video(scene, tmp_path / "x.mp4", **kwargs)
    with pytest.raises(InvalidInputError, match=".mp4"):
        write_video(scene, tmp_path / "x.gif")
    assert list(tmp_path.iterdir()) == []


def test_smac_view_video_writes_the_frames_and_duration_asked_for(cube_run, tmp_path):
    out = tmp_path / "run.mp4"
    r = CliRunner().invoke(app, ["view", str(cube_run), "--video", str(out), "--frames", "12", "--fps", "6",
                                 "--size", "320x240"])
    assert r.exit_code == 0, r.output
    meta = iio.immeta(out, plugin="FFMPEG")
    assert len(list(iio.imiter(out, plugin="FFMPEG"))) == 12 and meta["duration"] == pytest.approx(2.0, abs=0.01)
    assert not (tmp_path / "run.html").exists()                            # only the video was asked for


def test_the_last_frames_give_the_verdict_of_a_failed_run_and_of_a_successful_one(cube_run, failed_run):
    for run, text in ((cube_run, "success: 27/27 blocks placed"),
                      (failed_run, "FAILED (0/2 blocks placed): t=105.0 s: robot 0 picks block 1 while "
                                   "holding block 0")):
        scene = load_run(run)
        r = FrameRenderer(scene, size=(640, 360))
        r.frame(0.0)
        assert r.verdict.get_text() == ""
        r.frame(scene.t_end)
        assert " ".join(r.verdict.get_text().split()) == text                # wrapped to the frame's width
    assert "loose: 1\ncarried: 1" in r.clock.get_text()                       # 0 counts are listed too
    assert "placed: 0" in r.clock.get_text()


def test_the_view_is_fitted_to_the_floor_and_the_structure(cube_run):
    scene = load_run(cube_run)
    r = FrameRenderer(scene, size=(640, 360))
    lo, hi = scene.structure_bounds(headroom=1.0)
    box = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    xy = _project(box)
    (x0, x1), (y0, y1) = r.ax.get_xlim(), r.ax.get_ylim()
    assert xy[:, 0].min() >= x0 and xy[:, 0].max() <= x1 and xy[:, 1].min() >= y0 and xy[:, 1].max() <= y1
    # it fills the frame's width or its height, but for a small margin
    assert max(np.ptp(xy[:, 0]) / (x1 - x0), np.ptp(xy[:, 1]) / (y1 - y0)) > 0.8
