"""The user cache folder: one rule for everything transpath keeps between runs (compiled
kernels, the official weights, the MP and MovingAI maps)."""

from __future__ import annotations

import os
from pathlib import Path


def user_cache_dir(sub: str) -> Path:
    """``$TRANSPATH_CACHE/<sub>`` if that variable is set, else
    ``$XDG_CACHE_HOME/transpath/<sub>`` or ``~/.cache/transpath/<sub>``. Nothing is created."""
    root = os.environ.get("TRANSPATH_CACHE")
    if root:
        return Path(root).expanduser() / sub
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "transpath" / sub
