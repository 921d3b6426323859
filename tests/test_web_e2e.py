"""End to end in a real headless browser (Debian's chromium + chromedriver, via selenium):
draw a wall, place start and goal, run two planners, check what the page rendered.

``scripts/setup.sh`` installs chromium where it can (root + apt). Without a browser the
test is skipped, unless ``TRANSPATH_REQUIRE_BROWSER=1`` (then it fails).
``TRANSPATH_SCREENSHOT=FILE`` saves the page as a PNG (the README's picture).
"""

from __future__ import annotations

import os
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
        msg = f"{', '.join(missing)} not installed (scripts/setup.sh installs them)"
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
              "--disable-component-update", "--disable-sync", "--window-size=1500,1300"):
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

    # exactly two planners: A* and GBFS+PPM
    for box in d.find_elements(By.CSS_SELECTOR, "#planner-list input"):
        if box.is_selected() != (box.get_attribute("value") in ("astar", "gbfs-ppm")):
            box.click()
    d.find_element(By.ID, "run").click()
    wait.until(lambda drv: len(drv.find_elements(By.CSS_SELECTOR, ".result-card")) == 2)
    wait.until(EC.text_to_be_present_in_element((By.ID, "status"), "done"))

    cards = {c.get_attribute("data-planner"): c
             for c in d.find_elements(By.CSS_SELECTOR, ".result-card")}
    assert set(cards) == {"astar", "gbfs-ppm"}
    ref = astar(grid, (16, 4), (16, 28))
    assert float(cards["astar"].get_attribute("data-cost")) == pytest.approx(ref.cost)
    assert int(cards["astar"].get_attribute("data-expansions")) == ref.expansions
    assert ref.cost > 24 + 1e-6  # the wall is in the way: longer than the straight line
    assert float(cards["gbfs-ppm"].get_attribute("data-cost")) >= ref.cost - 1e-9
    assert "GBFS+PPM" in cards["gbfs-ppm"].text and "expansions vs A*" in cards["astar"].text
    # the GBFS card has the PPM colour bar, A* none
    assert cards["gbfs-ppm"].find_elements(By.CSS_SELECTOR, ".colorbar canvas")
    assert not cards["astar"].find_elements(By.CSS_SELECTOR, ".colorbar canvas")
    # the rendered result: the predicted map (blue) on the learned planner's canvas; then,
    # with the map hidden, path pixels (red) and expanded pixels (orange) on every canvas
    script = """
        const out = {};
        for (const card of document.querySelectorAll('.result-card')) {
          const c = card.querySelector('canvas.view');
          const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
          let red = 0, orange = 0, blue = 0;
          for (let i = 0; i < px.length; i += 4) {
            if (px[i] > 200 && px[i + 1] < 60 && px[i + 2] < 60) red++;
            if (px[i] > 240 && px[i + 1] > 180 && px[i + 1] < 215 && px[i + 2] < 140) orange++;
            if (px[i + 2] > 200 && px[i] < 150) blue++;
          }
          out[card.dataset.planner] = [red, orange, blue];
        }
        return out;"""
    counts = d.execute_script(script)
    assert counts["gbfs-ppm"][2] > 20 and counts["astar"][2] == 0
    d.find_element(By.ID, "show-overlay").click()
    counts = d.execute_script(script)
    for name, (red, orange, _) in counts.items():
        assert red > 50, f"{name}: no path drawn"
        assert orange > 0, f"{name}: no expanded cells drawn"

    d.find_element(By.ID, "show-overlay").click()  # the map back on, for the screenshot
    shot = os.environ.get("TRANSPATH_SCREENSHOT")
    d.save_screenshot(shot or str(tmp_path / "playground.png"))
    assert Path(shot or tmp_path / "playground.png").stat().st_size > 10_000
