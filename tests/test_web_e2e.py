"""End to end in a real headless browser (Debian's chromium + chromedriver, via selenium):
draw a wall, place start and goal, run two planners, check what the page rendered.

``scripts/setup.sh --browser`` installs chromium where it can (root + apt). Without a browser the
test is skipped, unless ``TRANSPATH_REQUIRE_BROWSER=1`` (then it fails).
``TRANSPATH_SCREENSHOT=FILE`` saves the page as a PNG (the README's picture).

The window is 1400 x 1000: the Run button must be visible without scrolling. The result
cards' pixels are checked against :func:`transpath.palette.cell_colours` (the figures'
rule), so the page and the figures draw a grid the same way.
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import threading
import time
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")


def _need_browser() -> None:
    missing = [n for n, p in (("chromium", CHROMIUM), ("chromedriver", DRIVER)) if p is None]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("selenium")
    if missing:
        msg = f"{', '.join(missing)} not installed (scripts/setup.sh --browser installs them)"
        if os.environ.get("TRANSPATH_REQUIRE_BROWSER") == "1":
            pytest.fail(msg)
        pytest.skip(msg)


@pytest.fixture(scope="module")
def server_url():
    pytest.importorskip("fastapi")
    import uvicorn

    from transpath.web import PlaygroundConfig, create_app

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    app = create_app(PlaygroundConfig(precision="fp32"))
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.time() + 30
    while not server.started:
        if time.time() > deadline or not thread.is_alive():
            pytest.fail("the playground server did not start")
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(10)


@pytest.fixture(scope="module")
def browser():
    _need_browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--disable-quic", "--no-first-run", "--disable-background-networking",
              "--disable-component-update", "--disable-sync", "--window-size=1400,1000"):
        opts.add_argument(a)
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


def _click_cell(driver, canvas, row: int, col: int, rows: int, cols: int) -> None:
    from selenium.webdriver.common.action_chains import ActionChains

    w, h = canvas.size["width"], canvas.size["height"]
    x = (col + 0.5) * w / cols - w / 2
    y = (row + 0.5) * h / rows - h / 2
    ActionChains(driver).move_to_element_with_offset(canvas, int(x), int(y)).click().perform()


# The canvas of each result card: the colour at every cell's centre ((H, W, 3) ints),
# the pixels exactly of a colour, and the layout of the card.
CARD_SCRIPT = """
    const [pr, pg, pb] = arguments[0];
    const out = {};
    for (const card of document.querySelectorAll('.result-card')) {
      const c = card.querySelector('canvas.view');
      const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      const cs = c.width / state.cols;
      const centres = [];
      for (let r = 0; r < state.rows; r++) {
        for (let q = 0; q < state.cols; q++) {
          const i = 4 * ((Math.floor(r * cs + cs / 2)) * c.width + Math.floor(q * cs + cs / 2));
          centres.push([px[i], px[i + 1], px[i + 2]]);
        }
      }
      let path = 0;
      for (let i = 0; i < px.length; i += 4) {
        if (px[i] === pr && px[i + 1] === pg && px[i + 2] === pb) path++;
      }
      const cr = card.getBoundingClientRect(), vr = c.getBoundingClientRect();
      out[card.dataset.planner] = {centres, path, text: card.innerText,
        fits: vr.left >= cr.left && vr.right <= cr.right && vr.bottom <= cr.bottom
              && card.scrollWidth <= card.clientWidth};
    }
    return out;"""


def _near(cells, shape, radius: int = 1):
    """A mask of the cells within ``radius`` (Chebyshev) of any of ``cells``."""
    import numpy as np

    m = np.zeros(shape, bool)
    for r, c in cells:
        m[max(0, r - radius):r + radius + 1, max(0, c - radius):c + radius + 1] = True
    return m


def _check_cards_match_the_palette(d, grid, start, goal, overlays: bool) -> dict:
    """Every card's cells (away from the path and the markers) have the colour that
    transpath.palette.cell_colours gives for its expanded mask and overlay."""
    import numpy as np

    from transpath import palette
    from transpath.web.service import decode_map, unpack_mask

    cards = d.execute_script(CARD_SCRIPT, list(palette.PATH))
    res = d.execute_script("return state.lastResult;")
    seen = 0  # expanded cells away from the paths that the comparison saw
    for r in res["results"]:
        got = np.asarray(cards[r["planner"]]["centres"], float).reshape(grid.shape + (3,))
        exp = unpack_mask(r["expanded"], grid.shape) if r["expanded"] else None
        ov = None
        if overlays and r["overlay"]:
            o = r["overlay"]
            ov = (decode_map(o, grid.shape) - o["lo"]) / ((o["hi"] - o["lo"]) or 1.0)
        want = palette.cell_colours(grid, exp, ov)
        keep = ~_near([tuple(p) for p in r["path"]] + [tuple(start), tuple(goal)], grid.shape)
        diff = np.abs(got - want).max(axis=2)[keep]
        assert diff.max() <= 1.5, f"{r['planner']}: {int((diff > 1.5).sum())} cells off"
        if exp is not None:
            seen += int((exp & keep).sum())
    # some planner expanded cells away from its path (a learned one may expand only the
    # path and its neighbours), so the colours of expanded cells were compared
    assert seen > 0
    return cards


def test_draw_plan_and_render(server_url: str, browser, tmp_path: Path) -> None:
    import numpy as np
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as EC
    from selenium.webdriver.support.ui import WebDriverWait

    from transpath.search import astar

    d = browser
    wait = WebDriverWait(d, 60)
    d.get(server_url + "/")
    wait.until(EC.text_to_be_present_in_element((By.ID, "status"), "ready"))
    # the Run button is on screen at 1400 x 1000, without scrolling
    view = d.execute_script("const r = document.getElementById('run').getBoundingClientRect();"
                            "return [r.top, r.bottom, r.right, innerWidth, innerHeight, "
                            "scrollY];")
    top, bottom, right, vw, vh, scroll = view
    assert vw >= 1300 and vh >= 850, f"window {vw} x {vh}: not the size this test needs"
    assert scroll == 0 and 0 <= top and bottom <= vh and right <= vw, view
    # the page explains the planners (from the server's descriptions)
    help_text = d.execute_script("return document.getElementById('planner-help').textContent;")
    assert "Greedy best-first" in help_text and "oracle" in help_text

    # the example's tasks: the length shown follows the move rule
    from selenium.webdriver.support.ui import Select

    from transpath.assets import example_map
    from transpath.io import read_map

    ex = read_map(example_map())
    tasks = d.execute_script("return state.tasks;")
    k = next(i for i, t in enumerate(tasks)
             if abs(t["lengths"]["corner_cutting"] - t["lengths"]["no_corner_cutting"]) > 1e-6)
    option = lambda: Select(d.find_element(By.ID, "task-select")).options[k + 1].text  # noqa: E731
    for cc in (True, False):
        if d.find_element(By.ID, "corner-cutting").is_selected() != cc:
            d.find_element(By.ID, "corner-cutting").click()
        want = astar(ex, tuple(tasks[k]["start"]), tuple(tasks[k]["goal"]),
                     corner_cutting=cc).cost
        assert f"optimal {want:.2f}" in option(), (cc, option())
    d.find_element(By.ID, "corner-cutting").click()  # back to the default: allowed
    assert d.find_element(By.ID, "corner-cutting").is_selected()

    # an empty 32 x 32 map
    for field, value in (("new-rows", "32"), ("new-cols", "32")):
        el = d.find_element(By.ID, field)
        el.clear()
        el.send_keys(value)
    d.find_element(By.ID, "new-map").click()
    canvas = d.find_element(By.ID, "editor")
    rows = cols = 32

    # draw a vertical wall in column 16, rows 4..27, by dragging with the wall tool
    d.find_element(By.CSS_SELECTOR, "input[name=tool][value=wall]").click()
    w, h = canvas.size["width"], canvas.size["height"]
    x = int((16 + 0.5) * w / cols - w / 2)
    y0 = int((4 + 0.5) * h / rows - h / 2)
    y1 = int((27 + 0.5) * h / rows - h / 2)
    chain = ActionChains(d).move_to_element_with_offset(canvas, x, y0).click_and_hold()
    for k in range(1, 9):
        chain.move_to_element_with_offset(canvas, x, y0 + (y1 - y0) * k // 8)
    chain.release().perform()
    grid_rows = d.execute_script("return gridRows();")
    grid = np.array([[ch == "1" for ch in r] for r in grid_rows])
    assert grid[4:28, 16].all() and grid.sum() == 24, "the drag did not draw the wall"

    d.find_element(By.CSS_SELECTOR, "input[name=tool][value=start]").click()
    _click_cell(d, canvas, 16, 4, rows, cols)
    d.find_element(By.CSS_SELECTOR, "input[name=tool][value=goal]").click()
    _click_cell(d, canvas, 16, 28, rows, cols)
    assert d.execute_script("return [state.start, state.goal];") == [[16, 4], [16, 28]]

    # exactly three planners: A*, GBFS+PPM and WA*+CF
    chosen = ("astar", "gbfs-ppm", "wastar-cf")
    for box in d.find_elements(By.CSS_SELECTOR, "#planner-list input"):
        if box.is_selected() != (box.get_attribute("value") in chosen):
            box.click()
    d.find_element(By.ID, "run").click()
    wait.until(lambda drv: len(drv.find_elements(By.CSS_SELECTOR, ".result-card")) == 3)
    wait.until(EC.text_to_be_present_in_element((By.ID, "status"), "done"))

    cards = {c.get_attribute("data-planner"): c
             for c in d.find_elements(By.CSS_SELECTOR, ".result-card")}
    assert set(cards) == set(chosen)
    ref = astar(grid, (16, 4), (16, 28))
    assert float(cards["astar"].get_attribute("data-cost")) == pytest.approx(ref.cost)
    assert int(cards["astar"].get_attribute("data-expansions")) == ref.expansions
    assert ref.cost > 24 + 1e-6  # the wall is in the way: longer than the straight line
    assert float(cards["gbfs-ppm"].get_attribute("data-cost")) >= ref.cost - 1e-9
    assert "GBFS+PPM" in cards["gbfs-ppm"].text and "expansions vs A*" in cards["astar"].text
    # the GBFS card has the PPM colour bar, A* none
    assert cards["gbfs-ppm"].find_elements(By.CSS_SELECTOR, ".colorbar canvas")
    assert not cards["astar"].find_elements(By.CSS_SELECTOR, ".colorbar canvas")
    # the rendered result, cell by cell, is the figures' palette (expanded cells on top of
    # the PPM / cf map), with the guidance map shown and hidden; the path is drawn in the
    # palette's path colour
    from transpath import palette

    cards = _check_cards_match_the_palette(d, grid, (16, 4), (16, 28), overlays=True)
    for name, info in cards.items():
        assert info["path"] > 50, f"{name}: no path drawn"
        assert info["fits"], f"{name}: the canvas overflows its card"
    assert re.search(r"network ms\s+-(\s|$)", cards["astar"]["text"]), cards["astar"]["text"]
    assert re.search(r"network ms\s+\d+\.\d", cards["gbfs-ppm"]["text"])
    d.find_element(By.ID, "show-overlay").click()
    _check_cards_match_the_palette(d, grid, (16, 4), (16, 28), overlays=False)
    d.find_element(By.ID, "show-overlay").click()  # the map back on, for the screenshot

    # the screenshot shows what the cards drew: path-coloured and expanded-coloured pixels
    shot = Path(os.environ.get("TRANSPATH_SCREENSHOT") or tmp_path / "playground.png")
    d.save_screenshot(str(shot))
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    path_px = (np.abs(img - np.asarray(palette.PATH)).max(axis=2) <= 2).sum()
    exp_px = (np.abs(img - np.asarray(palette.expanded_on_free())).max(axis=2) <= 2).sum()
    assert path_px > 100 and exp_px > 100, (path_px, exp_px)


def test_cards_fit_on_a_256_map_and_failures_show(server_url: str, browser) -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as EC
    from selenium.webdriver.support.ui import WebDriverWait

    d = browser
    wait = WebDriverWait(d, 60)
    d.get(server_url + "/")
    wait.until(EC.text_to_be_present_in_element((By.ID, "status"), "ready"))
    for field, value in (("new-rows", "256"), ("new-cols", "256")):
        el = d.find_element(By.ID, field)
        el.clear()
        el.send_keys(value)
    d.find_element(By.ID, "new-map").click()
    # a wall with no gap: the goal is unreachable; the oracle reports it on its card
    d.execute_script("for (let r = 0; r < 256; r++) state.grid[r * 256 + 128] = 1;"
                     "state.start = [20, 10]; state.goal = [230, 240]; drawEditor();")
    for box in d.find_elements(By.CSS_SELECTOR, "#planner-list input"):
        if box.is_selected() != (box.get_attribute("value") in ("astar", "oracle-gbfs-ppm")):
            box.click()
    d.find_element(By.ID, "run").click()
    wait.until(lambda drv: len(drv.find_elements(By.CSS_SELECTOR, ".result-card")) == 2)
    cards = d.execute_script(CARD_SCRIPT, [0, 0, 0])
    for name, info in cards.items():
        assert info["fits"], f"{name}: the canvas overflows its card on a 256 x 256 map"
    assert "cannot be reached" in cards["oracle-gbfs-ppm"]["text"]
    assert d.find_elements(By.CSS_SELECTOR, ".result-card.failed")
