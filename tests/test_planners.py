"""Planners: names, weights loading, learned planning on small grids, oracle planners."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from transpath.errors import TranspathError
from transpath.grid import path_cost
from transpath.nn.model import ModelConfig, TransPathNet, h_scale
from transpath.nn.weights import save_weights
from transpath.planning.network import resolve_precision, shipped_weights_path
from transpath.planning.planners import (
    PLANNER_NAMES,
    Planner,
    ground_truth_map,
    planner_spec,
    resolve_planner,
)
from transpath.search import astar, dijkstra

torch.set_num_threads(1)


def tiny_model(mode: str, seed: int = 0) -> TransPathNet:
    """A small random-init network (fast on CPU)."""
    torch.manual_seed(seed)
    cfg = ModelConfig.preset("compact", mode, widths=(8, 8, 16, 16), n_transformer_blocks=1)
    return TransPathNet(cfg).eval()


@pytest.fixture(scope="session")
def weights_dir(tmp_path_factory):
    """ppm/cf/h.safetensors with tiny random-init networks."""
    d = tmp_path_factory.mktemp("weights")
    for i, mode in enumerate(("ppm", "cf", "h")):
        save_weights(d / f"{mode}.safetensors", tiny_model(mode, seed=i),
                     extra_metadata={"corner_cutting": True})
    return d


def random_tasks(n: int, shape: tuple[int, int], density: float, seed: int):
    """``n`` solvable random tasks: (grids (n, H, W), starts (n, 2), goals (n, 2))."""
    rng = np.random.default_rng(seed)
    grids, starts, goals = [], [], []
    while len(grids) < n:
        g = rng.random(shape) < density
        free = np.argwhere(~g)
        s, t = free[rng.choice(len(free), 2, replace=False)]
        if astar(g, s, t).found:
            grids.append(g)
            starts.append(s)
            goals.append(t)
    return np.stack(grids), np.array(starts), np.array(goals)


def bugtrap() -> tuple[np.ndarray, tuple[int, int], tuple[int, int]]:
    """A 32x32 map with a U-shaped trap around the start, open away from the goal."""
    g = np.zeros((32, 32), dtype=bool)
    g[6:27, 20] = True   # wall facing the goal
    g[6, 6:21] = True    # top arm
    g[26, 6:21] = True   # bottom arm
    return g, (16, 16), (16, 30)


def check_path(grid, start, goal, res, corner_cutting=True):
    assert res.found
    assert tuple(res.path[0]) == tuple(start) and tuple(res.path[-1]) == tuple(goal)
    assert path_cost(grid, res.path, corner_cutting) == pytest.approx(res.cost, abs=1e-9)


# --------------------------------------------------------------------------- names


def test_planner_names_and_bounds():
    specs = {n: planner_spec(n) for n in PLANNER_NAMES}
    assert specs["astar"].bound == 1.0 and specs["astar"].mode is None
    assert specs["wastar"].bound == 2.0 and specs["wastar"].weight == 2.0
    assert specs["focal-ppm"].bound == 2.0 and specs["focal-ppm"].mode == "ppm"
    assert specs["gbfs-ppm"].bound is None
    assert specs["wastar-cf"].mode == "cf" and specs["astar-hl"].mode == "h"
    assert all(specs[n].oracle and not specs[n].learned for n in PLANNER_NAMES if "oracle" in n)
    assert [n for n in PLANNER_NAMES if specs[n].learned] == [
        "wastar-cf", "wastar-ppm", "focal-ppm", "gbfs-ppm", "astar-hl", "neural-astar"]
    wp = specs["wastar-ppm"]
    assert (wp.algorithm, wp.mode, wp.weight, wp.bound) == ("wastar_cf", "ppm", 2.0, 2.0)
    w3 = planner_spec("wastar-ppm-w3")
    assert (w3.name, w3.weight, w3.bound) == ("wastar-ppm-w3", 3.0, 3.0)
    assert planner_spec("wastar-ppm", weight=2).name == "wastar-ppm"
    na = specs["neural-astar"]
    assert (na.algorithm, na.mode, na.bound) == ("astar_costmap", "cost", None)
    w4 = planner_spec("focal-ppm-w4")
    assert (w4.name, w4.weight, w4.bound, w4.algorithm) == ("focal-ppm-w4", 4.0, 4.0,
                                                             "focal_fhat")
    p4 = planner_spec("focal-ppm-paper-w4")  # the paper's ablation row
    assert (p4.weight, p4.bound, p4.algorithm) == (4.0, 4.0, "focal_search")
    assert planner_spec("focal-ppm", weight=4).name == "focal-ppm-w4"
    assert planner_spec("oracle-focal-ppm-w1.5").bound == 1.5
    assert planner_spec("wastar-w2").name == "wastar"


def test_planner_name_grammar():
    from transpath.algorithms import PlannerName

    p = PlannerName.parse("official-gbfs-ppm")
    assert (p.label, p.spec.name, p.weights) == ("official-gbfs-ppm", "gbfs-ppm", "official")
    assert PlannerName.parse("gbfs-ppm@official").label == "official-gbfs-ppm"
    f = PlannerName.parse("focal-ppm-w4@runs/cnn.safetensors")
    assert (f.label, f.spec.weight, f.weights) == ("focal-ppm-w4@cnn", 4.0, "runs/cnn.safetensors")
    g = PlannerName.parse("focal-ppm", weight=3, weights="x.safetensors")
    assert (g.label, g.spec.bound, g.weights) == ("focal-ppm-w3", 3.0, "x.safetensors")
    assert PlannerName.parse(" wastar-w2 ").label == "wastar"
    assert PlannerName.parse("focal", weight=3).spec.algorithm == "focal_search"
    for bad, msg in (("official-astar-hl", "official weights exist only"),
                     ("official-oracle-gbfs-ppm", "uses no network"),
                     ("astar@x.safetensors", "uses no network"),
                     ("gbfs-ppm@", "nothing after"),
                     ("official-gbfs-ppm@x.safetensors", "official weights"),
                     ("gbfs-ppm@x.safetensors", "drop --weights"),
                     ("", "empty planner name")):
        with pytest.raises(TranspathError, match=msg):
            PlannerName.parse(bad, weights="y.safetensors" if "drop" in msg else None)
    with pytest.raises(TranspathError, match="uses no network"):
        PlannerName.parse("astar", weights="official")


@pytest.mark.parametrize("name", ["dijkstra", "astar", "wastar", "focal", "gbfs", "theta",
                                  "jps", "jps_plus"])
def test_classic_planners_plan_as_the_solve_algorithms(name, monkeypatch):
    """Every algorithm of ``transpath solve`` is a planner without a learned map: the same
    results as :func:`transpath.search.solve`, and the plot's expanded mask comes with the
    first task's result (each task searched once)."""
    import transpath.search as S
    from transpath.assets import example_map, example_scen
    from transpath.io import read_map, read_scen
    from transpath.planning.planners import plan_on_grid

    grid = read_map(example_map())
    tasks = [(e.start, e.goal) for e in read_scen(example_scen())] * 6  # 72: two chunks
    searched = []
    real = S.search_batch

    def counting(*a, **k):
        searched.append(len(a[2]))
        return real(*a, **k)

    monkeypatch.setattr(S, "search_batch", counting)
    weight = 3.0 if name in ("wastar", "focal") else None
    p = Planner(name, corner_cutting=False, weight=weight)
    res = plan_on_grid(p, grid, tasks, expanded_first=True)
    assert sum(searched) == len(tasks)
    assert p.spec.bound == {"wastar": 3.0, "focal": 3.0, "gbfs": None}.get(name, 1.0)
    for i, ((s, t), r) in enumerate(zip(tasks[:12], res, strict=False)):
        ref = S.solve(grid, s, t, name, weight=weight, corner_cutting=False,
                      return_expanded=i == 0)
        assert (r.found, r.cost, r.expansions, r.scanned) == (
            ref.found, ref.cost, ref.expansions, ref.scanned), (name, i)
        np.testing.assert_array_equal(r.path, ref.path)
        assert r.predicted is None and r.network_ms == 0.0
        if i == 0:
            np.testing.assert_array_equal(r.expanded, ref.expanded)
        else:
            assert r.expanded is None


