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
    return TestClient(create_app(playground=playground), raise_server_exceptions=False,
                      base_url="http://localhost")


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
    assert by["gbfs-ppm"]["network_ms"] > 0
    # no network: no network time (the page shows "-"), for A* and for an oracle alike
    assert by["astar"]["network_ms"] is None and by["oracle-focal-ppm"]["network_ms"] is None
    assert all(r["error"] is None for r in out["results"])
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
    c = TestClient(create_app(playground=playground), raise_server_exceptions=False,
                      base_url="http://localhost")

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


# --------------------------------------------------------------------------- issue 25
def test_over_budget_requests_are_refused_quickly_with_413(client: TestClient,
                                                           playground: Playground) -> None:
    import time

    # WA*+CF's network on a whole 1024 x 1024 grid: 16,384 attention tokens (it took 213 s
    # and 9.3 GB); refused before any work, with the budget named
    rows = ["0" * 1024] * 1024
    t0 = time.perf_counter()
    r = client.post("/plan", json={"grid": rows, "start": [0, 0], "goal": [1023, 1023],
                                   "planners": ["astar", "wastar-cf"]})
    elapsed = time.perf_counter() - t0
    assert r.status_code == 413, r.text
    err = r.json()["error"]
    assert "wastar-cf" in err and "16,384" in err and "budget is 1,024 tokens" in err
    assert elapsed < 30, elapsed  # a bound on the refusal (the work itself takes minutes)
    r = client.post("/export/png", json={"grid": rows, "start": [0, 0], "goal": [1023, 1023],
                                         "planners": ["neural-astar"]})
    assert r.status_code == 413 and "neural-astar" in r.json()["error"]
    # the estimates behind it: whole-grid networks by tokens, PPM through the pyramid
    est = playground.estimate("wastar-cf", (1024, 1024))
    assert est["method"] == "network" and est["tokens"] == 128 * 128
    assert est["attention_bytes"] == 128 ** 4 * 4 * 4
    assert playground.estimate("wastar-cf", (250, 256))["tokens"] == 32 * 32  # padded to 256
    assert playground.estimate("gbfs-ppm", (1024, 1024))["method"] == "pyramid"
    assert playground.estimate("gbfs-ppm", (64, 64))["method"] == "network"
    assert playground.estimate("oracle-wastar-cf", (1024, 1024))["method"] == "search"
    playground.check_budget("wastar-cf", (256, 256))  # at the budget: accepted
    playground.check_budget("focal-ppm", (1024, 1024))
    from transpath.web.service import OverBudget

    with pytest.raises(OverBudget, match="budget"):
        playground.check_budget("astar-hl", (264, 256))
    # .scen exports: the searches are bounded too
    tasks = [{"start": [0, 0], "goal": [1023, 1023]}] * 17
    r = client.post("/export/scen", json={"grid": rows, "tasks": tasks})
    assert r.status_code == 413 and "fewer tasks" in r.json()["error"]


def test_time_limit_skips_the_remaining_planners_and_a_busy_server_answers_503() -> None:
    import time

    pg = Playground(PlaygroundConfig(precision="fp32", time_limit_s=0.0))
    c = TestClient(create_app(playground=pg), raise_server_exceptions=False,
                   base_url="http://localhost")
    req = {"grid": _wall_grid(), "start": [12, 5], "goal": [12, 35],
           "planners": ["astar", "wastar"]}
    out = c.post("/plan", json=req).json()
    assert out["astar"]["found"]  # the baseline ran
    for r in out["results"]:
        assert not r["found"] and "time limit (0 s)" in r["error"]
    pg.config.time_limit_s = 0.5
    with pg._lock:  # another request holds the planners for longer than the limit
        t0 = time.perf_counter()
        r = c.post("/plan", json=req)
        assert r.status_code == 503 and "busy" in r.json()["error"]
        assert r.headers["retry-after"] == "5" and time.perf_counter() - t0 < 10
    assert c.post("/plan", json=req).status_code == 200


