"""The playground's JSON API (FastAPI test client): maps, plans, exports, bad requests."""

from __future__ import annotations

import threading

import numpy as np
import pytest

pytest.importorskip("fastapi")


from fastapi.testclient import TestClient  # noqa: E402

from transpath.grid import octile  # noqa: E402
from transpath.io import parse_map, parse_scen  # noqa: E402
from transpath.search import astar  # noqa: E402
from transpath.web import Playground, PlaygroundConfig, create_app  # noqa: E402
from transpath.web.service import (  # noqa: E402
    decode_map,
    encode_map,
    grid_from_rows,
    grid_to_rows,
    pack_mask,
    unpack_mask,
)


@pytest.fixture(scope="module")
def playground() -> Playground:
    return Playground(PlaygroundConfig(precision="fp32"))


@pytest.fixture(scope="module")
def client(playground: Playground) -> TestClient:
    return TestClient(create_app(playground=playground), raise_server_exceptions=False)


def _wall_grid() -> list[str]:
    g = np.zeros((24, 40), dtype=bool)
    g[2:22, 20] = True  # a wall the path must go around
    return grid_to_rows(g)


def test_encodings_round_trip() -> None:
    rng = np.random.default_rng(0)
    g = rng.random((13, 29)) < 0.3
    assert np.array_equal(grid_from_rows(grid_to_rows(g)), g)
    assert np.array_equal(unpack_mask(pack_mask(g), g.shape), g)
    v = rng.random((13, 29)) * 40.0
    back = decode_map(encode_map(v), v.shape)
    assert np.abs(back - v).max() <= (v.max() - v.min()) / 255.0 / 2 + 1e-9
    assert np.array_equal(grid_from_rows(["..@", "1.0"]), [[0, 0, 1], [1, 0, 0]])


def test_catalogue(client: TestClient) -> None:
    assert client.get("/health").json()["status"] == "ok"
    planners = {p["name"]: p for p in client.get("/planners").json()}
    for name in ("astar", "wastar", "wastar-cf", "focal-ppm", "gbfs-ppm", "astar-hl",
                 "oracle-gbfs-ppm", "official-gbfs-ppm"):
        assert name in planners
    assert planners["astar"]["available"] and planners["gbfs-ppm"]["available"]
    classes = client.get("/maps/classes").json()
    assert "maze" in classes["diverse"] and "forest" in classes["mp"]
    assert client.get("/maps/examples").json() == ["example"]
    assert client.get("/").status_code == 200
    assert "transpath playground" in client.get("/").text
    assert client.get("/static/app.js").status_code == 200


def test_maps(client: TestClient) -> None:
    ex = client.get("/maps/examples/example").json()
    assert len(ex["grid"]) == 64 and len(ex["tasks"]) == 12
    a = client.post("/maps/procedural", json={"cls": "maze", "seed": 5}).json()
    b = client.post("/maps/procedural", json={"cls": "maze", "seed": 5}).json()
    c = client.post("/maps/procedural", json={"cls": "forest", "seed": 5, "size": 32}).json()
    assert a == b and len(a["grid"]) == 64 and len(c["grid"]) == 32 and a["tasks"]
    t = client.get("/maps/tmp-task?index=3").json()
    g = grid_from_rows(t["grid"])
    task = t["tasks"][0]
    r = astar(g, task["start"], task["goal"])
    assert r.cost == pytest.approx(task["optimal_length"])
    assert r.cost / octile(task["start"], task["goal"]) >= 1.05


def test_upload(client: TestClient) -> None:
    text = "type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n"
    scen = "version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\t3.82842712\n"
    out = client.post("/maps/upload", json={"map_text": text, "scen_text": scen}).json()
    assert out["grid"] == ["0000", "0110", "0000"]
    assert out["tasks"][0]["start"] == [0, 0] and out["tasks"][0]["goal"] == [2, 3]
    bad = client.post("/maps/upload", json={"map_text": text.replace("width 4", "width 5")})
    assert bad.status_code == 400 and bad.json()["error"].startswith("uploaded.map:5:")
    wrong = scen.replace("\t4\t3\t", "\t5\t3\t")
    r = client.post("/maps/upload", json={"map_text": text, "scen_text": wrong,
                                          "scen_name": "x.scen"})
    assert r.status_code == 400 and "x.scen" in r.json()["error"]


