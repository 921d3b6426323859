"""The learned planners' safeguard (transpath.planning.safeguard): expansion budgets, then A*."""

import numpy as np
import pytest

from transpath.errors import TranspathError
from transpath.planning import safeguard
from transpath.planning.planners import Planner
from transpath.search import astar, search_batch


def _wall_grid():
    g = np.zeros((64, 64), dtype=bool)
    g[4:60, 32] = True  # a wall with gaps at the top and bottom
    return g


def test_search_batch_budget_stops_and_matches_unlimited():
    g = _wall_grid()
    s, t = np.array([[32, 5]] * 3), np.array([[32, 60]] * 3)
    full = search_batch("astar", [g] * 3, s, t)
    n = full[0].expansions
    capped = search_batch("astar", [g] * 3, s, t, budgets=[10, n, n + 7])
    assert (capped[0].found, capped[0].expansions) == (False, 10)
    assert capped[0].cost == np.inf and len(capped[0].path) == 0
    for r in capped[1:]:  # a budget the search does not exhaust changes nothing
        assert r.found and r.expansions == n and r.cost == full[0].cost
        assert np.array_equal(r.path, full[0].path)
    score = np.random.default_rng(0).random((3, 64, 64))
    free = search_batch("gbfs", [g] * 3, s, t, score)
    cap = search_batch("gbfs", [g] * 3, s, t, score, budgets=[5, 5, 10**9])
    assert [r.expansions for r in cap[:2]] == [5, 5] and not cap[0].found
    assert cap[2].expansions == free[2].expansions and cap[2].found


@pytest.mark.parametrize("budgets,msg", [([0, 5, 5], "integers >= 1"), ([5, 5], "3 integers"),
                                         ([1.5, 2.0, 3.0], "integers")])
def test_search_batch_rejects_bad_budgets(budgets, msg):
    g = _wall_grid()
    s, t = np.array([[32, 5]] * 3), np.array([[32, 60]] * 3)
    with pytest.raises(TranspathError, match=msg):
        search_batch("astar", [g] * 3, s, t, budgets=budgets)
    with pytest.raises(TranspathError, match="no expansion budget"):
        search_batch("jps", [g] * 3, s, t, budgets=[5, 5, 5])


def test_budget_rules():
    starts, goals = np.array([[0, 0], [10, 10]]), np.array([[0, 10], [13, 14]])
    d = safeguard.octile_distance(starts, goals)
    assert d[0] == pytest.approx(10.0) and d[1] == pytest.approx(4 + 3 * (2 ** 0.5 - 1))
    g = np.zeros((16, 16), dtype=bool)
    g[5, :] = True
    ppm = np.full((16, 16), 0.5, np.float32)
    assert safeguard.path_estimate("ppm", g, (0, 0), ppm) == pytest.approx(0.5 * 240)
    h = np.arange(256, dtype=np.float32).reshape(16, 16)
    assert safeguard.path_estimate("h", g, (2, 3), h) == pytest.approx(35.0)
    b = safeguard.budgets("gbfs-ppm", "ppm", [g, g], starts, goals, [ppm, ppm])
    k = safeguard.RULES["gbfs-ppm"].factor
    assert b.dtype == np.int64 and list(b) == [int(k * 120), int(k * 120)]
    b = safeguard.budgets("wastar-cf", "cf", [g, g], starts, goals, [ppm, ppm])
    k = safeguard.RULES["wastar-cf"].factor
    assert list(b) == [max(safeguard.MIN_BUDGET, int(k * x)) for x in d]
    assert safeguard.budgets("neural-astar", "cost", [g, g], starts, goals, [ppm, ppm]) is None


def test_every_learned_planner_has_a_budget_rule():
    """A learned planner without a rule would run unguarded (the safeguard looks its rule up
    by base name): every planner on a network map has one, Neural A* excepted (documented);
    the variants of one search share its rule."""
    from transpath.algorithms import PLANNERS

    learned = {k for k, v in PLANNERS.items() if v.map in ("ppm", "cf", "h")}
    assert learned - set(safeguard.RULES) == set()
    assert set(safeguard.RULES) <= learned
    assert safeguard.RULES["focal-ppm-paper"] == safeguard.RULES["focal-ppm"]
    assert "neural-astar" not in safeguard.RULES


def _pocket():
    """A U open towards the start, closed towards the goal, and a cf map that says the
    path runs through it."""
    n = 160
    g = np.zeros((n, n), dtype=bool)
    g[10:150, 120] = True
    g[10, 10:121] = True
    g[149, 10:121] = True
    cf = np.full((n, n), 1e-3, np.float32)
    cf[11:149, 11:120] = 1.0
    cf[80, 4] = 1.0  # the start: WA*+CF's hard-task rule (cf[start] < 0.5) does not apply
    return g, (80, 4), (80, 156), cf


