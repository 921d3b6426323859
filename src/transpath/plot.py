"""Pictures of grids and searches (array in, figure out).

Uses matplotlib's object API (``Figure`` + Agg canvas), never ``pyplot``'s global
state, so it works headless and inside other programs. Cells are drawn as pixels
centred on integer ``(col, row)`` coordinates with row 0 at the top, like the grid
array itself.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from transpath import palette as pal
from transpath.errors import TranspathError
from transpath.grid import validate_cell_map, validate_grid
from transpath.io.atomic import atomic_path

FREE = pal.rgb01(pal.FREE)
BLOCKED = pal.rgb01(pal.BLOCKED)
EXPANDED = pal.rgb01(pal.expanded_on_free())  # an expanded cell as drawn (no overlay)
OVERLAY = pal.rgb01(pal.OVERLAY)
PATH = pal.rgb01(pal.PATH)
START = pal.rgb01(pal.START)
GOAL = pal.rgb01(pal.GOAL)
EDGE = pal.rgb01(pal.MARKER_EDGE)


def grid_image(grid: np.ndarray, expanded: np.ndarray | None = None,
               overlay: np.ndarray | None = None) -> np.ndarray:
    """RGB float image (H, W, 3) in [0, 1] of ``grid`` ((H, W) bool, True = blocked).

    ``overlay`` (float (H, W) in [0, 1], e.g. a predicted PPM or cf map) tints free
    cells towards blue in proportion to its value; ``expanded`` (bool (H, W)) paints the
    search's expanded cells orange on top, so that the overlay never hides them. The
    colours and the rule are :mod:`transpath.palette`'s (the playground page uses the same).
    """
    g = validate_grid(grid)
    e = None
    if expanded is not None:
        e = np.asarray(expanded, dtype=bool)
        if e.shape != g.shape:
            raise ValueError(f"expanded: expected shape {g.shape}, got {e.shape}")
    a = None
    if overlay is not None:
        a = validate_cell_map(overlay, g.shape, "overlay", low=0.0, high=1.0)
    return pal.cell_colours(g, e, a) / 255.0


def overlay_cmap() -> Any:
    """The colour map of an overlay's colour bar: 0 = free white, 1 = the deepest tint."""
    from matplotlib.colors import LinearSegmentedColormap

    top = (1 - pal.OVERLAY_ALPHA) * np.asarray(FREE) + pal.OVERLAY_ALPHA * np.asarray(OVERLAY)
    return LinearSegmentedColormap.from_list("transpath_overlay", [FREE, tuple(top)])


def overlay_colorbar(fig: Figure, ax: Any, lo: float, hi: float, label: str, **kw: Any) -> Any:
    """A colour bar of the overlay tint from ``lo`` (white) to ``hi`` (deepest blue)."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    sm = ScalarMappable(norm=Normalize(lo, hi if hi > lo else lo + 1.0), cmap=overlay_cmap())
    cb = fig.colorbar(sm, ax=ax, **kw)
    cb.set_label(label, fontsize="small")
    cb.ax.tick_params(labelsize="small")
    return cb


def legend_handles(*, expanded: str | None = "expanded", overlay: str | None = None,
                   path: bool = True, lw: float = 2.0) -> list:
    """Legend entries of a grid picture, in the palette's colours."""
    handles: list = [Patch(facecolor=BLOCKED, edgecolor="grey", label="blocked")]
    if expanded:
        handles.append(Patch(facecolor=EXPANDED, edgecolor="grey", label=expanded))
    if overlay:
        handles.append(Patch(facecolor=overlay_cmap()(1.0), edgecolor="grey", label=overlay))
    if path:
        handles.append(Line2D([], [], color=PATH, linewidth=lw, label="path"))
    handles.append(Line2D([], [], marker="o", color=START, markeredgecolor=EDGE,
                          linestyle="", label="start"))
    handles.append(Line2D([], [], marker="*", color=GOAL, markeredgecolor=EDGE, markersize=10,
                          linestyle="", label="goal"))
    return handles


