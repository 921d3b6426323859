"""Ground truth of a pathfinding task: h*, cf, PPM, optimal cost, hardness.

Grids are 2-D ``bool`` arrays indexed (row, col), True = blocked; cells are
(row, col). Moves are 8-connected (cardinal 1, diagonal sqrt(2)); the
``corner_cutting`` flag selects the move rule (see :mod:`transpath.grid`).

Definitions (docs/dataset.md gives the reasoning):

* ``h*(n)``: 8-connected Dijkstra distance from ``n`` to the goal (the move rule
  is symmetric, so a run from the goal gives cost-to-go); ``inf`` on blocked and
  unreachable cells.
* ``cf(n) = octile(n, goal) / h*(n)``; 1 at the goal; **0 on blocked and on
  unreachable cells** (as the official TransPath files have it on blocked cells).
* ``PPM``: 1 on the cells crossed by the Theta* path from start to goal;
  elsewhere ``c(s, g) / (c(s, n) + c(n, g))`` (for the Theta* variants c(s, g) is
  the smaller of the Theta* cost and ``min_n c(s, n) + c(n, g)``, so the ratio never
  exceeds 1), kept where it is
  ``>= threshold`` (0.95) and 0 below. Which costs are used is ``ppm_costs``:

  - ``"theta"`` (default, chosen by measurement): c(s, g) is the Theta* path
    cost; c(s, n) and c(n, g) are any-angle distance *fields* (Theta* with a zero
    heuristic run from s and from g to every cell).
  - ``"theta-over-8conn"``: Theta* c(s, g) over 8-connected c(s, n) + c(n, g).
  - ``"8conn"``: 8-connected distances for all three costs.

* ``optimal_cost`` = h*(start); ``hardness`` = optimal_cost / octile(start, goal).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from transpath.errors import TranspathError, UnreachableGoalError
from transpath.grid import octile, octile_map, validate_cell, validate_grid
from transpath.search import fields as F

#: Selectable PPM cost definitions (see the module docstring).
PPM_COSTS: tuple[str, ...] = ("soft-8conn", "soft-theta", "theta", "theta-over-8conn", "8conn")
#: The default PPM definition (the best-measured candidate, docs/dataset.md).
DEFAULT_PPM_COSTS = "soft-theta"
#: PPM values below this are set to 0 (the official loader's rule).
PPM_THRESHOLD = 0.95
#: A goal must lie in a connected free area of at least this many cells.
MIN_COMPONENT = 32


def check_ppm_costs(costs: str) -> str:
    """Validate a ``ppm_costs`` name; returns it."""
    if costs not in PPM_COSTS:
        raise TranspathError(f"ppm_costs: unknown value {costs!r}; choose one of {', '.join(PPM_COSTS)}")
    return costs


@dataclass(frozen=True)
class TaskGroundTruth:
    """All ground truth of one task. Maps are (H, W), indexed (row, col).

    ``hstar`` float64 (inf on blocked/unreachable), ``cf`` and ``ppm`` float32 in
    [0, 1], ``theta_cells`` bool (cells crossed by the Theta* path).
    """

    hstar: np.ndarray
    cf: np.ndarray
    ppm: np.ndarray
    theta_cells: np.ndarray
    optimal_cost: float
    theta_cost: float
    hardness: float


# --------------------------------------------------------------------------- flat core
# (used by the builder and the torch dataset: no validation, flat C arrays)


def flat_grid(grid: np.ndarray) -> np.ndarray:
    """A grid as the kernels take it: flat, C-contiguous bool."""
    return np.ascontiguousarray(grid, dtype=bool).reshape(-1)


def _path_mask(verts: np.ndarray, h: int, w: int) -> np.ndarray:
    """Flat bool mask of the cells crossed by the any-angle path through the flat
    turning points ``verts`` (:func:`transpath.search.theta_path_cells`)."""
    from transpath.search import theta_path_cells

    mask = np.zeros(h * w, dtype=np.bool_)
    if len(verts):
        cells = theta_path_cells(np.empty((h, w), bool), np.stack(np.divmod(verts, w), axis=1))
        mask[cells[:, 0] * w + cells[:, 1]] = True
    return mask


def cf_flat(dist_g: np.ndarray, h: int, w: int, goal: int) -> np.ndarray:
    """The flat cf map (octile / h*) of an (H*W,) distance field to flat cell ``goal``."""
    octl = octile_map((h, w), divmod(goal, w)).reshape(-1)
    cf = np.zeros(h * w, dtype=np.float32)
    ok = np.isfinite(dist_g) & (dist_g > 0)
    cf[ok] = octl[ok] / dist_g[ok]
    cf[goal] = 1.0
    return cf


#: cost source of c(s, n) + c(n, g) and exponent applied to the ratio, per definition
_PPM_SPEC: dict[str, tuple[str, str, float]] = {
    # name: (numerator c(s,g), fields c(s,n) & c(n,g), power)
    "theta": ("theta", "anyangle", 1.0),
    "theta-over-8conn": ("theta", "8conn", 1.0),
    "8conn": ("8conn", "8conn", 1.0),
    "soft-8conn": ("8conn", "8conn", 10.0),
    "soft-theta": ("theta", "anyangle", 10.0),
}


def ppm_flat(blocked: np.ndarray, h: int, w: int, s: int, g: int, costs: str, cc: bool,
             threshold: float, dist_g8: np.ndarray | None = None
             ) -> tuple[np.ndarray, float, np.ndarray]:
    """Flat float32 PPM, the Theta* cost c(s, g) (inf if unreachable), theta-cell mask."""
    num_kind, field_kind, power = _PPM_SPEC[costs]
    theta_cost, verts = F.theta_route(blocked, h, w, s, g, cc)
    mask = np.zeros(h * w, dtype=np.bool_)
    if not math.isfinite(theta_cost):
        return np.zeros(h * w, dtype=np.float32), theta_cost, mask
    if field_kind == "anyangle":
        # Cells with c(s,n) or c(n,g) above `limit` fall below the threshold anyway;
        # the truncated fields are exact up to it (cells are settled in cost order).
        limit = theta_cost / threshold ** (1.0 / power) * (1 + 1e-6) if threshold > 0 else np.inf
        d_s = F.theta_field(blocked, h, w, s, cc, limit)
        d_g = F.theta_field(blocked, h, w, g, cc, limit)
    else:
        d_g = dist_g8 if dist_g8 is not None else F.distance_field(blocked, h, w, g, cc)
        d_s = F.distance_field(blocked, h, w, s, cc)
    num = theta_cost if num_kind == "theta" else float(d_g[s])
    if num_kind == "theta":
        # Theta* is not optimal: some cell may have c(s,n) + c(n,g) below the Theta*
        # cost, and its ratio would exceed 1 (clipped, it looked like a path cell).
        # Normalise by the cheapest route through any cell instead, so ratio <= 1
        # and only the best routes reach 1.
        den = d_s + d_g
        finite = den[np.isfinite(den)]
        if finite.size:
            num = min(num, float(finite.min()))
    out = np.empty(h * w, dtype=np.float64)
    F.ppm_ratio(num, d_s, d_g, out)
    if power != 1.0:
        out **= power
    if threshold > 0:
        out[out < threshold] = 0.0
    mask = _path_mask(verts, h, w)
    out[mask] = 1.0
    return out.astype(np.float32), theta_cost, mask


# --------------------------------------------------------------------------- public API


def hstar_map(grid: np.ndarray, goal: Sequence[int], *, corner_cutting: bool = True) -> np.ndarray:
    """h*: 8-connected cost-to-go to ``goal`` (row, col); float64 (H, W), inf if blocked/unreachable."""
    g = validate_grid(grid)
    gr, gc = validate_cell(g, goal, "goal")
    h, w = g.shape
    return F.distance_field(flat_grid(g), h, w, gr * w + gc, corner_cutting).reshape(h, w)


def anyangle_distance(grid: np.ndarray, source: Sequence[int], *,
                      corner_cutting: bool = True) -> np.ndarray:
    """Any-angle (Theta*, zero heuristic) path cost from ``source`` to every cell.

    float64 (H, W), Euclidean lengths between cell centres; inf if blocked/unreachable.
    """
    g = validate_grid(grid)
    sr, sc = validate_cell(g, source, "source")
    h, w = g.shape
    return F.theta_field(flat_grid(g), h, w, sr * w + sc, corner_cutting, np.inf).reshape(h, w)


def theta_path_mask(grid: np.ndarray, start: Sequence[int], goal: Sequence[int], *,
                    corner_cutting: bool = True) -> np.ndarray:
    """Bool (H, W) mask of the cells crossed by the Theta* path start -> goal (all False if none)."""
    g = validate_grid(grid)
    s = validate_cell(g, start, "start")
    t = validate_cell(g, goal, "goal")
    h, w = g.shape
    _, verts = F.theta_route(flat_grid(g), h, w, s[0] * w + s[1], t[0] * w + t[1], corner_cutting)
    return _path_mask(verts, h, w).reshape(h, w)


def cf_map(grid: np.ndarray, goal: Sequence[int], *, corner_cutting: bool = True) -> np.ndarray:
    """Correction factor octile(n, goal) / h*(n); float32 (H, W) in [0, 1].

    1 at the goal, 0 on blocked and unreachable cells.
    """
    g = validate_grid(grid)
    gr, gc = validate_cell(g, goal, "goal")
    h, w = g.shape
    dist = F.distance_field(flat_grid(g), h, w, gr * w + gc, corner_cutting)
    return cf_flat(dist, h, w, gr * w + gc).reshape(h, w)


def ppm_map(grid: np.ndarray, start: Sequence[int], goal: Sequence[int], *,
            ppm_costs: str = DEFAULT_PPM_COSTS, threshold: float = PPM_THRESHOLD,
            corner_cutting: bool = True) -> np.ndarray:
    """Path probability map of the task; float32 (H, W) in [0, 1].

    1 on the Theta* path's cells, ``c(s,g) / (c(s,n) + c(n,g))`` elsewhere where it
    is ``>= threshold`` (``threshold=0`` keeps every value), 0 below, on blocked
    and on unreachable cells. ``ppm_costs`` picks the costs (:data:`PPM_COSTS`).
    """
    check_ppm_costs(ppm_costs)
    g = validate_grid(grid)
    s = validate_cell(g, start, "start")
    t = validate_cell(g, goal, "goal")
    h, w = g.shape
    out, _, _ = ppm_flat(flat_grid(g), h, w, s[0] * w + s[1], t[0] * w + t[1], ppm_costs,
                          corner_cutting, float(threshold))
    return out.reshape(h, w)


def task_ground_truth(grid: np.ndarray, start: Sequence[int], goal: Sequence[int], *,
                      ppm_costs: str = DEFAULT_PPM_COSTS, corner_cutting: bool = True
                      ) -> TaskGroundTruth:
    """Every ground-truth map and number of the task (start, goal given as (row, col)).

    Raises :class:`~transpath.errors.UnreachableGoalError` (a ``TranspathError``) if the
    goal is unreachable from the start.
    """
    check_ppm_costs(ppm_costs)
    g = validate_grid(grid)
    s = validate_cell(g, start, "start")
    t = validate_cell(g, goal, "goal")
    h, w = g.shape
    b = flat_grid(g)
    si, gi = s[0] * w + s[1], t[0] * w + t[1]
    dist = F.distance_field(b, h, w, gi, corner_cutting)
    cost = float(dist[si])
    if not math.isfinite(cost):
        raise UnreachableGoalError(f"goal {t} is not reachable from start {s}")
    ppm, theta_cost, mask = ppm_flat(b, h, w, si, gi, ppm_costs, corner_cutting,
                                      PPM_THRESHOLD, dist)
    o = octile(s, t)
    return TaskGroundTruth(
        hstar=dist.reshape(h, w),
        cf=cf_flat(dist, h, w, gi).reshape(h, w),
        ppm=ppm.reshape(h, w),
        theta_cells=mask.reshape(h, w),
        optimal_cost=cost,
        theta_cost=theta_cost,
        hardness=cost / o if o > 0 else 1.0,
    )


def start_candidates(dist_to_goal: np.ndarray, goal: int) -> np.ndarray:
    """Flat indices of the farthest third of the cells reachable from ``goal``.

    ``dist_to_goal`` is the flat h* array. The reachable cells other than the goal
    are ranked by distance; with k = ceil(count / 3), every cell at least as far as
    the k-th farthest is a candidate (ties at the cut are all kept).
    """
    reach = np.flatnonzero(np.isfinite(dist_to_goal))
    reach = reach[reach != goal]
    if reach.size == 0:
        return reach
    d = dist_to_goal[reach]
    k = math.ceil(reach.size / 3)
    cut = np.partition(d, reach.size - k)[reach.size - k]
    return reach[d >= cut - 1e-9]


def components(blocked: np.ndarray, h: int, w: int, corner_cutting: bool
               ) -> tuple[np.ndarray, np.ndarray]:
    """Connected free cells of a flat grid under the move rule: (labels, sizes).

    ``labels`` flat int64 (-1 on blocked cells; components numbered in raster order of
    their first cell), ``sizes[k]`` the size of component ``k``. Without corner cutting
    a diagonal move needs both orthogonal cells free, so components are 4-connected.
    """
    from scipy import ndimage

    st = np.ones((3, 3), bool) if corner_cutting else ndimage.generate_binary_structure(2, 1)
    lab, n = ndimage.label(~np.asarray(blocked, dtype=bool).reshape(h, w), structure=st)
    labels = lab.reshape(-1).astype(np.int64) - 1
    sizes = np.bincount(labels[labels >= 0], minlength=n).astype(np.int64)
    return labels, sizes


def goal_candidates(blocked: np.ndarray, h: int, w: int, corner_cutting: bool,
                    min_component: int = MIN_COMPONENT) -> np.ndarray:
    """Flat indices of free cells in connected areas of >= ``min_component`` cells.

    Falls back to the largest area if none is that big; empty if no area holds
    two cells. (Equivalent to drawing the goal uniformly among free cells and
    redrawing while its area is too small.)
    """
    labels, sizes = components(blocked, h, w, corner_cutting)
    if sizes.size == 0:
        return np.zeros(0, dtype=np.int64)
    ok = sizes >= min_component
    if not ok.any():
        big = int(np.argmax(sizes))
        if sizes[big] < 2:
            return np.zeros(0, dtype=np.int64)
        ok = np.arange(sizes.size) == big
    free = labels >= 0
    cand = np.flatnonzero(free)
    return cand[ok[labels[cand]]]


def sample_tasks(grid: np.ndarray, n: int, rng: np.random.Generator, *,
                 corner_cutting: bool = True, min_component: int = MIN_COMPONENT
                 ) -> list[tuple[tuple[int, int], tuple[int, int], np.ndarray]]:
    """Draw ``n`` tasks on ``grid`` by the dataset's rule.

    Goal uniform among free cells (redrawn while its connected area has fewer than
    ``min_component`` cells); start uniform among the farthest third of the cells
    reachable from the goal (:func:`start_candidates`). Returns a list of
    ``(start, goal, hstar)`` with cells as (row, col) and ``hstar`` flat float64.
    """
    g = validate_grid(grid)
    h, w = g.shape
    b = flat_grid(g)
    goals = goal_candidates(b, h, w, corner_cutting, min_component)
    if goals.size == 0:
        raise TranspathError("grid: no two connected free cells to place a task on")
    out = []
    for _ in range(n):
        gi = int(goals[rng.integers(goals.size)])
        dist = F.distance_field(b, h, w, gi, corner_cutting)
        cand = start_candidates(dist, gi)
        si = int(cand[rng.integers(cand.size)])
        out.append((divmod(si, w), divmod(gi, w), dist))
    return out
