"""Figures: one palette everywhere (transpath.palette), colour bars, readable layouts."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from transpath import palette
from transpath.assets import example_map
from transpath.io import read_map
from transpath.plot import examples_figure, grid_image, plot_comparison, plot_search
from transpath.search import astar


def test_expanded_cells_stay_visible_over_any_overlay_value() -> None:
    g = np.zeros((1, 101), bool)
    v = np.linspace(0.0, 1.0, 101)[None]
    plain = palette.cell_colours(g, None, v)
    on_top = palette.cell_colours(g, np.ones_like(g), v)
    assert np.abs(on_top - plain).max(axis=2).min() >= 60  # never hidden by the map
    blocked = palette.cell_colours(np.ones((1, 1), bool), np.ones((1, 1), bool), np.ones((1, 1)))
    assert blocked[0, 0].tolist() == list(palette.BLOCKED)
    assert palette.cell_colours(g, np.ones_like(g))[0, 0].tolist() == pytest.approx(
        list(palette.expanded_on_free()), abs=0.5)


def _example_search():
    grid = read_map(example_map())
    r = astar(grid, (5, 5), (60, 58), return_expanded=True)
    ov = np.random.default_rng(0).random(grid.shape)
    return grid, r, ov


def test_plot_search_uses_the_palette_and_draws_a_colour_bar_for_the_overlay() -> None:
    grid, r, ov = _example_search()
    fig = plot_search(grid, r, overlay=ov, overlay_label="predicted PPM",
                      overlay_range=(0.0, 1.0))
    main, bar = fig.axes
    img = main.images[0].get_array()
    assert np.allclose(img, palette.cell_colours(grid, r.expanded, ov) / 255.0)
    assert bar.get_ylabel() == "predicted PPM"
    assert bar.get_ylim() == pytest.approx((0.0, 1.0))
    line = next(ln for ln in main.lines if len(ln.get_xdata()) > 2)
    assert line.get_color() == palette.rgb01(palette.PATH)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[:3] == ["blocked", f"expanded ({int(r.expanded.sum())} cells)",
                          "predicted PPM"]
    # an h* overlay drawn as h* / max: the bar reads h* itself
    fig = plot_search(grid, r, overlay=ov, overlay_label="h*", overlay_range=(0.0, 88.0))
    assert fig.axes[1].get_ylim() == pytest.approx((0.0, 88.0))
    # no overlay: no colour bar
    assert len(plot_search(grid, r).axes) == 1


def test_examples_figure_is_readable() -> None:
    grid, r, ov = _example_search()
    specs = {"astar": SimpleNamespace(mode=None, oracle=False),
             "gbfs-ppm": SimpleNamespace(mode="ppm", oracle=False),
             "astar-hl": SimpleNamespace(mode="h", oracle=False)}
    res = SimpleNamespace(found=True, path=r.path, cost=r.cost, expansions=r.expansions,
                          expanded=r.expanded, predicted=None)
    results = {"astar": res, "gbfs-ppm": SimpleNamespace(**{**vars(res), "predicted": ov}),
               "astar-hl": SimpleNamespace(**{**vars(res), "predicted": 80.0 * ov})}
    examples = [SimpleNamespace(grid=grid, start=(5, 5), goal=(60, 58), index=i,
                                hardness=1.2, group="", results=results) for i in range(3)]
    ev = SimpleNamespace(labels=list(specs), specs=specs, examples=examples)
    fig = examples_figure(ev)
    fig.canvas.draw()
    panels = [ax for ax in fig.axes if ax.images]
    assert len(panels) == 9
    grid_axes = np.asarray(panels).reshape(3, 3)
    for r_ in range(1, 3):  # no title runs into the panel above it
        for c in range(3):
            title = grid_axes[r_, c].title.get_window_extent()
            above = grid_axes[r_ - 1, c].get_window_extent()
            assert title.y1 <= above.y0 + 0.5, (r_, c)
    # the colours are the palette's: expanded cells on top of the guidance map
    img = grid_axes[0, 1].images[0].get_array()
    assert np.allclose(img, palette.cell_colours(grid, r.expanded, ov) / 255.0)
    # a real colour bar for the guidance maps
    bars = [ax for ax in fig.axes if "guidance map" in ax.get_xlabel()]
    assert len(bars) == 1 and bars[0].get_xlim() == pytest.approx((0.0, 1.0))
    assert "darker" not in " ".join(t.get_text() for t in fig.legends[0].get_texts())


def test_comparison_panels_use_the_palette() -> None:
    grid, r, ov = _example_search()
    fig = plot_comparison(grid, [("A*", r.path, r.expanded, None, None),
                                 ("GBFS", r.path, r.expanded, ov, "PPM")],
                          start=(5, 5), goal=(60, 58))
    a, b = (ax for ax in fig.axes if ax.images)
    assert np.allclose(a.images[0].get_array(), grid_image(grid, r.expanded))
    lo, hi = ov[~grid].min(), ov[~grid].max()
    norm = np.where(~grid, (ov - lo) / (hi - lo), 0.0)
    assert np.allclose(b.images[0].get_array(),
                       palette.cell_colours(grid, r.expanded, norm) / 255.0)
    assert any(ax.get_ylabel() == "PPM" for ax in fig.axes)