def test_an_oracle_on_an_unreachable_goal_does_not_fail_the_request(
        client: TestClient, playground: Playground, monkeypatch: pytest.MonkeyPatch) -> None:
    g = np.zeros((8, 8), dtype=bool)
    g[:, 4] = True
    req = {"grid": grid_to_rows(g), "start": [0, 0], "goal": [0, 7],
           "planners": ["astar", "oracle-gbfs-ppm", "wastar", "oracle-astar-hl"]}
    r = client.post("/plan", json=req)
    assert r.status_code == 200, r.text
    by = {x["planner"]: x for x in r.json()["results"]}
    assert list(by) == req["planners"]
    for name in ("oracle-gbfs-ppm", "oracle-astar-hl"):
        assert not by[name]["found"] and "cannot be reached" in by[name]["error"]
    assert by["astar"]["error"] is None and by["wastar"]["error"] is None
    assert by["astar"]["expansions"] > 0  # the others ran
    # any planner's own failure stays in its result
    from transpath.errors import TranspathError

    def boom(*a: object, **k: object) -> None:
        raise TranspathError("wastar went wrong")

    monkeypatch.setattr(playground._planner("wastar", True), "plan", boom)
    r = client.post("/plan", json={"grid": _wall_grid(), "start": [12, 5], "goal": [12, 35],
                                   "planners": ["wastar", "astar"]})
    assert r.status_code == 200
    res = r.json()["results"]
    assert res[0]["error"] == "wastar went wrong" and not res[0]["found"]
    assert res[1]["found"] and res[1]["error"] is None
    # the PNG export draws the failed panel too
    monkeypatch.undo()
    r = client.post("/export/png", json=req)
    assert r.status_code == 200 and r.content[:4] == b"\x89PNG"


def test_every_error_body_is_error_json(client: TestClient) -> None:
    cases = [
        (client.get("/no-such-route"), 404, "no such route: GET /no-such-route"),
        (client.get("/static/missing.js"), 404, "no such route"),
        (client.get("/plan"), 405, "method GET not allowed on /plan"),
        (client.delete("/health"), 405, "not allowed"),
        (client.post("/plan", content=b"\xff\xfe{", headers={"content-type": "application/json"}),
         400, "not valid JSON in UTF-8"),
        (client.post("/plan", content=b'{"grid": "\xff"}',
                     headers={"content-type": "application/json"}), 400, "not valid JSON"),
        (client.post("/plan", content=b"{", headers={"content-type": "application/json"}),
         422, "not valid JSON"),
        (client.get("/maps/tmp-task?index=abc"), 422, "index"),
        (client.post("/plan"), 422, "Field required"),
    ]
    for r, status, needle in cases:
        assert r.status_code == status, (r.request.url, r.text)
        body = r.json()
        assert list(body) == ["error"] and needle in body["error"], body
    assert client.get("/plan").headers["allow"] == "POST"  # 405 keeps its Allow header


def test_exports_with_any_map_name(client: TestClient) -> None:
    import re
    from urllib.parse import unquote

    rows = _wall_grid()
    tasks = [{"start": [12, 5], "goal": [12, 35]}]
    for name, stem in (("карта-1.map", "карта-1"), ('a"; filename="x.exe.map', 'a"; filename="x.exe'),
                       ("naïve\\map.map", "naïve\\map"), ("地图.map", "地图")):
        r = client.post("/export/scen", json={"grid": rows, "tasks": tasks, "map_name": name})
        assert r.status_code == 200, r.text
        m = re.fullmatch(r"attachment; filename=\"([A-Za-z0-9._ -]+)\"; "
                         r"filename\*=UTF-8''([A-Za-z0-9%._~-]+)", r.headers["content-disposition"])
        assert m, r.headers["content-disposition"]
        assert m.group(1).endswith(".scen") and unquote(m.group(2)) == stem + ".scen"
        assert parse_scen(r.text)[0].map == name  # the body names the map as given


def test_host_header_is_checked(playground: Playground) -> None:
    from transpath.web.app import allowed_hosts_for, host_allowed

    local = TestClient(create_app(playground=playground), base_url="http://localhost:8000")
    assert local.get("/health").status_code == 200
    for host in ("127.0.0.1:8000", "[::1]:8000", "LOCALHOST"):
        assert local.get("/health", headers={"host": host}).status_code == 200, host
    r = local.get("/health", headers={"host": "rebind.attacker.example:8000"})
    assert r.status_code == 400 and "DNS-rebinding" in r.json()["error"]
    assert local.post("/plan", json={}, headers={"host": "evil.example"}).status_code == 400
    # told otherwise: an extra name, or any name
    extra = TestClient(create_app(playground=playground,
                                  allowed_hosts=allowed_hosts_for("127.0.0.1", ["pg.example"])),
                       base_url="http://pg.example")
    assert extra.get("/health").status_code == 200
    assert extra.get("/health", headers={"host": "evil.example"}).status_code == 400
    anyhost = TestClient(create_app(playground=playground, allowed_hosts=None),
                         base_url="http://evil.example")
    assert anyhost.get("/health").status_code == 200
    # a wildcard bind answers IP literals and this machine's names, not other names
    wild = allowed_hosts_for("0.0.0.0")
    assert host_allowed("192.168.1.20:8000", wild) and host_allowed("[fe80::1]:80", wild)
    assert host_allowed("localhost", wild) and not host_allowed("evil.example", wild)
    assert host_allowed("a.b.example", ["*.b.example"]) and not host_allowed("b.example.com",
                                                                             ["*.b.example"])
    # which binds warn (serve): anything but loopback
    from transpath.web.app import is_loopback

    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert is_loopback("127.0.0.2") and not is_loopback("0.0.0.0") and not is_loopback("::")
    assert not is_loopback("192.168.1.2") and not is_loopback("myhost.example")
    assert not host_allowed(None, wild) and not host_allowed("", wild)