@pytest.mark.parametrize("name", ["nope", "oracle-astar", "gbfs-ppm-w3", "focal-ppm-w0.5",
                                  "oracle-wastar", "oracle-neural-astar", "neural-astar-w2", "",
                                  "astar-w2", "oracle-focal", "oracle-dijkstra", "gbfs-w2"])
def test_bad_planner_names(name):
    with pytest.raises(TranspathError, match="planner"):
        planner_spec(name)


def test_model_requirements(weights_dir):
    with pytest.raises(TranspathError, match="needs a 'ppm' network"):
        Planner("focal-ppm")
    with pytest.raises(TranspathError, match="needs a 'ppm' network"):
        Planner("gbfs-ppm", tiny_model("cf"))
    with pytest.raises(TranspathError, match="uses no network"):
        Planner("astar", tiny_model("ppm"))
    with pytest.raises(TranspathError, match="uses no network"):
        Planner.from_pretrained("wastar", weights_dir / "ppm.safetensors")
    with pytest.raises(TranspathError, match="predicts 'cf' maps"):
        Planner.from_pretrained("focal-ppm", weights_dir / "cf.safetensors")
    with pytest.raises(TranspathError, match="no such file"):
        Planner.from_pretrained("focal-ppm", weights_dir / "missing.safetensors")
    with pytest.raises(TranspathError, match="precision"):
        Planner("focal-ppm", tiny_model("ppm"), precision="fp8")


def test_missing_shipped_weights_clear_error(monkeypatch, tmp_path):
    import transpath.planning.network as P

    monkeypatch.setattr(P, "shipped_weights_path",
                        lambda mode, cc=True: tmp_path / f"{mode}.safetensors")
    with pytest.raises(TranspathError, match=r"no shipped weights.*transpath train.*--weights"):
        Planner.from_pretrained("focal-ppm")
    assert Planner.from_pretrained("astar").name == "astar"  # no network, no weights needed
    # cf and h ship as one two-head file
    assert shipped_weights_path("cf").name == shipped_weights_path("h").name == "field.safetensors"
    assert shipped_weights_path("ppm").name == "ppm.safetensors"