@pytest.mark.parametrize("algorithm", ["wastar_cf", "astar_heuristic"])
def test_search_goes_on_as_astar_at_the_budget(algorithm):
    """on_budget='astar': past the budget the search is plain A* from where it stands --
    A*'s optimal cost, and fewer expansions than the budget plus a fresh A*."""
    g, s, t, cf = _pocket()
    hmap = cf if algorithm == "wastar_cf" else np.zeros_like(cf)  # h = 0: Dijkstra-like
    ref = astar(g, s, t)
    free = search_batch(algorithm, [g], np.array([s]), np.array([t]), [hmap])[0]
    budget = 500
    assert free.expansions > budget
    stop = search_batch(algorithm, [g], np.array([s]), np.array([t]), [hmap],
                        budgets=[budget])[0]
    assert not stop.found and stop.expansions == budget
    go = search_batch(algorithm, [g], np.array([s]), np.array([t]), [hmap],
                      budgets=[budget], on_budget="astar")[0]
    assert go.found and go.cost == pytest.approx(ref.cost)
    assert budget < go.expansions < budget + ref.expansions
    # a budget the search does not reach changes nothing
    big = search_batch(algorithm, [g], np.array([s]), np.array([t]), [hmap],
                       budgets=[10 * free.expansions], on_budget="astar")[0]
    assert (big.expansions, big.cost) == (free.expansions, free.cost)
    with pytest.raises(TranspathError, match="cannot go on as A"):
        search_batch("gbfs", [g], np.array([s]), np.array([t]), [cf], budgets=[5],
                     on_budget="astar")
    with pytest.raises(TranspathError, match="on_budget"):
        search_batch(algorithm, [g], np.array([s]), np.array([t]), [hmap], budgets=[5],
                     on_budget="later")


def test_planner_falls_back_to_astar_on_misleading_guidance():
    """A cf map that lures WA*+CF into a dead-end pocket: with the safeguard A* goes on
    from the budget (WA*+CF re-opens, so its state carries over): A*'s optimal cost, at
    less than the budget + a fresh A*'s expansions; without, the learned search alone pays
    for the whole pocket (more than twice A*'s expansions here)."""
    g, start, goal, cf = _pocket()
    on = Planner.from_pretrained("wastar-cf", device="cpu")
    off = Planner.from_pretrained("wastar-cf", device="cpu", safeguard=False)
    ref = astar(g, start, goal)
    r_off = off.plan(g, start, goal, cf)
    r_on = on.plan(g, start, goal, cf)
    budget = int(safeguard.budgets("wastar-cf", "cf", [g], np.array([start]),
                                   np.array([goal]), [cf])[0])
    assert budget < ref.expansions
    assert not r_off.fallback and r_off.expansions > 2 * ref.expansions
    assert r_on.fallback and r_on.found
    assert budget < r_on.expansions < budget + ref.expansions < r_off.expansions
    assert r_on.cost == pytest.approx(ref.cost)
    # the plot's expanded mask: both phases' cells; the numbers as without it
    shown = on.plan(g, start, goal, cf, return_expanded=True)
    assert (shown.expansions, shown.cost, shown.fallback) == (r_on.expansions, r_on.cost, True)
    assert shown.expanded.sum() <= shown.expansions
    assert shown.expanded[tuple(np.asarray(shown.path[:-1]).T)].all()
    # GBFS+PPM does not re-open: past its budget A* plans from scratch, both counted
    gb = Planner.from_pretrained("gbfs-ppm", device="cpu")
    lure = np.full(g.shape, 1e-5, np.float32)
    lure[11:149, 11:120] = 0.01  # a faint pull into the pocket: a small budget
    b_g = int(safeguard.budgets("gbfs-ppm", "ppm", [g], np.array([start]), np.array([goal]),
                                [lure])[0])
    assert b_g < 138 * 109  # less than the pocket GBFS would sweep
    r_g = gb.plan(g, start, goal, lure)
    assert r_g.fallback and r_g.expansions == b_g + ref.expansions
    assert np.array_equal(r_g.path, ref.path)
    # within the budget the safeguard changes nothing (open ground, cf = 1: A*'s order)
    g2 = np.zeros((64, 64), dtype=bool)
    good = np.ones((64, 64), np.float32)
    a, b = on.plan(g2, (3, 2), (60, 50), good), off.plan(g2, (3, 2), (60, 50), good)
    assert not a.fallback and a.expansions == b.expansions and a.cost == b.cost
    assert np.array_equal(a.path, b.path)


def test_evaluation_counts_fallbacks():
    """evaluate's reports count the tasks where the safeguard fell back: summary.json's
    ``fallbacks``, the table's Fallbacks column and tasks.csv's ``fallback`` column."""
    from types import SimpleNamespace

    from transpath.evaluate import evaluate_planners, format_table, tasks_csv

    g, start, goal, lure = _pocket()
    open_grid = np.zeros((64, 64), dtype=bool)
    tasks = [SimpleNamespace(grid=g, start=start, goal=goal, hardness=1.1),
             SimpleNamespace(grid=open_grid, start=(3, 2), goal=(60, 50), hardness=1.1)]
    on = Planner.from_pretrained("wastar-cf", device="cpu")

    def predict_timed(glist, starts, goals):  # the misleading map on the pocket only
        maps = [lure if x.shape == g.shape else np.ones(x.shape, np.float32) for x in glist]
        return maps, 0.0, np.zeros(len(glist), np.int64)

    on.predict_timed = predict_timed
    ev = evaluate_planners(tasks, {"astar": Planner("astar"), "wastar-cf": on},
                           batch_size=2, n_examples=0, progress=False)
    assert ev.fallbacks("wastar-cf").tolist() == [True, False]
    assert not ev.fallbacks("astar").any()
    s = ev.summary()
    assert s["wastar-cf"]["fallbacks"] == 1 and s["astar"]["fallbacks"] is None
    assert ev.subset(np.array([True, False])).summary()["wastar-cf"]["fallbacks"] == 1
    assert type(ev).concat([ev, ev]).summary()["wastar-cf"]["fallbacks"] == 2
    rows = [ln for ln in format_table(ev).splitlines() if ln.startswith("| wastar-cf")]
    assert "| 1 (50.00%) |" in rows[0]
    lines = tasks_csv(ev).splitlines()
    assert lines[0].endswith(",fallback")
    assert [ln.rsplit(",", 1)[1] for ln in lines[1:]] == ["", "1", "", "0"]