def draw_task(ax: Axes, shape: tuple[int, int], path: np.ndarray | None,
              start: Sequence[int] | None, goal: Sequence[int] | None, *,
              scale: float = 1.0) -> None:
    """The path line and the start/goal markers on ``ax``. Widths and marker sizes are
    in points (readable on a 1024 x 1024 map as on a 64 x 64 one), times ``scale``;
    markers are outlined and drawn on top so that they never vanish in the cells."""
    side = max(shape)
    lw = scale * max(1.0, min(3.0, 200.0 / side))
    ms = scale * max(9.0, min(12.0, 600.0 / side))
    p = np.zeros((0, 2), np.int64) if path is None else np.asarray(path).reshape(-1, 2)
    if len(p):
        ax.plot(p[:, 1], p[:, 0], color=PATH, linewidth=lw, solid_capstyle="round",
                solid_joinstyle="round", zorder=4)
    if start is not None:
        ax.plot([start[1]], [start[0]], "o", color=START, markersize=ms,
                markeredgecolor=EDGE, markeredgewidth=1.2 * scale, zorder=5)
    if goal is not None:
        ax.plot([goal[1]], [goal[0]], "*", color=GOAL, markersize=ms * 1.5,
                markeredgecolor=EDGE, markeredgewidth=1.0 * scale, zorder=5)


def overlay_map(predicted: np.ndarray | None, mode: str | None) -> np.ndarray | None:
    """A planner's per-cell map (``PlanResult.predicted``, (H, W) float) scaled to [0, 1]
    for drawing: PPM and cf as they are (clipped), h* divided by its maximum; None when
    there is no map."""
    if predicted is None or mode is None:
        return None
    a = np.asarray(predicted, dtype=np.float64)
    if mode == "h":
        top = float(a.max(initial=0.0))
        a = a / top if top > 0 else a
    return np.clip(a, 0.0, 1.0)


def plot_search(grid: np.ndarray, result: object | None = None, ax: Axes | None = None,
                overlay: np.ndarray | None = None, title: str | None = None, *,
                start: Sequence[int] | None = None, goal: Sequence[int] | None = None,
                overlay_label: str = "overlay",
                overlay_range: tuple[float, float] | None = None) -> Figure:
    """Draw a grid, a search's expanded cells, its path and the start/goal markers.

    ``grid``: (H, W) bool, True = blocked. ``result``: a
    :class:`transpath.search.SearchResult` (or anything with ``path`` (K, 2) int
    (row, col) and optional ``expanded`` (H, W) bool / ``found`` / ``cost`` /
    ``expansions``), or None for the bare map. ``overlay``: optional (H, W) map in
    [0, 1] drawn in blue, with a colour bar named ``overlay_label`` (e.g. "predicted
    PPM") whose ends read ``overlay_range`` (default (0, 1): e.g. (0, max h*) for an h*
    map drawn as h* / max). ``start``/``goal`` ((row, col)) default to the path's ends.
    Colours: :mod:`transpath.palette`. Draws on ``ax`` if given, else on a new figure;
    returns the figure.
    """
    g = validate_grid(grid)
    path = np.zeros((0, 2), dtype=np.int64)
    expanded = None
    if result is not None:
        path = np.asarray(getattr(result, "path", path), dtype=np.int64).reshape(-1, 2)
        expanded = getattr(result, "expanded", None)
    if start is None and len(path):
        start = path[0]
    if goal is None and len(path):
        goal = path[-1]

    own = ax is None
    if ax is None:
        h, w = g.shape
        side = 6.0
        extra = 3.2 if overlay is not None else 2.0
        fig = Figure(figsize=(side * min(1.6, max(w / h, 0.6)) + extra, side),
                     layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    ax.imshow(grid_image(g, expanded, overlay), interpolation="nearest", origin="upper")
    draw_task(ax, g.shape, path, start, goal)
    n_exp = None if expanded is None else int(np.sum(np.asarray(expanded) & ~g))
    handles = legend_handles(expanded=None if n_exp is None else f"expanded ({n_exp} cells)",
                             overlay=overlay_label if overlay is not None else None,
                             path=bool(len(path)))
    if start is None:
        handles = [h for h in handles if h.get_label() != "start"]
    if goal is None:
        handles = [h for h in handles if h.get_label() != "goal"]
    if overlay is not None:
        lo, hi = overlay_range if overlay_range is not None else (0.0, 1.0)
        overlay_colorbar(fig, ax, float(lo), float(hi), overlay_label, fraction=0.046,
                         pad=0.02)

    if title is None and result is not None and hasattr(result, "found"):
        if result.found:
            title = f"cost {result.cost:.4f}, {result.expansions} expansions"
        else:
            title = f"no path ({getattr(result, 'expansions', 0)} expansions)"
    if title:
        ax.set_title(title)
    ax.set_xlabel("col")
    ax.set_ylabel("row")
    if own:
        fig.legend(handles=handles, loc="outside right upper", fontsize="small", frameon=False)
    else:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  fontsize="small", frameon=False)
    return fig


