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