def test_plan_matches_the_library(client: TestClient) -> None:
    rows = _wall_grid()
    g = grid_from_rows(rows)
    req = {"grid": rows, "start": [12, 5], "goal": [12, 35],
           "planners": ["astar", "wastar", "gbfs-ppm", "wastar-cf", "oracle-focal-ppm"]}
    out = client.post("/plan", json=req).json()
    ref = astar(g, (12, 5), (12, 35))
    assert out["astar"]["cost"] == pytest.approx(ref.cost)
    assert out["astar"]["expansions"] == ref.expansions
    assert out["shape"] == [24, 40]
    by = {r["planner"]: r for r in out["results"]}
    assert list(by) == req["planners"]
    a = by["astar"]
    assert a["expansions_ratio"] == 1.0 and a["cost_ratio"] == 1.0 and a["optimal"]
    assert a["overlay"] is None
    for r in out["results"]:
        assert r["found"]
        path = np.asarray(r["path"])
        assert path[0].tolist() == [12, 5] and path[-1].tolist() == [12, 35]
        assert not g[path[:, 0], path[:, 1]].any()
        # distinct expanded cells (a re-opened node counts again in "expansions")
        cells = unpack_mask(r["expanded"], g.shape).sum()
        assert 0 < cells <= r["expansions"]
        if r["planner"] == "astar":
            assert cells == r["expansions"]
        assert r["cost"] >= ref.cost - 1e-9
        assert r["expansions_ratio"] == pytest.approx(r["expansions"] / ref.expansions)
    ov = by["gbfs-ppm"]["overlay"]
    assert ov["kind"] == "ppm" and 0.0 <= ov["lo"] <= ov["hi"] <= 1.0
    assert decode_map(ov, g.shape).shape == g.shape
    assert by["gbfs-ppm"]["network_ms"] > 0 and by["astar"]["network_ms"] == 0
    # the corner-cutting rule reaches the search
    cc = client.post("/plan", json={**req, "planners": ["astar"], "corner_cutting": False})
    assert cc.json()["astar"]["cost"] == pytest.approx(
        astar(g, (12, 5), (12, 35), corner_cutting=False).cost)


def test_unreachable_goal(client: TestClient) -> None:
    g = np.zeros((8, 8), dtype=bool)
    g[:, 4] = True
    out = client.post("/plan", json={"grid": grid_to_rows(g), "start": [0, 0], "goal": [0, 7],
                                     "planners": ["astar", "gbfs-ppm"]}).json()
    assert out["astar"]["found"] is False and out["astar"]["cost"] is None
    assert all(not r["found"] and r["cost"] is None and r["cost_ratio"] is None
               for r in out["results"])


@pytest.mark.parametrize("body, status, needle", [
    ({"grid": ["01", "0x"], "start": [0, 0], "goal": [1, 0], "planners": ["astar"]},
     400, "(row 1, col 1) is 'x'"),
    ({"grid": ["01", "000"], "start": [0, 0], "goal": [1, 0], "planners": ["astar"]},
     400, "row 1 has 3 cells"),
    ({"grid": ["01", "00"], "start": [0, 1], "goal": [1, 0], "planners": ["astar"]},
     400, "start (0, 1) is a blocked cell"),
    ({"grid": ["01", "00"], "start": [0, 0], "goal": [5, 0], "planners": ["astar"]},
     400, "goal (5, 0) is out of bounds"),
    ({"grid": ["01", "00"], "start": [0, 0], "goal": [1, 0], "planners": ["nope"]},
     400, "unknown planner 'nope'"),
    ({"grid": ["01", "00"], "start": [0, 0], "goal": [1, 0], "planners": []},
     400, "at least one planner"),
    ({"grid": [], "start": [0, 0], "goal": [1, 0], "planners": ["astar"]},
     400, "non-empty list"),
    ({"grid": ["01", "00"], "start": [0, 0]}, 422, "goal: Field required"),
    ({"grid": ["01", "00"], "start": "a", "goal": [1, 0], "planners": ["astar"]}, 422, "start"),
])
def test_bad_requests_get_a_clear_4xx(client: TestClient, body: dict, status: int,
                                      needle: str) -> None:
    r = client.post("/plan", json=body)
    assert r.status_code == status, r.text
    assert needle in r.json()["error"]
    assert client.get("/health").status_code == 200  # still serving