def plot_comparison(grid: np.ndarray,
                    panels: Sequence[tuple[str, np.ndarray, np.ndarray | None,
                                           np.ndarray | None, str | None]],
                    *, start: Sequence[int], goal: Sequence[int], suptitle: str | None = None,
                    per_row: int = 4,
                    ranges: Sequence[tuple[float, float] | None] | None = None) -> Figure:
    """Several searches of one task side by side, one panel each.

    ``grid``: (H, W) bool, True = blocked; ``start``/``goal``: (row, col). Each panel is
    ``(title, path, expanded, overlay, overlay_label)``: ``path`` (K, 2) int (row, col),
    ``expanded`` (H, W) bool or None, ``overlay`` (H, W) float in its own units (PPM,
    cf or h*) or None, drawn in blue with a colour bar named ``overlay_label`` from its
    smallest to its largest value on free cells (or ``ranges[k]``'s ``(lo, hi)``).
    """
    g = validate_grid(grid)
    if not panels:
        raise TranspathError("plot_comparison: no panels")
    n = len(panels)
    cols = min(n, max(1, per_row))
    rows = (n + cols - 1) // cols
    h, w = g.shape
    aspect = min(1.6, max(w / h, 0.6))
    fig = Figure(figsize=(cols * (3.6 * aspect + 1.0), rows * 3.9 + (0.5 if suptitle else 0)
                          + 0.4), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False)
    for k, (title, path, expanded, overlay, label) in enumerate(panels):
        ax = axes[k // cols, k % cols]
        norm_ov = None
        lo = hi = 0.0
        if overlay is not None:
            ov = np.asarray(overlay, dtype=np.float64)
            free = ~g & np.isfinite(ov)
            lo = float(ov[free].min()) if free.any() else 0.0
            hi = float(ov[free].max()) if free.any() else 1.0
            if ranges is not None and ranges[k] is not None:
                lo, hi = ranges[k]  # type: ignore[misc]
            span = hi - lo if hi > lo else 1.0
            norm_ov = np.clip(np.where(free, (ov - lo) / span, 0.0), 0.0, 1.0)
        ax.imshow(grid_image(g, expanded, norm_ov), interpolation="nearest", origin="upper")
        draw_task(ax, g.shape, path, start, goal, scale=0.8)
        ax.set_title(title, fontsize="medium")
        ax.set_xticks([])
        ax.set_yticks([])
        if overlay is not None:
            overlay_colorbar(fig, ax, lo, hi, label or "predicted map", fraction=0.046,
                             pad=0.02)
    for k in range(n, rows * cols):
        axes[k // cols, k % cols].set_axis_off()
    handles = legend_handles(overlay="guidance map (high)" if any(
        p[3] is not None for p in panels) else None)
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), frameon=False,
               fontsize="small")
    if suptitle:
        fig.suptitle(suptitle)
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], *, dpi: int = 120) -> Path:
    """Save ``fig`` to ``path`` atomically; the format comes from the suffix.

    Raises :class:`~transpath.errors.TranspathError` naming ``path`` for an
    unsupported suffix; nothing is left behind if saving fails.
    """
    target = Path(path)
    fmt = target.suffix.lstrip(".").lower()
    supported = fig.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise TranspathError(f"{target}: unsupported image format {target.suffix!r} "
                             f"(use one of: {', '.join('.' + k for k in sorted(supported))})")
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi)
    return target