def test_tasks_carry_the_length_under_each_move_rule(client: TestClient) -> None:
    ex = client.get("/maps/examples/example").json()
    g = grid_from_rows(ex["grid"])
    differ = 0
    for t in ex["tasks"]:
        cc = astar(g, t["start"], t["goal"]).cost
        nocc = astar(g, t["start"], t["goal"], corner_cutting=False).cost
        assert t["lengths"]["corner_cutting"] == pytest.approx(cc)
        assert t["lengths"]["no_corner_cutting"] == pytest.approx(nocc)
        assert t["optimal_length"] == pytest.approx(nocc, abs=1e-6)  # the .scen's rule
        differ += abs(cc - nocc) > 1e-6
    assert differ > 0  # the example's tasks show the difference
    text = "type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n"
    scen = "version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\t3.82842712\n"
    up = client.post("/maps/upload", json={"map_text": text, "scen_text": scen}).json()
    small = grid_from_rows(up["grid"])
    lengths = up["tasks"][0]["lengths"]
    assert lengths["no_corner_cutting"] == pytest.approx(5.0)  # round the wall's end
    assert lengths["corner_cutting"] == pytest.approx(astar(small, (0, 0), (2, 3)).cost)
    assert lengths["corner_cutting"] < 5
    # a .scen too large to re-check keeps only its own length (the page names its rule)
    pg = Playground(PlaygroundConfig(precision="fp32", max_search_cells=10))
    assert pg.parse_upload(text, scen)["tasks"][0]["lengths"] is None


def test_palette_is_one_source(client: TestClient) -> None:
    import re
    from importlib import resources

    from transpath import palette, plot

    assert client.get("/palette").json() == palette.palette()
    assert plot.PATH == palette.rgb01(palette.PATH) and plot.START == palette.rgb01(palette.START)
    # the page draws grids only with the served palette: no colour literals of its own
    js = resources.files("transpath.web").joinpath("static/app.js").read_text()
    assert "/palette" in js
    assert not re.search(r"#[0-9a-fA-F]{3,6}\b|rgb\(\d|\[\s*\d+\s*,\s*\d+\s*,\s*\d+\s*\]", js)


def test_serve_cli_serves_warns_off_loopback_checks_hosts_and_ctrl_c_exits_130() -> None:
    """One real `transpath serve` on every interface: the warning, the Host check with
    --allowed-host, and Ctrl-C's clean exit 130 (no traceback)."""
    import signal
    import subprocess
    import sys
    import time

    import httpx2

    p = subprocess.Popen([sys.executable, "-m", "transpath.cli", "serve", "--host", "0.0.0.0",
                          "--port", "0", "--threads", "1", "--allowed-host", "pg.example"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        assert line.startswith("transpath playground on http://0.0.0.0:"), line
        port = int(line.split()[3].rstrip("/").rsplit(":", 1)[1])
        url = f"http://127.0.0.1:{port}/health"
        deadline = time.time() + 60
        while True:
            try:
                r = httpx2.get(url, timeout=2)
                break
            except httpx2.HTTPError:
                assert time.time() < deadline and p.poll() is None, p.stderr.read()
                time.sleep(0.1)
        assert r.status_code == 200
        assert httpx2.get(url, headers={"host": "pg.example"}, timeout=5).status_code == 200
        r = httpx2.get(url, headers={"host": "rebound.example"}, timeout=5)
        assert r.status_code == 400 and "DNS-rebinding" in r.json()["error"]
        p.send_signal(signal.SIGINT)
        assert p.wait(30) == 130
        err = p.stderr.read()
        assert "warning: --host 0.0.0.0" in err and "no authentication" in err, err
        assert "Traceback" not in err
    finally:
        if p.poll() is None:
            p.kill()
