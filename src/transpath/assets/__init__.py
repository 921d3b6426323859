"""Built-in example maps shipped with the package.

``example``: a hand-made 64 x 64 MovingAI map (pillars, rooms with doors, a bug
trap, a diagonal wall, a wall with two gaps and a sparse forest) with a 12-task
``.scen`` file whose optimal lengths were computed without corner cutting (the
MovingAI rule). 64 x 64 is the input size of the TransPath models.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: Built-in example names -> map file name inside this package.
EXAMPLES: dict[str, str] = {"example": "example.map"}


def example_names() -> list[str]:
    """Names accepted by :func:`example_map` (and by ``transpath solve NAME``)."""
    return sorted(EXAMPLES)


def _file(name: str) -> Path:
    path = Path(str(resources.files(__name__).joinpath(name)))
    if not path.is_file():
        raise FileNotFoundError(f"built-in asset {name!r} is missing from the installation "
                                f"({path}); reinstall transpath")
    return path


def example_map(name: str = "example") -> Path:
    """Path of the built-in example ``.map`` file called ``name``."""
    if name not in EXAMPLES:
        raise ValueError(f"unknown built-in example {name!r}; choose from {example_names()}")
    return _file(EXAMPLES[name])


def example_scen(name: str = "example") -> Path:
    """Path of the ``.scen`` file that goes with the built-in example ``name``."""
    example_map(name)
    return _file(EXAMPLES[name] + ".scen")
