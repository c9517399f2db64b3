"""The video (`viz.video`, `smac view --video`): frame count, duration, the time overlay."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest
from typer.testing import CliRunner

from smac_opt.cli import app
from smac_opt.errors import InvalidInputError
from smac_opt.viz.scene import load_run
from smac_opt.viz.video import FrameRenderer, frame_times, write_video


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
