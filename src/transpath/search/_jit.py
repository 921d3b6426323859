"""Where numba caches the search kernels, and the one-line notice when it compiles them.

Imported by :mod:`transpath.search._kernels` before any kernel is decorated.

* **Cache folder**: compiled kernels go to ``$TRANSPATH_CACHE/numba`` if that variable is
  set, else ``$XDG_CACHE_HOME/transpath/numba`` or ``~/.cache/transpath/numba`` (the
  other user caches of transpath sit beside it), in a sub-folder named by a digest of the
  kernel sources (so that a changed kernel file invalidates every kernel that calls into
  it) and one sub-folder per source folder below it (numba's naming), so an installed wheel never writes into ``site-packages`` and two
  checkouts never share entries. ``NUMBA_CACHE_DIR``, when set, wins (numba's own
  setting, for every numba user of the process). The locator is a subclass of numba's
  :class:`~numba.core.caching.UserProvidedCacheLocator` put first in numba's list and
  used only for files of this package; if that folder cannot be written, numba's
  default locators take over (``__pycache__`` beside the sources, then numba's own
  user-wide folder).
* **Factories**: a kernel built by a factory must not close over another kernel. numba keys
  a cached function on the pickled contents of its closure, and a dispatcher pickles with an
  id drawn afresh in each process, so such a kernel missed its cache in every new process
  (recompiling, and adding one more entry to its cache file each time).
  :func:`bind_globals` gives the copy global names instead.
* **Notice**: the first time in a process that numba actually compiles one of
  transpath's functions (a cache miss, not a cache load) one line goes to stderr.
"""

from __future__ import annotations

import os
import sys
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

from numba.core import config, event

from transpath.io.cache import user_cache_dir

#: the rough cost of a cold compile, for the notice (one algorithm's kernels on a
#: 2-core machine; measured, docs/results session 10)
COMPILE_HINT = "first run only, ~5-15 s per algorithm"

_PACKAGE = str(Path(__file__).resolve().parents[1])


def _kernel_sources_digest() -> str:
    """A short digest of the kernel modules' sources (``search/_*.py``). The cache folder
    is keyed on it: numba checks only the stamp of the file a kernel is defined in, so a
    kernel calling jitted functions of another file that changed would otherwise load
    stale code from its cache."""
    import hashlib

    h = hashlib.sha256()
    for f in sorted(Path(__file__).resolve().parent.glob("_[!_]*.py")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


_DIGEST = _kernel_sources_digest()


def cache_dir() -> Path:
    """The folder numba caches transpath's kernels in (see the module docstring);
    numba's ``NUMBA_CACHE_DIR`` when set."""
    if config.CACHE_DIR:
        return Path(config.CACHE_DIR)
    return user_cache_dir("numba")


def _install_locator() -> bool:
    """Put :class:`_Locator` first in numba's locator list (once); False when this
    numba has no such list (its default locators are used then)."""
    from numba.core import caching

    # public names in numba 0.68, underscored in older releases
    base = getattr(caching, "UserProvidedCacheLocator", None) or getattr(
        caching, "_UserProvidedCacheLocator", None)
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    if base is None or not isinstance(getattr(impl, "_locator_classes", None), list):
        return False  # pragma: no cover - a numba without them: its default locators
    UserProvidedCacheLocator = base

    class _Locator(UserProvidedCacheLocator):
        """numba's user-provided-folder locator, pointed at :func:`cache_dir`, for the
        files of this package only."""

        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            self._cache_path = os.path.join(str(cache_dir()), _DIGEST,
                                            self.get_suitable_cache_subpath(py_file))

        @classmethod
        def from_function(cls, py_func, py_file):
            if config.CACHE_DIR or not os.path.abspath(py_file).startswith(_PACKAGE):
                return None  # NUMBA_CACHE_DIR set, or not ours: numba's own rules
            return super(UserProvidedCacheLocator, cls).from_function(py_func, py_file)

    classes = impl._locator_classes
    if not any(getattr(c, "__name__", "") == "_Locator" and c.__module__ == __name__
               for c in classes):
        classes.insert(0, _Locator)
    return True


class _CompileNotice(event.Listener):
    """Prints :func:`notice_line` once, when numba starts compiling a transpath function."""

    shown = False

    def on_start(self, ev: event.Event) -> None:
        if _CompileNotice.shown:
            return
        disp = (ev.data or {}).get("dispatcher")
        mod = getattr(getattr(disp, "py_func", None), "__module__", "") or ""
        if mod.startswith("transpath"):
            _CompileNotice.shown = True
            print(notice_line(), file=sys.stderr, flush=True)

    def on_end(self, ev: event.Event) -> None:
        pass


def bind_globals(fn: Callable[..., Any], name: str, **names: Any) -> Callable[..., Any]:
    """A copy of the plain function ``fn`` named ``name`` (``__name__`` and ``__qualname__``:
    a cache file of its own) in which the global ``names`` resolve to the given objects.

    What a kernel factory would capture in a closure goes in as a global, so that numba's
    cache key (the code and the closure's contents, not the globals) is the same in every
    process. ``fn`` must have no closure of its own."""
    if fn.__code__.co_freevars:
        raise ValueError(f"bind_globals: {fn.__qualname__} has a closure "
                         f"({', '.join(fn.__code__.co_freevars)})")
    scope = dict(fn.__globals__)
    scope.update(names)
    out = types.FunctionType(fn.__code__, scope, name, fn.__defaults__, None)
    out.__qualname__ = name
    out.__doc__ = fn.__doc__
    out.__module__ = fn.__module__
    return out


def notice_line() -> str:
    """The one line printed when the kernels are first compiled."""
    return (f"transpath: compiling search kernels ({COMPILE_HINT}; cached in "
            f"{cache_dir()}) ...")


LOCATOR_INSTALLED = _install_locator()
event.register("numba:compile", _CompileNotice())
