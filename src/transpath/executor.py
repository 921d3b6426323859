"""Where the embarrassingly parallel jobs run: local processes, or a Ray cluster.

Dataset builds (:mod:`transpath.data.build`) and evaluations (:mod:`transpath.evaluate`)
cut their work into deterministic chunks and hand them to an :class:`Executor`; the
bytes of a result never depend on which executor ran the chunks, nor in which order
they finished (callers place each result by its key).

* :class:`LocalExecutor` (the default): in this process with one worker, else a pool
  of ``workers`` processes (``concurrent.futures``).
* :class:`RayExecutor` (``--executor ray [--address ADDR]``, the optional extra
  ``pip install 'transpath[cluster]'``): one Ray task per chunk, one CPU each; a task
  whose worker dies is retried (``max_retries``). Without an address it starts a
  local Ray instance (and stops it on :meth:`~RayExecutor.close`).

Functions and items must be picklable; on a Ray cluster the functions are imported
by name, so every node needs the same transpath installed.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Protocol, TypeVar

from transpath.errors import TranspathError

T = TypeVar("T")
R = TypeVar("R")

#: ``--executor`` choices.
EXECUTORS = ("local", "ray")
#: Ray tasks retried after their worker died (Ray's own default too).
RAY_MAX_RETRIES = 3


class Executor(Protocol):
    """Runs ``fn`` on every item; results come back in completion order."""

    name: str

    def map_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        """``fn(item)`` for every item, yielded as each finishes (any order)."""
        ...

    def close(self) -> None:
        """Release what the executor started (processes, a local Ray instance)."""
        ...


class LocalExecutor:
    """``workers`` local processes (fork where available, else spawn); one: this process."""

    name = "local"

    def __init__(self, workers: int = 1, *, initializer: Callable[[], None] | None = None):
        if workers < 1:
            raise TranspathError(f"--workers: need at least 1, got {workers}")
        self.workers = int(workers)
        self.initializer = initializer

    def map_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        """See :meth:`Executor.map_unordered`."""
        items = list(items)
        if self.workers == 1 or len(items) <= 1:
            for item in items:
                yield fn(item)
            return
        # fork (POSIX): no __main__ guard needed in callers' scripts. Elsewhere spawn.
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        with cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx,
                                    initializer=self.initializer) as ex:
            futs = [ex.submit(fn, item) for item in items]
            for fut in cf.as_completed(futs):
                yield fut.result()

    def close(self) -> None:
        """Nothing to release (each map starts and joins its own pool)."""

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise TranspathError("--executor ray: Ray is not installed; install the extra: "
                             "pip install 'transpath[cluster]'") from None
    return ray


class RayExecutor:
    """One Ray task (1 CPU) per item on the cluster at ``address``.

    ``address`` None: a Ray instance already started in this process, else a new local
    one with ``workers`` CPUs (None: all of them), stopped by :meth:`close`; 'auto': the
    cluster that ``ray start`` runs on this machine; else ``HOST:PORT``. Ray is started
    or reached on the first :meth:`map_unordered`, so bad arguments are refused first.
    At most ``in_flight`` tasks are queued at once (default: 2 per cluster CPU, at
    least 8), so a million-chunk build does not hold every argument in the object store.
    """

    name = "ray"

    def __init__(self, address: str | None = None, *, workers: int | None = None,
                 max_retries: int = RAY_MAX_RETRIES, in_flight: int | None = None):
        self._ray = _import_ray()
        if workers is not None and workers < 1:
            raise TranspathError(f"--workers: need at least 1, got {workers}")
        self.address, self.workers = address, workers
        self.max_retries = int(max_retries)
        self.in_flight = int(in_flight) if in_flight else None
        self._owns = False

    def _connect(self) -> None:
        ray = self._ray
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"logging_level": "WARNING"}
            if self.address is None:  # a new local instance, even if `ray start` runs here
                kwargs.update(num_cpus=self.workers, include_dashboard=False)
            try:
                ray.init(address=self.address or "local", **kwargs)
            except (ConnectionError, RuntimeError, ValueError) as e:
                where = f"--address {self.address}" if self.address else "--executor ray"
                raise TranspathError(f"{where}: cannot start or reach a Ray cluster ({e})"
                                     ) from None
            self._owns = True
        if self.in_flight is None:
            self.in_flight = max(8, 2 * int(ray.cluster_resources().get("CPU", 1)))

    def map_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        """See :meth:`Executor.map_unordered`. A task whose function raised re-raises the
        same exception here; one whose worker died more than ``max_retries`` times
        raises :class:`TranspathError`."""
        self._connect()
        ray = self._ray
        remote = ray.remote(num_cpus=1, max_retries=self.max_retries)(fn)
        todo = iter(items)
        pending: list[Any] = []
        exhausted = False
        try:
            while True:
                while not exhausted and len(pending) < (self.in_flight or 8):
                    try:
                        item = next(todo)
                    except StopIteration:
                        exhausted = True
                        break
                    pending.append(remote.remote(item))
                if not pending:
                    return
                done, pending = ray.wait(pending, num_returns=1)
                yield self._get(done[0])
        finally:
            for ref in pending:  # the driver stopped early (error, Ctrl-C): drop the rest
                ray.cancel(ref, force=True)

    def _get(self, ref: Any) -> Any:
        ray = self._ray
        try:
            return ray.get(ref)
        except ray.exceptions.RayTaskError as e:
            cause = getattr(e, "cause", None)
            if isinstance(cause, BaseException):
                raise cause from None
            raise
        except ray.exceptions.RayError as e:  # worker or node lost beyond the retries
            raise TranspathError(f"ray: a task failed {self.max_retries + 1} times "
                                 f"({type(e).__name__}: {str(e).splitlines()[0]})") from None

    def close(self) -> None:
        """Stop the local Ray instance this executor started (or leave the cluster)."""
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()
        self._owns = False

    def __enter__(self) -> RayExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def make_executor(kind: str = "local", *, workers: int | None = None,
                  address: str | None = None) -> LocalExecutor | RayExecutor:
    """The executor of ``--executor KIND`` (``local`` or ``ray``). ``workers``: local
    processes (default 1), or the CPUs of a local Ray instance (default: all; ignored
    with ``address``)."""
    if kind == "local":
        if address is not None:
            raise TranspathError("--address: only with --executor ray")
        return LocalExecutor(1 if workers is None else workers)
    if kind == "ray":
        return RayExecutor(address, workers=None if address else workers)
    raise TranspathError(f"--executor: expected one of {', '.join(EXECUTORS)}, got {kind!r}")