def _new_figure(w: float, h: float) -> Figure:
    fig = Figure(figsize=(w, h))
    FigureCanvasAgg(fig)
    return fig


# --------------------------------------------------------------------------- evaluations
# The figures of an evaluation report (transpath.evaluate.write_report); ``ev`` is an
# ``evaluate.Evaluation`` (read by attribute only, so this module imports nothing above it).


def plot_boxplots(ev: Any, path: str | os.PathLike[str], *, buckets: Sequence[float]) -> Path:
    """boxplots.png: cost ratio (top) and expansions ratio (bottom) per planner against
    A*, one column per hardness bucket (``buckets``: the bucket edges)."""
    import math

    edges = list(buckets)
    cols = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        m = (ev.hardness >= lo) & (ev.hardness < hi)
        if m.any():
            cols.append((lo, hi, m))
    if not cols:
        cols = [(float(ev.hardness.min(initial=1.0)), math.inf, np.ones(ev.n, bool))]
    labels = ev.labels
    ratios = {k: ev.ratios(k) for k in labels}
    fig = _new_figure(max(6.0, 0.9 + len(cols) * (0.9 + 0.32 * len(labels))), 7.5)
    axes = fig.subplots(2, len(cols), squeeze=False, sharey="row")
    import matplotlib

    cmap = matplotlib.colormaps["tab20"]
    for c, (lo, hi, m) in enumerate(cols):
        for r, (key, name) in enumerate((("cost_ratio", "Cost ratio (%)"),
                                         ("expansions_ratio", "Expansions ratio (%)"))):
            ax = axes[r, c]
            data = [ratios[k][key][m & ev.found[k]] for k in labels]
            bp = ax.boxplot(data, patch_artist=True, widths=0.6, showfliers=True,
                            flierprops={"markersize": 2, "alpha": 0.4},
                            medianprops={"color": "black", "linewidth": 1.6})
            for i, box in enumerate(bp["boxes"]):
                box.set_facecolor(cmap(i % 20))
            ax.axhline(100.0, color="grey", linewidth=0.8, linestyle="--")
            if key == "expansions_ratio":
                ax.set_yscale("log")
            ax.set_xticks(range(1, len(labels) + 1))
            ax.set_xticklabels(labels if r == 1 else [""] * len(labels), rotation=70,
                               fontsize=7, ha="right")
            if r == 0:
                hi_s = "inf" if math.isinf(hi) else f"{hi:g}"
                ax.set_title(f"hardness [{lo:g}, {hi_s}): {int(m.sum())} tasks", fontsize=9)
            if c == 0:
                ax.set_ylabel(name)
    fig.suptitle(f"Cost and expansions relative to A* (100% = A*, dashed), per hardness "
                 f"bucket; {ev.n} tasks; black line = median", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def _example_overlay(grid: np.ndarray, res: Any, mode: str | None) -> np.ndarray | None:
    """A result's guidance map in [0, 1] for drawing (h* divided by its largest value)."""
    if res.predicted is None or mode is None:
        return None
    a = np.asarray(res.predicted, dtype=np.float64)
    if mode == "h":
        top = np.max(a[~grid], initial=0.0)
        a = a / top if top > 0 else a
    return np.clip(np.where(np.isfinite(a), a, 0.0), 0.0, 1.0)


def _guide_name(spec: Any) -> str | None:
    """What the blue shading of a planner's panel shows, e.g. 'predicted PPM'."""
    if spec.mode is None:
        return None
    what = {"ppm": "PPM", "cf": "cf", "h": "h* / max", "cost": "cost map"}[spec.mode]
    return f"{'ground-truth' if spec.oracle else 'predicted'} {what}"


def plot_examples(ev: Any, path: str | os.PathLike[str]) -> Path:
    """examples.png (:func:`examples_figure`) saved to ``path``."""
    return save_figure(examples_figure(ev), path)


def examples_figure(ev: Any) -> Figure:
    """One row per sample task, one column per planner (named once, above the top row,
    with the map its search uses); each panel: obstacles, the guidance map (blue, with a
    shared 0..1 colour bar), expanded cells (orange, on top), the path (red), start and
    goal -- the colours of :mod:`transpath.palette`. ``ev``: an ``evaluate.Evaluation``."""
    rows, cols = max(1, len(ev.examples)), len(ev.labels)
    fig = _new_figure(1.2 + 1.9 * cols, 1.6 + 2.0 * rows)
    fig.set_layout_engine("constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    any_overlay = False
    for r in range(rows):
        for c, label in enumerate(ev.labels):
            ax = axes[r, c]
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                guide = _guide_name(ev.specs[label])
                head = f"{label}\n({guide})" if guide else f"{label}\n"
            if r >= len(ev.examples):
                ax.set_axis_off()
                continue
            ex = ev.examples[r]
            res = ex.results[label]
            ov = _example_overlay(ex.grid, res, ev.specs[label].mode)
            any_overlay |= ov is not None
            ax.imshow(grid_image(ex.grid, res.expanded, ov), interpolation="nearest",
                      origin="upper")
            draw_task(ax, ex.grid.shape, res.path if res.found else None, ex.start, ex.goal,
                      scale=0.5)
            cost = f"cost {res.cost:.1f}" if res.found else "no path"
            stats = f"{res.expansions} exp, {cost}"
            ax.set_title(f"{head}\n{stats}" if r == 0 else stats, fontsize=7)
            if c == 0:
                grp = f"{ex.group} " if ex.group else ""
                ax.set_ylabel(f"{grp}task {ex.index}\nhardness {ex.hardness:.2f}", fontsize=7)
    fig.suptitle("Example searches: one row per task, one column per planner", fontsize=10)
    handles = legend_handles(overlay="guidance map (high)" if any_overlay else None, lw=1.2)
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=7,
               frameon=False)
    if any_overlay:
        overlay_colorbar(fig, axes, 0.0, 1.0, "guidance map: PPM or cf value; for h*, "
                         "h* / its largest value", location="bottom", shrink=0.5,
                         aspect=40, pad=0.01)
    return fig


def plot_dataset_tasks(tasks: Sequence[Any], paths: Sequence[np.ndarray],
                       indices: Sequence[int], title: str) -> Figure:
    """One row per dataset task: the map with its optimal path, start and goal; h*, cf and
    the PPM target, each with a colour bar. ``tasks``: objects with ``grid``, ``hstar``,
    ``cf``, ``ppm`` ((H, W) arrays), ``start``, ``goal`` ((row, col)), ``optimal_cost``,
    ``hardness``; ``paths``: each task's optimal path ((K, 2) (row, col), start first);
    ``indices``: the tasks' numbers in their split (row titles)."""
    fig = _new_figure(10.0, 2.6 * len(tasks))
    axes = fig.subplots(len(tasks), 4, squeeze=False)
    for row, t, path, i in zip(axes, tasks, paths, indices, strict=True):
        row[0].imshow(grid_image(t.grid), interpolation="nearest")
        draw_task(row[0], t.grid.shape, path, t.start, t.goal, scale=0.6)
        row[0].set_title(f"#{i} cost {t.optimal_cost:.1f}, hardness {t.hardness:.2f}", fontsize=8)
        hs = np.where(np.isfinite(t.hstar), t.hstar, np.nan)
        im = row[1].imshow(hs, cmap="viridis", interpolation="nearest")
        fig.colorbar(im, ax=row[1], fraction=0.046, pad=0.03, label="cost to goal")
        row[1].set_title("h* (blank: blocked / unreachable)", fontsize=8)
        im = row[2].imshow(t.cf, cmap="magma", vmin=0, vmax=1, interpolation="nearest")
        fig.colorbar(im, ax=row[2], fraction=0.046, pad=0.03, label="octile / h*")
        row[2].set_title("cf", fontsize=8)
        im = row[3].imshow(t.ppm, cmap="hot", vmin=0, vmax=1, interpolation="nearest")
        fig.colorbar(im, ax=row[3], fraction=0.046, pad=0.03, label="path probability")
        row[3].set_title(f"PPM target ({int((t.ppm > 0).sum())} cells)", fontsize=8)
        for ax in row:
            ax.set_xticks([])
            ax.set_yticks([])
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
