"""The browser playground (``transpath serve``): draw a map, place a task, compare planners.

:mod:`transpath.web.service` does the work (no web framework needed);
:mod:`transpath.web.app` exposes it as a JSON API plus a static page (FastAPI).
"""

from transpath.web.service import Playground, PlaygroundConfig

__all__ = ["Playground", "PlaygroundConfig", "create_app"]


def create_app(*args, **kwargs):  # noqa: ANN002, ANN003 - re-export, FastAPI imported lazily
    """:func:`transpath.web.app.create_app` (imports FastAPI on first use)."""
    from transpath.web.app import create_app as _create

    return _create(*args, **kwargs)
