"""The vocabulary of transpath in one place: the search algorithms, the planners and the
grammar of planner names (no heavy imports: the CLI reads it to build its options before
any kernel is compiled).

* :data:`ALGORITHMS`: every search algorithm, one :class:`Algorithm` row each -- its
  kernel (and the best-first kernel's queue and heuristic modes), the per-cell map it
  needs, its default weight, whether it takes a weight, whether it re-opens closed
  nodes, its cost bound. :mod:`transpath.search` runs them from this table.
* :data:`ALIASES`: the short names :func:`transpath.search.solve` and
  :func:`transpath.search.search_batch` also accept (``focal``, ``theta``, ``hl``, ``cf``).
* :data:`PLANNERS`: every planner, an algorithm joined to the per-cell map it searches
  on (a network's head, its ground truth for ``oracle-``, the goal closeness, or none);
  :data:`PLANNER_NAMES`: the planners evaluated and offered by default.
* :func:`planner_spec` (``[oracle-]BASE[-w<weight>]``) and :meth:`PlannerName.parse`
  (``official-`` prefix and ``@official`` / ``@FILE`` suffix on top): the one parser of
  planner names, used by the CLI, the evaluations and the web playground.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from transpath.errors import TranspathError

#: Default suboptimality weight of WA* and Focal Search (the paper's w = 2).
DEFAULT_WEIGHT = 2.0
#: A*+HL's default weight on the learned h* (f = g + w * h): 2% more than the network's
#: estimate makes the search prefer the deeper of nearly tied nodes. Measured (session 13,
#: docs/results/archive): TMP 43.2% -> 34.8% of A*'s expansions at 100.08% -> 100.10% cost;
#: lower on every class of the generalisation suite at up to +0.4 cost points.
#: ``astar-hl-w1`` is the unweighted search.
HL_WEIGHT = 1.02
#: WA*+CF's default weight on its heuristic (f = g + w * octile / cf). Unweighted (the paper's
#: WA*+CF, ``wastar-cf-w1``) the search floods near-ties wherever the cf is slightly off: on
#: open maps the weights never saw it expanded 2-3x plain WA*'s nodes. Chosen (session 18,
#: docs/results/archive) as the smallest of 1.1 / 1.2 / 1.3 / 1.5 at which WA*+CF is at or
#: below WA*'s expansions on every unseen class of the development maps (the suite's maps with
#: seed 1, not the benchmark's): TMP validation 44.8% -> 20.5% of A*'s expansions at 100.16% ->
#: 100.86% cost. On a network that also has the h head (the shipped ``field``) the heuristic
#: is the weight times the mean of both heads' estimates of h*, octile / cf and h
#: (:func:`transpath.planning.planners.cf_h_map`; TMP validation 20.0% at 100.67%).
CF_WEIGHT = 1.3
#: WA*+CF's hard-task rule: where the cf says the path is more than CF_HARD x the octile
#: distance (1 / cf[start] > CF_HARD), the cf is least precise (cf <= 0.5: a small error in
#: cf is a large one in h*), and the search uses the same network's other head, A*+HL's
#: learned h* (f = g + HL_WEIGHT x h). Measured (session 18): on mazes WA*+CF expanded 110-250%
#: of A*'s nodes at any weight, A*+HL 80-89%.
CF_HARD = 2.0
#: The near-tie term of FS+PPM's order (:data:`FOCAL_PPM`): PPM - FOCAL_DETOUR x the cell's
#: detour (:func:`transpath.planning.planners.detour`: 0 on the straight route between start
#: and goal), so that among nodes of nearly the same PPM the straighter one goes first
#: (session 16's FS+PPM score, measured against the PPM alone: 0.01-0.5 all within about a
#: point of 0.05; docs/results/archive, sessions 15-16). ``focal-ppm-paper`` is the paper's
#: ordering, the PPM alone.
FOCAL_DETOUR = 0.05
#: FS+PPM's FOCAL order (``focal-ppm``, :func:`transpath.planning.planners.focal_fhat_map`):
#: f-hat = g + octile x (w - (w - 1) x PPM) - c x L x (PPM - FOCAL_DETOUR x detour),
#: L = octile(start, goal): WA*+PPM's f (the network's path keeps A*'s heuristic, the rest gets
#: weighted A*'s), the PPM and the straight route breaking near-ties with the weight c. The
#: cost bound is Focal Search's (w) whatever the order. c is FOCAL_PPM_SURE on a task whose
#: PPM is as crisp as the training distribution's (its share of free cells with
#: 0.1 < PPM < 0.9 at most FOCAL_SURE_AMBIGUITY: the median of the shipped ppm on 1,000 TMP
#: validation tasks), FOCAL_PPM elsewhere: trust the network where it looks as it does on
#: the maps it was trained on, hedge towards WA*+PPM where it does not. Measured
#: (docs/results/current.md, session 17): c = 1 everywhere gives TMP 22.6% but is above WA*
#: on two unseen classes; c = 0.1 everywhere is at or below WA* on every unseen class at 64
#: but gives TMP 24.5%.
FOCAL_PPM = 0.1
FOCAL_PPM_SURE = 1.0
FOCAL_SURE_AMBIGUITY = 0.0317


@dataclass(frozen=True)
class Algorithm:
    """One search algorithm (a row of :data:`ALGORITHMS`).

    ``kernel``: ``'best_first'`` (the one best-first kernel, with ``queue`` ``'astar'`` /
    ``'focal'`` / ``'focal_f'`` (Focal Search, FOCAL in the order of f - score) / ``'gbfs'`` and ``heuristic`` ``'octile'`` / ``'map'`` / ``'cf'`` /
    ``'cost'``), ``'theta_star'``, ``'jps'``, ``'jps_plus'`` or ``'dijkstra'``. ``map``:
    the per-cell map it needs (``'h'``, ``'cf'``, ``'cost'``, ``'score'``) or None.
    ``weight``: its default weight; ``weighted``: it takes another one (A*'s heuristic
    weight, Focal's bound); ``reopen``: closed nodes re-opened by default; ``bound``:
    the cost bound as a multiple of the optimal cost (a weighted algorithm's is its
    weight), None where there is none.
    """

    name: str
    kernel: str
    queue: str | None = None
    heuristic: str | None = None
    map: str | None = None
    weight: float = 1.0
    weighted: bool = False
    reopen: bool = False
    bound: float | None = None

    def bound_for(self, weight: float) -> float | None:
        """The cost bound when run with ``weight``."""
        return float(weight) if self.weighted else self.bound


_ROWS = (
    Algorithm("astar", "best_first", "astar", "octile", weighted=True, reopen=True),
    Algorithm("wastar", "best_first", "astar", "octile", weight=DEFAULT_WEIGHT, weighted=True,
              reopen=True),
    Algorithm("astar_heuristic", "best_first", "astar", "map", "h", reopen=True),
    Algorithm("wastar_cf", "best_first", "astar", "cf", "cf", reopen=True),
    Algorithm("astar_costmap", "best_first", "astar", "cost", "cost"),
    Algorithm("focal_search", "best_first", "focal", "octile", "score", weight=DEFAULT_WEIGHT,
              weighted=True, reopen=True),
    # Focal Search whose FOCAL goes in the order of an estimate f-hat = f - score (FS+PPM)
    Algorithm("focal_fhat", "best_first", "focal_f", "octile", "score", weight=DEFAULT_WEIGHT,
              weighted=True, reopen=True),
    Algorithm("gbfs", "best_first", "gbfs", "octile", "score"),
    Algorithm("theta_star", "theta_star", bound=1.0),
    Algorithm("jps", "jps", bound=1.0),
    Algorithm("jps_plus", "jps_plus", bound=1.0),
    Algorithm("dijkstra", "dijkstra", bound=1.0),
)
#: Every search algorithm by its :func:`transpath.search.search_batch` name.
ALGORITHMS: dict[str, Algorithm] = {a.name: a for a in _ROWS}
#: Short names -> :data:`ALGORITHMS` names.
ALIASES: dict[str, str] = {"hl": "astar_heuristic", "cf": "wastar_cf", "focal": "focal_search",
                           "theta": "theta_star"}
#: The algorithms of ``transpath solve`` (and :func:`transpath.search.solve`), in the
#: order its help lists them; each is also a planner name.
SOLVE_ALGORITHMS: tuple[str, ...] = ("astar", "wastar", "focal", "gbfs", "dijkstra", "theta",
                                     "jps", "jps_plus")


def algorithm(name: str) -> Algorithm:
    """The :class:`Algorithm` of a name or alias; :class:`TranspathError` if unknown."""
    row = ALGORITHMS.get(ALIASES.get(name, name)) if isinstance(name, str) else None
    if row is None:
        raise TranspathError(f"algorithm: unknown {name!r}; choose from {', '.join(ALGORITHMS)}")
    return row


#: The per-cell maps a network predicts (one head each); the first three have a ground
#: truth (``oracle-`` planners). ``'goal'`` (the negated octile distance to the goal,
#: :func:`transpath.search.goal_closeness`) is computed, no network.
NETWORK_MAPS: tuple[str, ...] = ("ppm", "cf", "h", "cost")
ORACLE_MAPS: tuple[str, ...] = ("ppm", "cf", "h")


@dataclass(frozen=True)
class PlannerKind:
    """A planner base name's meaning (a row of :data:`PLANNERS`): the algorithm and the
    per-cell map it searches on (:data:`NETWORK_MAPS`, ``'goal'`` or None); ``listed``:
    among :data:`PLANNER_NAMES` (evaluated and offered by default); ``weighted``: takes a
    ``-w<weight>`` (None: where its algorithm does; ``astar`` is plain A*, weighted A*
    is ``wastar``); ``weight``: its default weight (None: its algorithm's); ``bounded``:
    a weighted planner's cost bound is its weight (its heuristic is an admissible one times
    at most the weight; False for a learned heuristic, which has no bound);
    ``transform``: how the per-cell map becomes the search's map (None: as it is;
    ``'ppm-cf'``: :func:`transpath.planning.planners.ppm_cf` with the weight; ``'scale'``:
    times the weight; ``'cf-scale'``: divided by the weight (a cf map: the heuristic octile / cf
    times the weight); ``'fhat'``: :func:`transpath.planning.planners.focal_fhat_map` with the
    weight); ``pyramid_algorithm``: the algorithm on a PPM from the pyramid
    (:mod:`transpath.planning.pyramid`), searched as it is, untransformed (None: the same
    algorithm and transform as elsewhere)."""

    algorithm: str
    map: str | None = None
    listed: bool = True
    weighted: bool | None = None
    weight: float | None = None
    bounded: bool = True
    transform: str | None = None
    pyramid_algorithm: str | None = None

    @property
    def takes_weight(self) -> bool:
        """Whether the planner takes a weight."""
        return ALGORITHMS[self.algorithm].weighted if self.weighted is None else self.weighted


#: Planner base name -> its :class:`PlannerKind`.
PLANNERS: dict[str, PlannerKind] = {
    "astar": PlannerKind("astar", weighted=False),
    "jps": PlannerKind("jps"),
    "wastar": PlannerKind("wastar"),
    # WA*+CF: f = g + w * octile / cf (CF_WEIGHT); on a field network the mean of both
    # heads' h*, and hard tasks (CF_HARD) on the h head alone
    "wastar-cf": PlannerKind("wastar_cf", "cf", weighted=True, weight=CF_WEIGHT,
                             bounded=False, transform="cf-scale"),
    # WA*+PPM: f = g + octile * (w - (w - 1) * PPM), run as WA*+CF on cf = 1 / (w - (w-1) PPM)
    "wastar-ppm": PlannerKind("wastar_cf", "ppm", weighted=True, weight=DEFAULT_WEIGHT,
                              transform="ppm-cf"),
    # FS+PPM: FOCAL in the order of WA*+PPM's f (FOCAL_PPM); on the pyramid's PPM, the paper's
    "focal-ppm": PlannerKind("focal_fhat", "ppm", transform="fhat",
                             pyramid_algorithm="focal_search"),
    # the paper's FS+PPM: the PPM alone as Focal Search's secondary score
    "focal-ppm-paper": PlannerKind("focal_search", "ppm", listed=False),
    "gbfs-ppm": PlannerKind("gbfs", "ppm"),
    "astar-hl": PlannerKind("astar_heuristic", "h", weighted=True, weight=HL_WEIGHT,
                            bounded=False, transform="scale"),
    "neural-astar": PlannerKind("astar_costmap", "cost"),
    # the other classic algorithms of ``transpath solve`` (focal / gbfs on goal closeness)
    "focal": PlannerKind("focal_search", "goal", listed=False),
    "gbfs": PlannerKind("gbfs", "goal", listed=False),
    "dijkstra": PlannerKind("dijkstra", listed=False),
    "theta": PlannerKind("theta_star", listed=False),
    "jps_plus": PlannerKind("jps_plus", listed=False),
}
#: Every listed planner name, in the order of the paper's tables (oracle rows last).
PLANNER_NAMES: tuple[str, ...] = (
    *(k for k, v in PLANNERS.items() if v.listed),
    *(f"oracle-{k}" for k, v in PLANNERS.items() if v.listed and v.map in ORACLE_MAPS),
)
#: The planners of the generalisation suite's default report (``transpath evaluate-suite``;
#: oracle rows only on request: they need ground truth).
SUITE_PLANNERS: tuple[str, ...] = ("astar", "wastar", "wastar-cf", "wastar-ppm", "focal-ppm",
                                   "gbfs-ppm", "astar-hl")
#: Learned planners that have official TransPath weights (``weights="official"``).
OFFICIAL_PLANNERS: tuple[str, ...] = ("wastar-cf", "focal-ppm", "gbfs-ppm")
#: The weighted planners (they take a ``-w<weight>`` suffix).
WEIGHTED_PLANNERS: tuple[str, ...] = tuple(k for k, v in PLANNERS.items() if v.takes_weight)


@dataclass(frozen=True)
class PlannerSpec:
    """What a planner name means.

    ``algorithm``: the :data:`ALGORITHMS` name; ``mode``: the per-cell map it needs
    (``'ppm'``, ``'cf'``, ``'h'``, ``'cost'``, ``'goal'``) or None; ``oracle``: the map is
    ground truth rather than a prediction; ``weight``: the search weight (weighted A*,
    Focal Search); ``bound``: the guaranteed cost bound as a multiple of the optimal
    cost, or None where the algorithm has none; ``weighted``: the name takes a weight
    (the bound is then the weight).
    """

    name: str
    algorithm: str
    mode: str | None
    oracle: bool
    weight: float
    bound: float | None
    weighted: bool = False

    @property
    def learned(self) -> bool:
        """Whether the planner needs a network."""
        return self.mode in NETWORK_MAPS and not self.oracle

    @property
    def base(self) -> str:
        """The name without the ``oracle-`` prefix and the ``-w`` suffix."""
        return re.sub(r"-w[0-9.]+$", "", self.name.removeprefix("oracle-"))


def planner_spec(name: str, weight: float | None = None) -> PlannerSpec:
    """Parse a planner name ``[oracle-]BASE[-w<weight>]`` into a :class:`PlannerSpec`.

    ``weight`` overrides the weight of a weighted planner (``wastar``, ``focal-ppm``,
    their oracle, ``focal``); the returned spec's name then carries the ``-w`` suffix
    unless the weight is the default. Raises :class:`TranspathError` for an unknown name.
    """
    if not isinstance(name, str):
        raise TranspathError(f"planner: expected a name, got {name!r}")
    oracle = name.startswith("oracle-")
    rest = name.removeprefix("oracle-")
    m = re.fullmatch(r"(.+?)-w([0-9]+(?:\.[0-9]+)?)", rest)
    suffix_w = None
    if m and m.group(1) in PLANNERS:
        rest, suffix_w = m.group(1), float(m.group(2))
    kind = PLANNERS.get(rest)
    if kind is None or (oracle and (kind.map not in ORACLE_MAPS or not kind.listed)):
        choices = ", ".join(PLANNER_NAMES)
        raise TranspathError(f"planner: unknown name {name!r}; choose from {choices} "
                             f"({' / '.join(WEIGHTED_PLANNERS)} take a -w<weight> suffix, "
                             "e.g. focal-ppm-w4)")
    alg = ALGORITHMS[kind.algorithm]
    weighted = kind.takes_weight
    if suffix_w is not None and weight is not None and suffix_w != float(weight):
        raise TranspathError(f"planner {name!r}: weight {weight:g} contradicts the name")
    default_w = alg.weight if kind.weight is None else kind.weight
    w = suffix_w if suffix_w is not None else (default_w if weight is None else float(weight))
    if (suffix_w is not None or weight is not None) and not weighted and w != default_w:
        raise TranspathError(f"planner {name!r}: only {', '.join(WEIGHTED_PLANNERS)} take a "
                             "weight")
    if not (math.isfinite(w) and w >= 1.0):
        raise TranspathError(f"planner {name!r}: weight must be a number >= 1, got {w:g}")
    canonical = ("oracle-" if oracle else "") + rest
    if weighted and w != default_w:
        canonical += f"-w{w:g}"
    bound = w if weighted and kind.bounded else alg.bound_for(w)
    return PlannerSpec(canonical, alg.name, kind.map, oracle, w, bound, weighted)


@dataclass(frozen=True)
class PlannerName:
    """A planner as the command line and the evaluations name it: ``label`` (the row's
    name: ``gbfs-ppm``, ``official-gbfs-ppm``, ``focal-ppm@cnn``), ``spec`` and
    ``weights`` (None: the shipped or a folder's default, ``'official'``, or a file)."""

    label: str
    spec: PlannerSpec
    weights: str | None

    @classmethod
    def parse(cls, text: str, *, weight: float | None = None,
              weights: str | Path | None = None, option: str = "planner") -> PlannerName:
        """Parse ``[official-]NAME`` or ``NAME@official`` / ``NAME@FILE`` (``NAME`` as in
        :func:`planner_spec`; ``weight`` as there). ``weights``: the weights given apart
        (``--weights``), None, ``'official'`` or a file. ``option`` names the argument in
        errors. Raises :class:`TranspathError` for an unknown or contradictory name."""
        if not isinstance(text, str):
            raise TranspathError(f"{option}: expected a name, got {text!r}")
        item = text.strip()
        if not item:
            raise TranspathError(f"{option}: empty planner name")
        given = None if weights is None else str(weights)
        name, sep, suffix = item.partition("@")
        if sep:
            if not suffix:
                raise TranspathError(f"{option} {item!r}: nothing after '@'")
            if given is not None:
                raise TranspathError(f"{option} {item!r}: names its weights; drop --weights")
            given = suffix
        official = name.startswith("official-")
        if official:
            if given not in (None, "official"):
                raise TranspathError(f"planner {item!r} uses the official weights; drop --weights")
            name, given = name.removeprefix("official-"), "official"
        spec = planner_spec(name, weight)
        if given is not None and not spec.learned:
            if sep:
                raise TranspathError(f"{option} {item!r}: planner {spec.name} uses no network")
            raise TranspathError(f"planner {spec.name!r} uses no network; drop --weights")
        if given == "official":
            if spec.base not in OFFICIAL_PLANNERS:
                raise TranspathError(f"planner official-{spec.name}: official weights exist "
                                     f"only for {', '.join(OFFICIAL_PLANNERS)}")
            return cls(f"official-{spec.name}", spec, "official")
        if given is not None and sep:
            return cls(f"{spec.name}@{Path(given).stem}", spec, given)
        return cls(spec.name, spec, given)
