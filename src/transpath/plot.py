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

from transpath.errors import TranspathError
from transpath.grid import validate_cell_map, validate_grid
from transpath.io.atomic import atomic_path

FREE = (1.0, 1.0, 1.0)
BLOCKED = (0.15, 0.15, 0.18)
EXPANDED = (1.0, 0.78, 0.45)
OVERLAY = (0.15, 0.35, 0.95)
PATH = (0.85, 0.1, 0.1)
START = (0.1, 0.65, 0.2)
GOAL = (0.85, 0.1, 0.1)


def grid_image(grid: np.ndarray, expanded: np.ndarray | None = None,
               overlay: np.ndarray | None = None) -> np.ndarray:
    """RGB float image (H, W, 3) of ``grid`` ((H, W) bool, True = blocked).

    ``expanded`` (bool (H, W)) tints the search's expanded cells orange;
    ``overlay`` (float (H, W) in [0, 1], e.g. a predicted PPM or cf map) blends free
    cells towards blue in proportion to its value.
    """
    g = validate_grid(grid)
    img = np.empty(g.shape + (3,), dtype=np.float64)
    img[:] = FREE
    if expanded is not None:
        e = np.asarray(expanded, dtype=bool)
        if e.shape != g.shape:
            raise ValueError(f"expanded: expected shape {g.shape}, got {e.shape}")
        img[e & ~g] = EXPANDED
    if overlay is not None:
        a = validate_cell_map(overlay, g.shape, "overlay", low=0.0, high=1.0)
        a = (0.85 * a)[..., None]
        img = (1.0 - a) * img + a * np.asarray(OVERLAY)
    img[g] = BLOCKED
    return img


