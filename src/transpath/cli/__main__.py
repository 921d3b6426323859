"""``python -m transpath.cli``: the same as the ``transpath`` command."""

from transpath.cli import main

main()
