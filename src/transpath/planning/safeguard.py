"""The learned planners' safeguard: an expansion budget, then A*.

Learned guidance can be wrong on a map unlike any the network saw; then a learned search
can expand many times more nodes than A*. The safeguard (on by default,
``Planner(..., safeguard=False)`` turns it off) bounds that:

1. the learned search runs with an expansion budget ``B``
   (:func:`transpath.search.search_batch`'s ``budgets``);
2. if it expands ``B`` nodes without reaching the goal, A* takes over. For WA*+CF,
   WA*+PPM and A*+HL (A*'s queue, closed nodes re-opened: :data:`RESUMES`) A* goes on from the
   learned search's state (``on_budget="astar"``: its open nodes re-keyed to g + octile,
   its closed ones kept), so the nodes both would expand are paid once; for GBFS+PPM and
   FS+PPM (other queues, GBFS never re-opens) A* plans the task from scratch.

The result then carries an optimal path (A*'s cost), ``fallback=True``, and the
expansions of both phases: a task never costs more than ``B`` plus A*'s expansions
(resumed: usually much less, docs/results session 11), and the report counts
everything that was spent.

The budget is ``B = max(MIN_BUDGET, factor * X)``, per planner (:data:`RULES`), with ``X``:

* ``"octile"``: the octile distance from start to goal (cells);
* ``"estimate"``: the larger of that distance and the network's own estimate of the
  path (:func:`path_estimate`): the summed PPM of the free cells for the PPM planners
  (the expected number of path cells), the predicted h*(start) for A*+HL.

WA*+CF's hard tasks (:func:`transpath.planning.planners.cf_hard`), which run A*+HL's search
on the field network's h head, get A*+HL's rule.

The rules were chosen by simulation from per-task expansions on the generalisation
suite and the TMP test split (``benchmarks/safeguard_sim.py``; docs/results, session 10):
a budget that trips where the learned search is merely slower than hoped costs ``B`` +
A* on tasks where the learned search alone would have beaten A*, so each planner gets
the tightest rule that left its in-distribution numbers unchanged. WA*+CF, whose cf map
can send the search into dead ends that cost 5-17x A*'s expansions on mazes and rooms,
has the tightest; neural-astar and the oracle planners have none.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: the smallest budget (expansions)
MIN_BUDGET = 64
SQRT2 = float(np.sqrt(2.0))


@dataclass(frozen=True)
class BudgetRule:
    """``B = max(MIN_BUDGET, factor * X)``, ``X`` by ``basis`` ('octile' or 'estimate')."""

    basis: str
    factor: float


#: planner base name -> its budget rule (measured: see the module docstring)
RULES: dict[str, BudgetRule] = {
    "wastar-cf": BudgetRule("octile", 32.0),
    "gbfs-ppm": BudgetRule("estimate", 8.0),
    "focal-ppm": BudgetRule("estimate", 32.0),
    "focal-ppm-paper": BudgetRule("estimate", 32.0),  # FS+PPM with the paper's score
    "wastar-ppm": BudgetRule("estimate", 32.0),
    "astar-hl": BudgetRule("estimate", 128.0),
}


#: planner base names whose search goes on as A* at the budget instead of restarting
RESUMES: frozenset[str] = frozenset({"wastar-cf", "wastar-ppm", "astar-hl"})


def octile_distance(starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Octile distances of (N, 2) (row, col) starts and goals: (N,) float64."""
    d = np.abs(np.asarray(starts, np.int64) - np.asarray(goals, np.int64))
    lo = d.min(axis=1)
    return d.max(axis=1) + (SQRT2 - 1.0) * lo


def path_estimate(mode: str, grid: np.ndarray, start: Sequence[int],
                  pmap: np.ndarray) -> float:
    """The network's estimate of one task's path length: for ``mode`` 'ppm' the summed
    PPM over the free cells of ``grid`` ((H, W) bool, True = blocked), for 'h' the
    predicted h* at ``start`` (row, col); 0 for other modes (no estimate)."""
    if mode == "ppm":
        return float(np.asarray(pmap, np.float64)[~grid].sum())
    if mode == "h":
        return float(pmap[int(start[0]), int(start[1])])
    return 0.0


def budgets(planner: str, mode: str, grids: Sequence[np.ndarray], starts: np.ndarray,
            goals: np.ndarray, maps: Sequence[np.ndarray]) -> np.ndarray | None:
    """Per-task expansion budgets ((N,) int64) of the learned planner ``planner`` (a base
    name of :data:`RULES`; None for a planner without a rule)."""
    rule = RULES.get(planner)
    if rule is None:
        return None
    x = octile_distance(starts, goals)
    if rule.basis == "estimate":
        est = np.array([path_estimate(mode, g, s, m)
                        for g, s, m in zip(grids, starts, maps, strict=True)])
        x = np.maximum(x, est)
    b = np.maximum(float(MIN_BUDGET), rule.factor * x)
    return np.minimum(b, float(2**62)).astype(np.int64)
