"""run.html (and the plan and navigation pages) in a real headless Chromium (skipped without one).

The pages are opened from disk (file://, no server, no network), driven through the
``window.smacViewer`` hook the page exposes (set the time, project a point to pixels), and
photographed with playwright.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from smac_opt.cli import app

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run", "--enable-unsafe-swiftshader"]
SIZE = {"width": 1000, "height": 700}

pytestmark = pytest.mark.skipif(not Path(CHROMIUM).is_file(), reason="no headless Chromium (apt-get install chromium)")


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def open_page(browser, html: Path):
    """The page loaded and ready, and the list its console errors and uncaught exceptions go to."""
    page = browser.new_page(viewport=SIZE)
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(html.resolve().as_uri())
    page.wait_for_function("document.body.dataset.ready === '1'", timeout=60_000)
    return page, errors


def picture(page) -> np.ndarray:
    import imageio.v3 as iio

    return iio.imread(page.screenshot(), extension=".png")[..., :3].astype(int)


def test_run_html_shows_the_blocks_placed_between_two_times_and_logs_no_error(browser, cube_run, cube_events):
    page, errors = open_page(browser, cube_run / "run.html")
    t_end = page.evaluate("smacViewer.tEnd")
    assert t_end == max(e["t"] for e in cube_events)
    page.evaluate("smacViewer.setTime(0)")
    before = picture(page)
    page.evaluate(f"smacViewer.setTime({t_end})")
    after = picture(page)
    assert page.evaluate("smacViewer.counts()")[1] == 27                     # 27 placed at the end
    # where each placed block's top face is drawn, the picture changed; the empty corner did not
    changed = 0
    for x, y, z in cube_events[0]["blueprint"]:
        px, py = page.evaluate(f"smacViewer.project({x + 0.5}, {y + 0.5}, {z + 1})")
        px, py = int(round(px)), int(round(py))
        changed += np.abs(after[py - 1:py + 2, px - 1:px + 2] - before[py - 1:py + 2, px - 1:px + 2]).sum() > 60
    tops = sum(1 for c in cube_events[0]["blueprint"] if c[2] == 2)
    assert changed >= tops                                                   # at least every top is seen
    assert np.array_equal(after[5:40, -40:-5], before[5:40, -40:-5])
    assert errors == []
    page.close()


def test_hover_names_the_block_and_next_event_jumps_to_the_robots_next_action(browser, cube_run, cube_events):
    page, errors = open_page(browser, cube_run / "run.html")
    page.evaluate("smacViewer.setTime(smacViewer.tEnd)")
    last = next(e for e in reversed(cube_events) if e["event"] == "placed")
    x, y, z = last["cell"]
    px, py = page.evaluate(f"smacViewer.project({x + 0.5}, {y + 0.5}, {z + 1})")
    page.mouse.move(px, py)
    page.wait_for_selector("#tip", state="visible", timeout=5_000)
    text = page.inner_text("#tip")
    assert "block" in text and "placed at" in text
    page.evaluate("smacViewer.setTime(0)")
    page.select_option("#robot", "1")
    page.click("#jump")
    first = min(e["start"] for e in cube_events if e["robot"] == 1 and e["event"] in ("picked", "placed"))
    assert page.evaluate("smacViewer.time()") == pytest.approx(first)
    assert page.inner_text("#event").startswith("R1 at")
    assert errors == []
    page.close()


def test_plan_and_navigation_pages_load_in_the_browser_without_errors(browser, tmp_path):
    runner = CliRunner()
    plan, nav = tmp_path / "plan.html", tmp_path / "nav.html"
    r = runner.invoke(app, ["plan", "cube", "--robots", "2", "--html", str(plan)])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["navigate", "cube", "--from=-1,-1,-1,+z", "--to", "1,1,2,+z", "--html", str(nav)])
    assert r.exit_code == 0, r.output
    for html, blocks in ((plan, 27), (nav, 27)):
        page, errors = open_page(browser, html)
        assert page.evaluate("smacViewer.blocks") == blocks
        page.evaluate("smacViewer.setTime(smacViewer.tEnd)")
        assert sum(page.evaluate("smacViewer.counts()")[1:]) == blocks
        assert errors == []
        page.close()


def test_a_failed_run_shows_its_verdict_and_never_two_blocks_in_one_cell(browser, failed_run):
    from smac_opt.viz.scene import load_run

    scene = load_run(failed_run)
    page, errors = open_page(browser, failed_run / "run.html")
    assert page.inner_text("#verdict") == scene.verdict[1] and scene.verdict[0] == "failed"
    assert page.evaluate("getComputedStyle(document.getElementById('verdict')).color") == "rgb(198, 40, 40)"
    for t in np.linspace(0.0, scene.t_end, 41):                             # the page hides what drawn_at hides
        page.evaluate(f"smacViewer.setTime({t})")
        _, state, drawn = scene.drawn_at(float(t))
        assert sorted(page.evaluate("smacViewer.hidden()")) == sorted(
            int(b) for b, s, d in zip(scene.blocks, state, drawn) if s and not d), f"t={t}"
    assert page.evaluate("smacViewer.hidden()") == [1]                      # at the end: block 1 under block 0
    # hovering the carried block says what lies hidden in its cell
    page.evaluate("smacViewer.setTime(smacViewer.tEnd)")
    centre = scene.block_positions_at(scene.t_end)[0][0]
    px, py = page.evaluate(f"smacViewer.project({centre[0] - 0.3}, {centre[1] - 0.47}, {centre[2]})")
    page.mouse.move(px, py)
    page.wait_for_selector("#tip", state="visible", timeout=5_000)
    assert "block 0 · carried" in page.inner_text("#tip") and "block 1 (loose) lies in cell" in page.inner_text("#tip")
    assert errors == []
    page.close()


def in_view(page, points) -> bool:
    box = page.evaluate("(() => { const r = document.querySelector('#app canvas').getBoundingClientRect();"
                        " return [r.left, r.top, r.right, r.bottom]; })()")
    for x, y, z in points:
        px, py = page.evaluate(f"smacViewer.project({x}, {y}, {z})")
        if not (box[0] <= px <= box[2] and box[1] <= py <= box[3]):
            return False
    return True


def test_the_first_view_frames_the_whole_floor_and_every_feed(browser, cube_run, tmp_path):
    plan = tmp_path / "plan.html"
    r = CliRunner().invoke(app, ["plan", "stairs", "--robots", "2", "--feed", "sides", "--html", str(plan)])
    assert r.exit_code == 0, r.output
    for html in (plan, cube_run / "run.html"):
        import json
        import re

        data = json.loads(re.search(r'id="smac-data">(.*?)</script>', html.read_text(), re.S).group(1))
        x0, y0, x1, y1 = data["floor"]
        corners = [(x, y, 0.0) for x in (x0, x1 + 1) for y in (y0, y1 + 1)]
        feeds = [(fx + dx, fy + dy, 0.0) for fx, fy in data["feeds"] for dx in (0, 1) for dy in (0, 1)]
        assert len(data["feeds"]) == (4 if html == plan else 1)
        page, errors = open_page(browser, html)
        assert in_view(page, corners + feeds)
        page.set_viewport_size({"width": 600, "height": 900})                # refitted on resize
        assert in_view(page, corners + feeds)
        assert errors == []
        page.close()


def test_the_address_hash_t_opens_the_page_at_that_time(browser, cube_run):
    page = browser.new_page(viewport=SIZE)
    page.goto((cube_run / "run.html").resolve().as_uri() + "#t=600")
    page.wait_for_function("document.body.dataset.ready === '1'", timeout=60_000)
    assert page.evaluate("smacViewer.time()") == 600.0
    assert "#t=SECONDS" in page.inner_text("#help")
    page.close()
