"""The colours of every grid picture, in one place (numpy only, no plotting library).

``transpath solve --plot``, the evaluation figures (``examples.png``), the playground's
PNG export (all drawn by :mod:`transpath.plot`) and the playground page (which reads
:func:`palette` from ``GET /palette``) draw a grid the same way:

* free cells :data:`FREE`, blocked cells :data:`BLOCKED`;
* a per-cell map (PPM, cf, h*: the search's guidance) scaled to [0, 1] tints free cells
  from :data:`FREE` towards :data:`OVERLAY`, ``value * OVERLAY_ALPHA`` of the way;
* expanded cells are painted on top of that in :data:`EXPANDED` at :data:`EXPANDED_ALPHA`,
  so that the guidance map never hides them;
* the path is a :data:`PATH` line, the start a :data:`START` circle and the goal a
  :data:`GOAL` star, both outlined in :data:`MARKER_EDGE`.

Colours are 0..255 RGB integers (exact in the browser and in PNGs);
:func:`rgb01` gives matplotlib's 0..1 floats. :func:`cell_colours` is the composition
rule; the page's ``paint`` in ``web/static/app.js`` implements the same rule, and the
browser test checks that the two agree pixel for pixel.
"""

from __future__ import annotations

from typing import Any

import numpy as np

RGB = tuple[int, int, int]

FREE: RGB = (255, 255, 255)
BLOCKED: RGB = (40, 40, 48)
EXPANDED: RGB = (250, 160, 50)
OVERLAY: RGB = (30, 90, 230)
PATH: RGB = (210, 20, 30)
START: RGB = (30, 160, 60)
GOAL: RGB = (210, 20, 30)
MARKER_EDGE: RGB = (0, 0, 0)
#: How far the overlay's largest value tints a free cell towards :data:`OVERLAY`.
OVERLAY_ALPHA = 0.85
#: Opacity of the expanded colour painted over the (tinted) free colour.
EXPANDED_ALPHA = 0.8

#: What the page's legend calls each colour.
NAMES: dict[str, str] = {"free": "free", "blocked": "blocked", "expanded": "expanded",
                         "overlay": "guidance map (high)", "path": "path", "start": "start",
                         "goal": "goal"}


def rgb01(rgb: RGB) -> tuple[float, float, float]:
    """A 0..255 colour as matplotlib's 0..1 floats."""
    return (rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0)


def expanded_on_free() -> RGB:
    """How an expanded cell without an overlay looks (the legends' swatch)."""
    return tuple(int(round(v)) for v in  # type: ignore[return-value]
                 (1 - EXPANDED_ALPHA) * np.asarray(FREE) + EXPANDED_ALPHA * np.asarray(EXPANDED))


def palette() -> dict[str, Any]:
    """The palette as JSON (``GET /palette``): each colour as ``[r, g, b]`` 0..255, the
    two opacities and the legend names."""
    return {"free": list(FREE), "blocked": list(BLOCKED), "expanded": list(EXPANDED),
            "expanded_on_free": list(expanded_on_free()), "overlay": list(OVERLAY),
            "path": list(PATH), "start": list(START), "goal": list(GOAL),
            "marker_edge": list(MARKER_EDGE), "overlay_alpha": OVERLAY_ALPHA,
            "expanded_alpha": EXPANDED_ALPHA, "names": dict(NAMES)}


def cell_colours(blocked: np.ndarray, expanded: np.ndarray | None = None,
                 overlay: np.ndarray | None = None) -> np.ndarray:
    """(H, W, 3) float64 colours in 0..255 of a grid's cells (the rule above).

    ``blocked``: (H, W) bool; ``expanded``: (H, W) bool or None; ``overlay``: (H, W)
    float in [0, 1] or None (values outside are clipped). No checks beyond shapes:
    :func:`transpath.plot.grid_image` validates its inputs and calls this.
    """
    g = np.asarray(blocked, dtype=bool)
    img = np.empty(g.shape + (3,), dtype=np.float64)
    img[:] = FREE
    if overlay is not None:
        a = (OVERLAY_ALPHA * np.clip(np.asarray(overlay, dtype=np.float64), 0.0, 1.0))[..., None]
        img = (1.0 - a) * img + a * np.asarray(OVERLAY, dtype=np.float64)
    if expanded is not None:
        e = np.asarray(expanded, dtype=bool) & ~g
        img[e] = (1.0 - EXPANDED_ALPHA) * img[e] + EXPANDED_ALPHA * np.asarray(EXPANDED, float)
    img[g] = BLOCKED
    return img