def test_size_limits(client: TestClient) -> None:
    big = ["0" * 2049] * 2
    r = client.post("/plan", json={"grid": big, "start": [0, 0], "goal": [1, 1],
                                   "planners": ["astar"]})
    assert r.status_code == 400 and "limit" in r.json()["error"]
    r = client.post("/plan", content=b"{" + b" " * (17 * 1024 * 1024) + b"}",
                    headers={"content-type": "application/json"})
    assert r.status_code == 413
    r = client.post("/maps/procedural", json={"cls": "maze", "size": 48})
    assert r.status_code == 400 and "size" in r.json()["error"]
    r = client.post("/maps/procedural", json={"cls": "nope"})
    assert r.status_code == 400 and "unknown map class" in r.json()["error"]


def test_unexpected_error_is_a_500_and_the_server_survives(
        playground: Playground, monkeypatch: pytest.MonkeyPatch) -> None:
    c = TestClient(create_app(playground=playground), raise_server_exceptions=False)

    def boom(*a: object, **k: object) -> None:
        raise RuntimeError("kaboom")

    monkeypatch.setattr(playground, "plan", boom)
    r = c.post("/plan", json={"grid": ["00"], "start": [0, 0], "goal": [0, 1],
                              "planners": ["astar"]})
    assert r.status_code == 500 and "kaboom" in r.json()["error"]
    monkeypatch.undo()
    r = c.post("/plan", json={"grid": ["00"], "start": [0, 0], "goal": [0, 1],
                              "planners": ["astar"]})
    assert r.status_code == 200


def test_exports(client: TestClient) -> None:
    rows = _wall_grid()
    g = grid_from_rows(rows)
    text = client.post("/export/map", json={"grid": rows}).text
    assert np.array_equal(parse_map(text), g)
    tasks = [{"start": [12, 5], "goal": [12, 35]}, {"start": [0, 0], "goal": [23, 39]}]
    scen = client.post("/export/scen", json={"grid": rows, "tasks": tasks}).text
    entries = parse_scen(scen)
    for e, t in zip(entries, tasks, strict=True):
        assert list(e.start) == t["start"] and list(e.goal) == t["goal"]
        assert e.matches(astar(g, e.start, e.goal, corner_cutting=False).cost)
    r = client.post("/export/png", json={"grid": rows, "start": [12, 5], "goal": [12, 35],
                                         "planners": ["astar", "gbfs-ppm"]})
    assert r.status_code == 200 and r.content[:8] == b"\x89PNG\r\n\x1a\n"
    r = client.post("/export/scen", json={"grid": rows, "tasks": []})
    assert r.status_code == 400


def test_concurrent_requests_all_succeed(client: TestClient) -> None:
    rows = _wall_grid()
    codes: list[int] = []

    def worker(k: int) -> None:
        for _ in range(3):
            r = client.post("/plan", json={"grid": rows, "start": [12, k], "goal": [12, 35],
                                           "planners": ["astar", "gbfs-ppm"]})
            codes.append(r.status_code)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert codes == [200] * 24


def test_serve_cli_rejects_bad_options(tmp_path) -> None:
    import subprocess
    import sys

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "transpath.cli", "serve", *args],
                              capture_output=True, text=True, timeout=120)

    r = run("--weights", "ppm")
    assert r.returncode == 2 and "MODE=FILE" in r.stderr and "Traceback" not in r.stderr
    r = run("--weights", f"cf={tmp_path / 'missing.safetensors'}")
    assert r.returncode == 2 and "no such file" in r.stderr and "Traceback" not in r.stderr
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        r = run("--port", str(busy.getsockname()[1]))
    assert r.returncode == 2 and "cannot listen there" in r.stderr and "Traceback" not in r.stderr


def test_serve_cli_serves_and_ctrl_c_exits_130() -> None:
    import signal
    import subprocess
    import sys
    import time

    import httpx2

    p = subprocess.Popen([sys.executable, "-m", "transpath.cli", "serve", "--port", "0",
                          "--threads", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        line = p.stdout.readline()
        assert line.startswith("transpath playground on http://127.0.0.1:"), line
        url = line.split()[3]
        deadline = time.time() + 60
        while True:
            try:
                r = httpx2.get(url + "health", timeout=2)
                break
            except httpx2.HTTPError:
                assert time.time() < deadline and p.poll() is None, p.stderr.read()
                time.sleep(0.1)
        assert r.json()["status"] == "ok"
        p.send_signal(signal.SIGINT)
        assert p.wait(30) == 130
        assert "Traceback" not in p.stderr.read()
    finally:
        if p.poll() is None:
            p.kill()
