"""Save the README's picture of the playground: the built-in example, one of its tasks,
four planners side by side (needs chromium + chromedriver + selenium, as the e2e test).

    .venv/bin/python scripts/playground_screenshot.py [docs/images/playground.png]
"""

from __future__ import annotations

import shutil
import socket
import sys
import threading
import time

import uvicorn
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support import expected_conditions as EC
from selenium.webdriver.support.ui import Select, WebDriverWait

from transpath.web import PlaygroundConfig, create_app

PLANNERS = ("astar", "wastar-cf", "focal-ppm", "gbfs-ppm", "astar-hl", "official-gbfs-ppm")


def main(out: str = "docs/images/playground.png", task: int = 7) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(create_app(PlaygroundConfig()), host="127.0.0.1",
                                           port=port, log_level="warning"))
    threading.Thread(target=server.run, daemon=True).start()
    while not server.started:
        time.sleep(0.05)
    opts = webdriver.ChromeOptions()
    opts.binary_location = shutil.which("chromium")
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--no-first-run", "--disable-background-networking", "--window-size=1600,1400"):
        opts.add_argument(a)
    d = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=opts)
    try:
        d.get(f"http://127.0.0.1:{port}/")
        wait = WebDriverWait(d, 60)
        wait.until(EC.text_to_be_present_in_element((By.ID, "status"), "ready"))
        Select(d.find_element(By.ID, "task-select")).select_by_value(str(task))
        for box in d.find_elements(By.CSS_SELECTOR, "#planner-list input"):
            want = box.get_attribute("value") in PLANNERS and box.is_enabled()
            if box.is_selected() != want:
                box.click()
        d.find_element(By.ID, "run").click()
        wait.until(EC.text_to_be_present_in_element((By.ID, "status"), "done"))
        d.save_screenshot(out)
        print(out)
    finally:
        d.quit()
        server.should_exit = True


if __name__ == "__main__":
    main(*sys.argv[1:2])