def test_shipped_weights_follow_the_move_rule():
    # without corner cutting the weights trained under that rule are picked
    assert shipped_weights_path("ppm", corner_cutting=False).name == "ppm_nocc.safetensors"
    assert shipped_weights_path("cf", corner_cutting=False).name == "field.safetensors"
    p = Planner.from_pretrained("gbfs-ppm", corner_cutting=False)
    assert p.weights_source == "shipped ppm_nocc.safetensors"
    assert p.weights_metadata["corner_cutting"] == "false"
    assert Planner.from_pretrained("gbfs-ppm").weights_source == "shipped ppm.safetensors"


def test_weights_in_dir_prefers_the_mode_file_then_the_shared_one(tmp_path):
    from transpath.planning.network import weights_in_dir

    assert weights_in_dir(tmp_path, "cf") is None
    (tmp_path / "field.safetensors").write_bytes(b"x")
    assert weights_in_dir(tmp_path, "cf").name == "field.safetensors"
    assert weights_in_dir(tmp_path, "h").name == "field.safetensors"
    assert weights_in_dir(tmp_path, "ppm") is None
    (tmp_path / "cf.safetensors").write_bytes(b"x")
    assert weights_in_dir(tmp_path, "cf").name == "cf.safetensors"
    (tmp_path / "multi.safetensors").write_bytes(b"x")  # the removed three-head mode's file
    assert weights_in_dir(tmp_path, "ppm") is None
    with pytest.raises(TranspathError, match="mode"):
        weights_in_dir(tmp_path, "nope")


def test_official_missing_is_clear(monkeypatch, tmp_path):
    monkeypatch.setenv("TRANSPATH_CACHE", str(tmp_path))
    with pytest.raises(TranspathError, match="fetch-official"):
        resolve_planner("official-focal-ppm")
    with pytest.raises(TranspathError, match="no h\\* model"):
        Planner.from_pretrained("astar-hl", "official")
    with pytest.raises(TranspathError, match="official weights exist only"):
        resolve_planner("official-astar-hl")


# --------------------------------------------------------------------------- learned


@pytest.mark.parametrize("name", ["wastar-cf", "focal-ppm", "gbfs-ppm", "astar-hl",
                                  "focal-ppm-w4", "wastar-ppm", "wastar-ppm-w4"])
def test_learned_planners_valid_paths_and_bounds(weights_dir, name):
    grids, starts, goals = random_tasks(6, (32, 32), 0.25, seed=1)
    spec = planner_spec(name)
    p = Planner.from_pretrained(name, weights_dir / f"{spec.mode}.safetensors", device="cpu")
    assert p.weights_source.endswith(f"{spec.mode}.safetensors")
    results = p.plan_batch(grids, starts, goals)
    assert len(results) == 6
    for g, s, t, r in zip(grids, starts, goals, results, strict=True):
        check_path(g, s, t, r)
        opt = astar(g, s, t).cost
        assert r.cost >= opt - 1e-9
        if spec.bound is not None:
            assert r.cost <= spec.bound * opt + 1e-9
        assert r.predicted.shape == g.shape and r.predicted.dtype == np.float32
    # the batch's network and search times are shared equally by its tasks
    assert results[0].network_ms > 0
    assert len({(r.network_ms, r.search_ms) for r in results}) == 1
    assert all(r.network_ms == 0.0 for r in Planner("astar").plan_batch(grids, starts, goals))