def plot_search(grid: np.ndarray, result: object | None = None, ax: Axes | None = None,
                overlay: np.ndarray | None = None, title: str | None = None, *,
                start: Sequence[int] | None = None, goal: Sequence[int] | None = None,
                overlay_label: str = "overlay") -> Figure:
    """Draw a grid, a search's expanded cells, its path and the start/goal markers.

    ``grid``: (H, W) bool, True = blocked. ``result``: a
    :class:`transpath.search.SearchResult` (or anything with ``path`` (K, 2) int
    (row, col) and optional ``expanded`` (H, W) bool / ``found`` / ``cost`` /
    ``expansions``), or None for the bare map. ``overlay``: optional (H, W) map in
    [0, 1] drawn in blue, named ``overlay_label`` in the legend (e.g. "predicted
    PPM"). ``start``/``goal`` ((row, col)) default to the path's ends; their markers
    keep a readable size on maps of any size. Draws on ``ax`` if given, else on a new figure; returns the figure.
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

    if ax is None:
        h, w = g.shape
        side = 6.0
        fig = Figure(figsize=(side * min(1.6, max(w / h, 0.6)) + 1.5, side))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    ax.imshow(grid_image(g, expanded, overlay), interpolation="nearest", origin="upper")

    handles: list = [Patch(facecolor=BLOCKED, label="blocked")]
    if expanded is not None:
        handles.append(Patch(facecolor=EXPANDED, label=f"expanded ({int(np.sum(expanded))})"))
    if overlay is not None:
        handles.append(Patch(facecolor=OVERLAY, label=overlay_label))
    lw = max(1.0, min(3.0, 200.0 / max(g.shape)))
    if len(path):
        ax.plot(path[:, 1], path[:, 0], color=PATH, linewidth=lw, solid_capstyle="round")
        handles.append(Line2D([], [], color=PATH, linewidth=lw, label="path"))
    # markers in points, not cells: as large on a 1024 x 1024 map as on a 64 x 64 one,
    # outlined in black and drawn on top so that they never vanish in the expanded cells
    ms = max(9.0, min(12.0, 600.0 / max(g.shape)))
    if start is not None:
        ax.plot([start[1]], [start[0]], "o", color=START, markersize=ms,
                markeredgecolor="black", markeredgewidth=1.2, zorder=5)
        handles.append(Line2D([], [], marker="o", color=START, linestyle="", label="start"))
    if goal is not None:
        ax.plot([goal[1]], [goal[0]], "*", color=GOAL, markersize=ms * 1.5,
                markeredgecolor="black", markeredgewidth=1.0, zorder=5)
        handles.append(Line2D([], [], marker="*", color=GOAL, linestyle="", label="goal"))

    if title is None and result is not None and hasattr(result, "found"):
        if result.found:
            title = f"cost {result.cost:.4f}, {result.expansions} expansions"
        else:
            title = f"no path ({getattr(result, 'expansions', 0)} expansions)"
    if title:
        ax.set_title(title)
    ax.set_xlabel("col")
    ax.set_ylabel("row")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
              frameon=False)
    fig.tight_layout()
    return fig


def plot_comparison(grid: np.ndarray,
                    panels: Sequence[tuple[str, np.ndarray, np.ndarray | None,
                                           np.ndarray | None, str | None]],
                    *, start: Sequence[int], goal: Sequence[int], suptitle: str | None = None,
                    per_row: int = 4) -> Figure:
    """Several searches of one task side by side, one panel each.

    ``grid``: (H, W) bool, True = blocked; ``start``/``goal``: (row, col). Each panel is
    ``(title, path, expanded, overlay, overlay_label)``: ``path`` (K, 2) int (row, col),
    ``expanded`` (H, W) bool or None, ``overlay`` (H, W) float in its own units (PPM,
    cf or h*) or None, drawn in blue with a colour bar named ``overlay_label``.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LinearSegmentedColormap, Normalize

    g = validate_grid(grid)
    if not panels:
        raise TranspathError("plot_comparison: no panels")
    n = len(panels)
    cols = min(n, max(1, per_row))
    rows = (n + cols - 1) // cols
    h, w = g.shape
    aspect = min(1.6, max(w / h, 0.6))
    fig = Figure(figsize=(cols * (3.6 * aspect + 1.0), rows * 3.9 + (0.5 if suptitle else 0)))
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False)
    blue = np.asarray(FREE) * 0.15 + np.asarray(OVERLAY) * 0.85
    cmap = LinearSegmentedColormap.from_list("overlay", [FREE, tuple(blue)])
    lw = max(1.0, min(2.5, 160.0 / max(g.shape)))
    ms = max(7.0, min(10.0, 500.0 / max(g.shape)))
    for k, (title, path, expanded, overlay, label) in enumerate(panels):
        ax = axes[k // cols, k % cols]
        norm_ov = None
        lo = hi = 0.0
        if overlay is not None:
            ov = np.asarray(overlay, dtype=np.float64)
            free = ~g & np.isfinite(ov)
            lo = float(ov[free].min()) if free.any() else 0.0
            hi = float(ov[free].max()) if free.any() else 1.0
            span = hi - lo if hi > lo else 1.0
            norm_ov = np.clip(np.where(free, (ov - lo) / span, 0.0), 0.0, 1.0)
        ax.imshow(grid_image(g, expanded, norm_ov), interpolation="nearest", origin="upper")
        p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
        if len(p):
            ax.plot(p[:, 1], p[:, 0], color=PATH, linewidth=lw, solid_capstyle="round")
        ax.plot([start[1]], [start[0]], "o", color=START, markersize=ms,
                markeredgecolor="black", markeredgewidth=1.0, zorder=5)
        ax.plot([goal[1]], [goal[0]], "*", color=GOAL, markersize=ms * 1.5,
                markeredgecolor="black", markeredgewidth=1.0, zorder=5)
        ax.set_title(title, fontsize="medium")
        ax.set_xticks([])
        ax.set_yticks([])
        if overlay is not None:
            sm = ScalarMappable(norm=Normalize(lo, hi if hi > lo else lo + 1.0), cmap=cmap)
            cb = fig.colorbar(sm, ax=ax, fraction=0.046, pad=0.02)
            cb.set_label(label or "predicted map", fontsize="small")
    for k in range(n, rows * cols):
        axes[k // cols, k % cols].set_axis_off()
    handles = [Patch(facecolor=BLOCKED, label="blocked"),
               Patch(facecolor=EXPANDED, label="expanded"),
               Line2D([], [], color=PATH, linewidth=2, label="path"),
               Line2D([], [], marker="o", color=START, linestyle="", label="start"),
               Line2D([], [], marker="*", color=GOAL, linestyle="", label="goal")]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False,
               fontsize="small")
    if suptitle:
        fig.suptitle(suptitle)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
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


def _example_image(grid: np.ndarray, res: Any, mode: str | None) -> np.ndarray:
    img = np.ones(grid.shape + (3,), dtype=np.float64)
    if res.predicted is not None and mode is not None:
        a = np.asarray(res.predicted, dtype=np.float64)
        if mode == "h":
            top = np.max(a[~grid], initial=0.0)
            a = a / top if top > 0 else a
        a = np.clip(a, 0.0, 1.0)
        a = (0.7 * a)[..., None]
        img = (1.0 - a) * img + a * np.array([0.15, 0.35, 0.95])
    if res.expanded is not None:
        e = res.expanded & ~grid
        img[e] = 0.55 * img[e] + 0.45 * np.array([0.1, 0.75, 0.2])
    img[grid] = (0.15, 0.15, 0.18)
    return img


def _guide_name(spec: Any) -> str | None:
    """What the blue shading of a planner's panel shows, e.g. 'predicted PPM'."""
    if spec.mode is None:
        return None
    what = {"ppm": "PPM", "cf": "cf", "h": "h", "cost": "cost map"}[spec.mode]
    return f"{'ground-truth' if spec.oracle else 'predicted'} {what}"


def plot_examples(ev: Any, path: str | os.PathLike[str]) -> Path:
    """examples.png: one row per sample task, one column per planner: obstacles
    (dark), the predicted or ground-truth map (blue), expanded cells (green), path (red)."""
    rows, cols = max(1, len(ev.examples)), len(ev.labels)
    fig = _new_figure(1.0 + 2.0 * cols, 0.6 + 2.25 * rows)
    axes = fig.subplots(rows, cols, squeeze=False)
    for r in range(rows):
        for c, label in enumerate(ev.labels):
            ax = axes[r, c]
            ax.set_xticks([])
            ax.set_yticks([])
            if r >= len(ev.examples):
                continue
            ex = ev.examples[r]
            res = ex.results[label]
            ax.imshow(_example_image(ex.grid, res, ev.specs[label].mode),
                      interpolation="nearest", origin="upper")
            if res.found and len(res.path):
                ax.plot(res.path[:, 1], res.path[:, 0], color=(0.85, 0.1, 0.1), linewidth=1.2)
            ax.plot([ex.start[1]], [ex.start[0]], "o", color=(0.95, 0.6, 0.0), markersize=4)
            ax.plot([ex.goal[1]], [ex.goal[0]], "*", color=(0.85, 0.1, 0.1), markersize=6)
            cost = f"{res.cost:.1f}" if res.found else "none"
            guide = _guide_name(ev.specs[label])
            shade = f"\nblue: {guide}" if guide and r == 0 else ""
            ax.set_title(f"{label}{shade}\n{res.expansions} exp, cost {cost}", fontsize=7)
            if c == 0:
                grp = f"{ex.group} " if ex.group else ""
                ax.set_ylabel(f"{grp}task {ex.index}\nhardness {ex.hardness:.2f}", fontsize=7)
    handles = [
        Patch(color=(0.15, 0.15, 0.18), label="obstacle"),
        Patch(color=(0.15, 0.35, 0.95), alpha=0.7, label="guidance map (predicted or "
              "ground-truth PPM / cf / h, darker = higher)"),
        Patch(color=(0.1, 0.75, 0.2), alpha=0.6, label="expanded cell"),
        Line2D([], [], color=(0.85, 0.1, 0.1), linewidth=1.2, label="path"),
        Line2D([], [], marker="o", linestyle="", color=(0.95, 0.6, 0.0), label="start"),
        Line2D([], [], marker="*", linestyle="", color=(0.85, 0.1, 0.1), markersize=8,
               label="goal"),
    ]
    fig.suptitle("Example searches (one row per task, one column per planner)", fontsize=10)
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.07 if rows > 1 else 0.12, 1, 0.96))
    return save_figure(fig, path)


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
        row[0].imshow(t.grid, cmap="gray_r", interpolation="nearest")
        row[0].plot(path[:, 1], path[:, 0], "-", color="tab:orange", lw=1.5)
        row[0].plot(t.start[1], t.start[0], "o", color="tab:green", ms=5)
        row[0].plot(t.goal[1], t.goal[0], "*", color="tab:red", ms=8)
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
