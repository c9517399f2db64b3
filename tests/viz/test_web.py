"""The self-contained page (`viz.web`): what it ships, and that its data are the scene's."""

from __future__ import annotations

import base64
import gzip
import json
import re

import numpy as np

from smac_opt.viz.scene import run_scene
from smac_opt.viz.web import scene_html, scene_payload


def unpack(payload: dict, desc: dict) -> np.ndarray:
    buf = gzip.decompress(base64.b64decode(payload["bin"]))
    dtype = np.dtype(desc["d"]).newbyteorder("<")
    return np.frombuffer(buf, dtype=dtype, count=desc["n"], offset=desc["o"])


def test_the_page_references_nothing_outside_itself(cube_events):
    html = scene_html(run_scene(cube_events, title="cube <2>"))
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:|//)""", html, re.I)
    assert not re.search(r"<(link|iframe|img)\b", html, re.I)
    assert "<script src" not in html.replace(" ", "").lower()
    assert html.count("</script>") == 3                      # data, three.js, viewer: nothing else closes a tag
    assert "<title>smac: cube &lt;2&gt;</title>" in html
    three = re.search(r'<script type="text/plain" id="three-src">(.*?)</script>', html, re.S).group(1)
    assert b"Three.js Authors" in gzip.decompress(base64.b64decode(three))   # the MIT licence header travels


def test_the_packed_arrays_are_the_scene(cube_events):
    scene = run_scene(cube_events)
    payload = json.loads(json.dumps(scene_payload(scene)))
    c = scene.changes
    assert np.array_equal(unpack(payload, payload["ch"]["t"]), c["t"])
    assert np.array_equal(unpack(payload, payload["ch"]["b"]), c["block"])
    assert np.array_equal(unpack(payload, payload["ch"]["z"]), c["cell"][:, 2])
    assert np.array_equal(unpack(payload, payload["blocks"]), scene.blocks)
    for r, track in zip(payload["robots"], scene.robots):
        deltas = unpack(payload, r["p"]).astype(np.int64).reshape(len(track.t), -1)
        q = (np.cumsum(deltas, axis=0) + 32768) % 65536 - 32768     # what the page's undelta computes
        assert np.abs(q * payload["pscale"] - track.points.reshape(len(track.t), -1)).max() <= payload["pscale"]
        assert np.array_equal(unpack(payload, r["t"]), track.t)


def test_the_page_is_the_same_for_the_same_log(cube_events):
    assert scene_html(run_scene(cube_events)) == scene_html(run_scene(cube_events))