def test_wastar_ppm_is_astar_on_the_ppm_weighted_heuristic():
    """WA*+PPM (the cf kernel on ppm_cf) against A* on the explicit heuristic map
    octile * (w - (w - 1) * PPM): the same search, two implementations. PPM 1 everywhere
    is A*, PPM 0 everywhere is WA* with the planner's weight; any PPM keeps cost <= w x
    optimal."""
    from transpath.grid import octile_map
    from transpath.planning.planners import ppm_cf
    from transpath.search import search_batch

    grids, starts, goals = random_tasks(12, (40, 40), 0.3, seed=7)
    rng = np.random.default_rng(3)
    for w in (2.0, 3.5):
        p = Planner("wastar-ppm", tiny_model("ppm"), weight=w, device="cpu", safeguard=False)
        ppms = [rng.random(g.shape).astype(np.float32) ** 3 for g in grids]
        res = p.plan_batch(grids, starts, goals, maps=ppms)
        hmaps = [(octile_map(g.shape, t) * (w - (w - 1) * m)).astype(np.float32)
                 for g, t, m in zip(grids, goals, ppms, strict=True)]
        ref = search_batch("astar_heuristic", list(grids), starts, goals, hmaps)
        opt = [astar(g, s, t).cost for g, s, t in zip(grids, starts, goals, strict=True)]
        for r, q, o in zip(res, ref, opt, strict=True):
            assert r.cost == pytest.approx(q.cost, abs=1e-9)
            assert abs(r.expansions - q.expansions) <= max(2, q.expansions // 50)
            assert o - 1e-9 <= r.cost <= w * o + 1e-9
        # PPM 1: A*'s heuristic (optimal); PPM 0: WA*'s. The cf kernel adds a float h to
        # the exact g, so it breaks some of the ties that A*'s exact octile f keeps
        # (search/_kernels.py): the counts are compared in total, to 8%
        ones = p.plan_batch(grids, starts, goals, maps=[np.ones(g.shape, np.float32) for g in grids])
        zeros = p.plan_batch(grids, starts, goals, maps=[np.zeros(g.shape, np.float32) for g in grids])
        a = search_batch("astar", list(grids), starts, goals)
        wa = search_batch("wastar", list(grids), starts, goals, weight=w)
        assert [r.cost for r in ones] == pytest.approx([r.cost for r in a], abs=1e-9)
        for mine, theirs in ((ones, a), (zeros, wa)):
            got, want = sum(r.expansions for r in mine), sum(r.expansions for r in theirs)
            assert abs(got - want) <= 0.08 * want, (w, got, want)
        assert sum(r.expansions for r in zeros) < 0.8 * sum(r.expansions for r in a)
    cf = ppm_cf(np.array([[0.0, 0.5, 1.0, 2.0, -1.0]]), 2.0)
    assert cf.dtype == np.float32 and cf.tolist()[0] == pytest.approx([0.5, 1 / 1.5, 1, 1, 0.5])


def test_focal_ppm_orders_focal_by_wastar_ppms_f():
    """FS+PPM is Focal Search (bound w) whose FOCAL goes in the order of
    g + octile x (w - (w - 1) PPM) - c x L x (PPM - FOCAL_DETOUR x detour), c by the PPM's
    ambiguity: the map, the detour and the ambiguity match their definitions; the planner is
    the focal_fhat search on that map (focal-ppm-paper: focal_search on the PPM); focal_fhat
    with a zero map is A* exactly; the bound (w x optimal) holds whatever the map; the
    pyramid's PPM is searched in the paper's order."""
    from transpath.algorithms import (
        FOCAL_DETOUR,
        FOCAL_PPM,
        FOCAL_PPM_SURE,
        FOCAL_SURE_AMBIGUITY,
    )
    from transpath.grid import octile
    from transpath.planning.planners import (
        detour,
        detour_score,
        focal_fhat_map,
        focal_ppm_weight,
        ppm_ambiguity,
        search_algorithms,
        search_maps,
    )
    from transpath.search import search_batch

    d = detour((9, 13), (1, 2), (7, 11))
    assert d.dtype == np.float32 and d.shape == (9, 13)
    base = octile((1, 2), (7, 11))
    for r, c in np.ndindex(9, 13):
        want = (octile((1, 2), (r, c)) + octile((r, c), (7, 11)) - base) / base
        assert d[r, c] == pytest.approx(want, abs=1e-5)
    assert d[1, 2] == d[7, 11] == d[4, 5] == pytest.approx(0.0, abs=1e-6)  # on the route
    assert d[8, 0] > d[6, 3] > 0
    assert detour((3, 3), (1, 1), (1, 1)).max() == pytest.approx(2 * octile((1, 1), (0, 0)))
    ppm = np.random.default_rng(0).random((9, 13)).astype(np.float32)
    assert np.array_equal(detour_score(ppm, (1, 2), (7, 11), 0.0), ppm)
    assert np.allclose(detour_score(ppm, (1, 2), (7, 11)), ppm - FOCAL_DETOUR * d, atol=1e-6)
    for w, cw in ((2.0, FOCAL_PPM), (3.0, FOCAL_PPM), (2.0, FOCAL_PPM_SURE)):
        m = focal_fhat_map(ppm, (1, 2), (7, 11), w, cw)  # WA*+PPM's f minus the near-tie term
        assert m.dtype == np.float32 and m.shape == ppm.shape
        for r, c in np.ndindex(9, 13):
            h = octile((r, c), (7, 11))
            want = -(w - 1) * (1 - ppm[r, c]) * h + cw * base * (
                ppm[r, c] - FOCAL_DETOUR * d[r, c])
            assert m[r, c] == pytest.approx(want, abs=1e-4)
    # c: trust a crisp PPM (few free cells strictly between 0.1 and 0.9), hedge a blurry one
    blocked = np.zeros((10, 10), bool)
    blocked[:, :5] = True
    crisp = np.where(np.arange(100).reshape(10, 10) % 7 == 0, 1.0, 0.0).astype(np.float32)
    crisp[0, 9] = 0.5  # one ambiguous free cell of 50
    assert ppm_ambiguity(crisp, blocked) == pytest.approx(1 / 50)
    assert ppm_ambiguity(crisp) == pytest.approx(1 / 100)
    assert ppm_ambiguity(crisp, np.ones((10, 10), bool)) == 0.0
    assert 1 / 50 <= FOCAL_SURE_AMBIGUITY < 0.5
    assert focal_ppm_weight(crisp, blocked) == FOCAL_PPM_SURE
    assert focal_ppm_weight(np.full((10, 10), 0.5, np.float32), blocked) == FOCAL_PPM

    grids, starts, goals = random_tasks(12, (40, 40), 0.3, seed=5)
    zeros = [np.zeros(g.shape, np.float32) for g in grids]
    a = search_batch("astar", list(grids), starts, goals)
    z = search_batch("focal_fhat", list(grids), starts, goals, zeros, weight=2.0)
    assert [r.expansions for r in z] == [r.expansions for r in a]
    assert all(np.array_equal(x.path, y.path) for x, y in zip(z, a, strict=True))
    rng = np.random.default_rng(2)
    ppms = [rng.random(g.shape).astype(np.float32) ** 2 for g in grids]
    opt = [r.cost for r in a]
    ppms[0] = np.where(ppms[0] > 0.5, 1.0, 0.0).astype(np.float32)  # a crisp one: c = SURE
    cws = [focal_ppm_weight(m, g) for m, g in zip(ppms, grids, strict=True)]
    assert cws[0] == FOCAL_PPM_SURE and set(cws[1:]) == {FOCAL_PPM}

    def fhat(w):
        return [focal_fhat_map(m, s, t, w, c)
                for m, s, t, c in zip(ppms, starts, goals, cws, strict=True)]

    for name, alg, w, maps in (("focal-ppm", "focal_fhat", 2.0, fhat(2.0)),
                               ("focal-ppm-w3", "focal_fhat", 3.0, fhat(3.0)),
                               ("focal-ppm-paper", "focal_search", 2.0, ppms)):
        p = Planner(name, tiny_model("ppm"), device="cpu", safeguard=False)
        got = p.plan_batch(grids, starts, goals, maps=ppms)
        ref = search_batch(alg, list(grids), starts, goals, maps, weight=w)
        assert [r.expansions for r in got] == [r.expansions for r in ref]
        assert all(np.array_equal(x.path, y.path) for x, y in zip(got, ref, strict=True))
        assert all(o - 1e-9 <= r.cost <= w * o + 1e-9 for r, o in zip(got, opt, strict=True))
    for scale in (-50.0, 50.0):  # a map that fights f: the bound still holds
        wild = search_batch("focal_fhat", list(grids), starts, goals,
                            [scale * m for m in ppms], weight=1.5)
        assert all(o - 1e-9 <= r.cost <= 1.5 * o + 1e-9 for r, o in zip(wild, opt, strict=True))
    paper = Planner("focal-ppm-paper", tiny_model("ppm"), device="cpu", safeguard=False)
    new = Planner("focal-ppm", tiny_model("ppm"), device="cpu", safeguard=False)
    assert [r.expansions for r in paper.plan_batch(grids, starts, goals, maps=ppms)] != \
        [r.expansions for r in new.plan_batch(grids, starts, goals, maps=ppms)]
    assert "focal-ppm-paper" not in PLANNER_NAMES  # offered by name, not evaluated by default
    # the pyramid's PPM (grids above the network's side) is searched as it is, in the paper's order
    spec = planner_spec("focal-ppm")
    kept = search_maps(spec, ppms[:2], starts[:2], goals[:2], pyramid=[True, False])
    assert kept[0] is ppms[0] and not np.array_equal(kept[1], ppms[1])
    assert search_algorithms(spec, [True, False], 2) == ["focal_search", "focal_fhat"]
    assert search_algorithms(planner_spec("gbfs-ppm"), [True], 1) == ["gbfs"]
    big = Planner("focal-ppm", tiny_model("ppm"), device="cpu")
    assert big.uses_pyramid((200, 200)) and not big.uses_pyramid((64, 64))


def test_astar_hl_weights_the_learned_h():
    """A*+HL searches f = g + w * h (w = 1.02 by default; astar-hl-w1: the plain one),
    exactly A* on the scaled map; its name keeps no bound (the learned h is not admissible)."""
    from transpath.algorithms import HL_WEIGHT
    from transpath.search import search_batch

    assert planner_spec("astar-hl").weight == HL_WEIGHT == 1.02
    assert planner_spec("astar-hl").bound is None and planner_spec("astar-hl-w1").bound is None
    assert planner_spec("astar-hl-w1").name == "astar-hl-w1"
    grids, starts, goals = random_tasks(10, (40, 40), 0.3, seed=11)
    hs = [np.where(np.isfinite(d := dijkstra(g, tuple(t))), d, 0.0).astype(np.float32)
          for g, t in zip(grids, goals, strict=True)]
    rng = np.random.default_rng(0)
    noisy = [h * rng.uniform(0.9, 1.1, h.shape).astype(np.float32) for h in hs]
    for name, w in (("astar-hl", 1.02), ("astar-hl-w1", 1.0), ("astar-hl-w1.5", 1.5)):
        p = Planner(name, tiny_model("h"), device="cpu", safeguard=False)
        got = p.plan_batch(grids, starts, goals, maps=noisy)
        ref = search_batch("astar_heuristic", list(grids), starts, goals,
                           [(h * np.float32(w)).astype(np.float32) for h in noisy])
        assert [r.expansions for r in got] == [r.expansions for r in ref]
        assert [r.cost for r in got] == [r.cost for r in ref]
        assert all(np.array_equal(a.path, b.path) for a, b in zip(got, ref, strict=True))
    # the weight changes the search: fewer expansions than the plain one on these maps
    plain = Planner("astar-hl-w1", tiny_model("h"), device="cpu", safeguard=False)
    heavy = Planner("astar-hl-w1.5", tiny_model("h"), device="cpu", safeguard=False)
    e1 = sum(r.expansions for r in plain.plan_batch(grids, starts, goals, maps=noisy))
    e2 = sum(r.expansions for r in heavy.plan_batch(grids, starts, goals, maps=noisy))
    assert e2 < e1


def test_predict_shapes_ranges_and_padding(weights_dir):
    p = Planner.from_pretrained("astar-hl", weights_dir / "h.safetensors", device="cpu")
    grids, starts, goals = random_tasks(3, (32, 32), 0.2, seed=2)
    h = p.predict(grids, starts, goals)
    assert h.shape == (3, 32, 32) and h.dtype == np.float32
    assert h.min() >= 0 and h.max() <= h_scale(32, 32) + 1e-4
    x = np.zeros((1, 2, 32, 32), np.float32)
    x[0, 0] = grids[0]
    x[0, 1, goals[0][0], goals[0][1]] = 1.0  # goal channel only in 'h' mode
    with torch.no_grad():
        raw = p.model(torch.from_numpy(x))[0, 0].numpy()
    np.testing.assert_allclose(h[0], raw * h_scale(32, 32), rtol=1e-5, atol=1e-5)
    # a size the network cannot take (not a multiple of 8) is padded with blocked cells
    odd, so, go = random_tasks(2, (27, 37), 0.2, seed=3)
    ppm = Planner.from_pretrained("gbfs-ppm", weights_dir / "ppm.safetensors", device="cpu")
    maps = ppm.predict(list(odd), so, go)
    assert [m.shape for m in maps] == [(27, 37), (27, 37)]
    assert all(0.0 <= m.min() and m.max() <= 1.0 for m in maps)
    res = ppm.plan_batch([odd[0], grids[0]], np.array([so[0], starts[0]]),
                         np.array([go[0], goals[0]]))
    check_path(odd[0], so[0], go[0], res[0])
    check_path(grids[0], starts[0], goals[0], res[1])


def test_network_runs_once_per_batch_and_maps_skip_it(weights_dir):
    p = Planner.from_pretrained("focal-ppm", weights_dir / "ppm.safetensors", device="cpu",
                                batch_size=4)
    calls = []
    handle = p.model.register_forward_hook(lambda m, i, o: calls.append(i[0].shape[0]))
    grids, starts, goals = random_tasks(10, (16, 16), 0.2, seed=4)
    p.plan_batch(grids, starts, goals)
    assert calls == [4, 4, 2]
    calls.clear()
    given = [np.full((16, 16), 0.5, np.float32)] * 10
    res = p.plan_batch(grids, starts, goals, maps=given)
    assert calls == [] and all(r.network_ms == 0 for r in res)
    handle.remove()


def test_bf16_close_to_fp32(weights_dir):
    grids, starts, goals = random_tasks(4, (32, 32), 0.2, seed=5)
    f32 = Planner.from_pretrained("gbfs-ppm", weights_dir / "ppm.safetensors", device="cpu")
    b16 = Planner.from_pretrained("gbfs-ppm", weights_dir / "ppm.safetensors", device="cpu",
                                  precision="bf16")
    a, b = f32.predict(grids, starts, goals), b16.predict(grids, starts, goals)
    assert np.abs(a - b).max() < 0.05
    assert resolve_precision("auto", "cpu") in ("fp32", "bf16")
    assert resolve_precision("fp32") == "fp32"


def test_plan_single_and_bad_input(weights_dir):
    p = Planner.from_pretrained("wastar-cf", weights_dir / "cf.safetensors", device="cpu")
    g, s, t = bugtrap()
    r = p.plan(g, s, t, return_expanded=True)
    check_path(g, s, t, r)
    assert r.expanded.shape == g.shape and r.expanded.sum() >= 1
    with pytest.raises(ValueError, match="start"):
        p.plan(g, (6, 10), t)  # blocked
    with pytest.raises(ValueError, match="goal"):
        p.plan(g, s, (40, 3))  # out of bounds


# --------------------------------------------------------------------------- oracle


def test_oracle_planners_beat_astar_on_bugtrap():
    g, s, t = bugtrap()
    ref = astar(g, s, t)
    for name in ("oracle-wastar-cf", "oracle-focal-ppm", "oracle-gbfs-ppm", "oracle-astar-hl"):
        r = Planner(name).plan(g, s, t)
        check_path(g, s, t, r)
        assert r.expansions < ref.expansions / 2, (name, r.expansions, ref.expansions)
        assert r.cost <= ref.cost * (1 + 1e-3) + 1e-9, name  # near-optimal with true maps
        assert r.predicted is not None and r.predicted.shape == g.shape
    # A*+HL with the true h* (a perfect heuristic) stays optimal
    hl = Planner("oracle-astar-hl").plan(g, s, t)
    assert hl.cost == pytest.approx(ref.cost)


def test_ground_truth_map_rules():
    ppm = np.array([[1.0, 0.96], [0.94, 0.0]], np.float32)
    np.testing.assert_array_equal(ground_truth_map("ppm", ppm=ppm), np.array([[1, 0.96], [0, 0]], np.float32))
    hs = np.array([[0.0, math.inf], [2.0, 3.0]])
    np.testing.assert_array_equal(ground_truth_map("h", hstar=hs), [[0, 0], [2, 3]])
    with pytest.raises(TranspathError):
        ground_truth_map("cf")


def test_corner_cutting_rule_is_used():
    g = np.zeros((3, 3), bool)
    g[0, 1] = g[1, 0] = True
    free = Planner("oracle-gbfs-ppm", corner_cutting=True).plan(g, (0, 0), (1, 1))
    assert free.cost == pytest.approx(math.sqrt(2))
    strict = Planner("astar", corner_cutting=False).plan(g, (0, 0), (1, 1))
    assert not strict.found and math.isinf(strict.cost)


# --------------------------------------------------------------------------- solve --planner


def test_solve_with_planner(weights_dir, tmp_path, monkeypatch, capsys):
    import json
    import sys

    from transpath.cli import main

    def run(*args):
        monkeypatch.setattr(sys, "argv", ["transpath", "solve", "example", *args])
        try:
            main()
            code = 0
        except SystemExit as e:
            code = e.code or 0
        return code, capsys.readouterr()

    code, cap = run("--planner", "gbfs-ppm", "--weights", str(weights_dir / "ppm.safetensors"),
                    "--limit", "3", "--json")
    assert code == 0
    rows = [json.loads(x) for x in cap.out.strip().splitlines()]
    assert len(rows) == 3 and all(r["found"] and r["cost"] >= r["scen_optimal"] - 1e-4
                                  for r in rows)
    code, cap = run("--planner", "oracle-focal-ppm", "--limit", "2",
                    "--plot", str(tmp_path / "p.png"))
    assert code == 0 and "oracle-focal-ppm" in cap.out
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
    for args, msg in ((["--weights", "official"], "--weights applies to --planner"),
                      (["--planner", "gbfs-ppm", "-a", "focal"], "not both"),
                      (["--planner", "nope"], "unknown name")):
        code, cap = run(*args)
        assert code == 2 and cap.err.strip().splitlines()[-1].startswith("error: ")
        assert msg in cap.err


def test_plan_batch_searches_large_maps_a_few_at_a_time(monkeypatch):
    import transpath.planning.planners as P
    import transpath.search as S
    from transpath.search import chunk_ranges

    assert chunk_ranges([10] * 5, 25) == [(0, 2), (2, 4), (4, 5)]
    assert chunk_ranges([30, 1, 1], 25) == [(0, 1), (1, 3)]  # an oversized item goes alone
    assert chunk_ranges([], 5) == []
    rng = np.random.default_rng(3)
    grids = [rng.random((20, 30)) < 0.2 for _ in range(5)]
    for g in grids:
        g[0, 0] = g[-1, -1] = False
    starts, goals = np.zeros((5, 2), int), np.tile([19, 29], (5, 1))
    maps = [rng.random((20, 30)).astype(np.float32) for _ in range(5)]
    # the safeguard off: its A* fallback on these random maps would be a fourth call
    p = Planner.from_pretrained("gbfs-ppm", corner_cutting=False, safeguard=False)
    whole = p.plan_batch(grids, starts, goals, maps)
    calls = []
    real = S.search_batch

    def counting(*a, **k):
        calls.append(len(a[1]))
        return real(*a, **k)

    monkeypatch.setattr(S, "search_batch", counting)
    monkeypatch.setattr(P, "SEARCH_CHUNK_CELLS", 2 * 600)
    parts = p.plan_batch(grids, starts, goals, maps)
    assert calls == [2, 2, 1]
    for a, b in zip(whole, parts, strict=True):
        assert (a.cost, a.expansions) == (b.cost, b.expansions)
        np.testing.assert_array_equal(a.path, b.path)


def test_every_entry_point_defaults_to_one_precision():
    import importlib
    import inspect

    from transpath.evaluate import core as evaluate
    from transpath.evaluate import demo
    from transpath.evaluate import movingai as evaluate_movingai
    from transpath.evaluate import ood as evaluate_ood
    from transpath.evaluate import suite as evaluate_suite

    cli_eval = importlib.import_module("transpath.cli.evaluate")
    cli_serve = importlib.import_module("transpath.cli.serve")  # the package shadows both
    from transpath.planning.network import DEFAULT_PRECISION
    from transpath.planning.planners import Planner, plan
    from transpath.web.service import PlaygroundConfig

    assert DEFAULT_PRECISION == "fp32"
    funcs = [Planner.__init__, plan, demo.run_demo, evaluate.run_evaluation,
             evaluate_movingai.run_evaluation_movingai, evaluate_ood.run_evaluation_ood,
             evaluate_suite.run_evaluation_suite]
    defaults = {f.__qualname__: inspect.signature(f).parameters["precision"].default
                for f in funcs}
    for f in (cli_eval.evaluate, cli_eval.evaluate_ood, cli_eval.evaluate_movingai,
              cli_eval.evaluate_suite, cli_eval.demo, cli_serve.serve):
        opt = inspect.signature(f).parameters["precision"].default  # a typer OptionInfo
        defaults[f"cli.{f.__name__}"] = getattr(opt, "default", opt)
    defaults["PlaygroundConfig"] = PlaygroundConfig().precision
    assert set(defaults.values()) == {DEFAULT_PRECISION}, defaults


def _constant_field(cf_bias: float, mode: str = "field") -> TransPathNet:
    """A tiny network of ``mode`` whose cf head is the constant (tanh(cf_bias) + 1) / 2
    everywhere (its last convolution zeroed, the bias set); the h head, if any, a constant."""
    model = tiny_model(mode)
    last = [m for m in model.decoder.modules() if isinstance(m, torch.nn.Conv2d)][-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.tensor([cf_bias, 0.3][:last.bias.numel()]))
    return model


def test_wastar_cf_weights_its_heuristic_and_sends_hard_tasks_to_the_h_head():
    """WA*+CF searches f = g + w * octile / cf (w = CF_WEIGHT by default; wastar-cf-w1:
    unweighted). On a network with the h head too (the shipped field), a task whose cf[start]
    (the network's or a given map's) says the path is more than CF_HARD x octile runs A*+HL's
    search on the h head, the others search on w x the mean of both heads' h* (cf_h_map);
    on a cf-only network (the official weights' kind) it is wastar_cf on cf / w exactly."""
    from transpath.algorithms import CF_HARD, CF_WEIGHT, HL_WEIGHT
    from transpath.grid import octile_map
    from transpath.planning.planners import cf_h_map, cf_hard
    from transpath.search import search_batch

    assert planner_spec("wastar-cf").weight == CF_WEIGHT > 1.0
    assert planner_spec("wastar-cf").bound is None and planner_spec("wastar-cf-w1").bound is None
    assert planner_spec("wastar-cf-w1").name == "wastar-cf-w1"
    assert CF_HARD == 2.0
    assert cf_hard(np.full((3, 3), 0.49, np.float32), (1, 1))
    assert not cf_hard(np.full((3, 3), 0.51, np.float32), (1, 1))
    # the mean of the two estimates, times the weight
    cf0 = np.full((5, 5), 0.5, np.float32)
    h0 = np.full((5, 5), 3.0, np.float32)
    got = cf_h_map(cf0, h0, (0, 0), 1.5)
    np.testing.assert_allclose(got, 1.5 * 0.5 * (2 * octile_map((5, 5), (0, 0)) + 3.0),
                               rtol=1e-6)
    assert got.dtype == np.float32
    grids, starts, goals = random_tasks(8, (32, 32), 0.25, seed=5)
    gl = list(grids)

    def same(got, ref):
        assert [r.expansions for r in got] == [r.expansions for r in ref]
        assert [r.cost for r in got] == [r.cost for r in ref]

    for bias, hard in ((-1.0, True), (1.0, False)):  # cf 0.12 / 0.88 everywhere
        model = _constant_field(bias)
        for name, w in (("wastar-cf", CF_WEIGHT), ("wastar-cf-w1", 1.0), ("wastar-cf-w1.6", 1.6)):
            p = Planner(name, model, device="cpu", safeguard=False)
            assert p.two_heads
            cf = p.predict(grids, starts, goals)
            h = p.net.predict("h", grids, starts, goals)[0]
            heads, _ = p.net.predict_heads(("cf", "h"), grids, starts, goals)
            np.testing.assert_array_equal(heads["cf"], cf)  # one pass gives both heads
            np.testing.assert_array_equal(heads["h"], h)
            assert bool(np.all(cf < 0.5)) == hard
            ref_h = search_batch("astar_heuristic", gl, starts, goals,
                                 [m * np.float32(HL_WEIGHT) for m in h])
            ref_both = search_batch("astar_heuristic", gl, starts, goals,
                                    [cf_h_map(c, m, g, w) for c, m, g in zip(cf, h, goals, strict=True)])
            same(p.plan_batch(grids, starts, goals), ref_h if hard else ref_both)
            same(p.plan_batch(grids, starts, goals, maps=cf), ref_h if hard else ref_both)
            # given cf maps decide: a crisp given cf keeps every task off the hard rule
            crisp = [np.full_like(m, 0.9) for m in cf]
            same(p.plan_batch(grids, starts, goals, maps=crisp),
                 search_batch("astar_heuristic", gl, starts, goals,
                              [cf_h_map(c, m, g, w) for c, m, g in zip(crisp, h, goals, strict=True)]))
    # a cf-only network (the official weights' kind) has no h head: the cf search everywhere
    p = Planner("wastar-cf", _constant_field(-1.0, "cf"), device="cpu", safeguard=False)
    assert not p.two_heads
    cf = p.predict(grids, starts, goals)
    same(p.plan_batch(grids, starts, goals),
         search_batch("wastar_cf", gl, starts, goals, [(m / np.float32(CF_WEIGHT)) for m in cf]))
