"""Exceptions raised by transpath.

Every error meant for a user is a :class:`TranspathError` (a ``ValueError``) whose
message names the file, line or argument at fault. The CLI prints it on one line
and exits non-zero, without a traceback.
"""

from __future__ import annotations


class TranspathError(ValueError):
    """A user-facing error (bad input file, bad argument, corrupted weights...)."""


class UnreachableGoalError(TranspathError):
    """A task's goal cannot be reached from its start (raised where a result needs a path,
    e.g. the ground truth of a task; the planners report such a task as not found)."""
