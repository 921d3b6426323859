"""The ``transpath`` command line: one module per command group in this package
(``solve``, ``data``, ``train``, ``evaluate``, ``weights``, ``serve``); this file only
assembles them and turns errors into exit statuses (:data:`EXIT_CODES`).

Errors meant for users (``TranspathError``, ``ValueError``, ``OSError``...) are
printed on one line, usage errors with click's usage line; neither shows a traceback.
"""

from __future__ import annotations

import errno
import importlib
import os
import sys
from typing import Any

import typer

#: The exit statuses of every ``transpath`` command (also in the README and ``--help``).
EXIT_CODES = {
    0: "success",
    1: "some goal was unreachable (solve; the results are still printed)",
    2: "usage error, bad input, or a file or the output that cannot be read or written",
    130: "interrupted (Ctrl-C)",
    141: "the output pipe was closed early (e.g. `transpath solve ... | head`: 128 + SIGPIPE)",
}
EXIT_BROKEN_PIPE = 141

app = typer.Typer(
    rich_markup_mode=None,  # plain help: wraps at any width instead of cutting with "…"
    name="transpath",
    help="Grid pathfinding with learned heuristics (TransPath and beyond).\n\n"
         "Exit status: " + "; ".join(f"{k} {v}" for k, v in EXIT_CODES.items()) + ".",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _print_version(value: bool) -> None:
    if value:
        from transpath import __version__

        typer.echo(f"transpath {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", is_eager=True, callback=_print_version,
                                 help="Print the version of transpath and exit."),
) -> None:
    """Grid pathfinding with learned heuristics (TransPath and beyond)."""


# --- command registration (one line per module; keep it this way) -----------
from transpath.cli.solve import solve; app.command("solve")(solve)  # noqa: E402, E702, I001
from transpath.cli.weights import weights_app; app.add_typer(weights_app, name="weights")  # noqa: E402, E702, I001
from transpath.cli.data import data_app; app.add_typer(data_app, name="data")  # noqa: E402, E702, I001
from transpath.cli.evaluate import register as _register_eval; _register_eval(app)  # noqa: E402, E702, I001
from transpath.cli.train import train; app.command("train")(train)  # noqa: E402, E702, I001
from transpath.cli.train import export; app.command("export")(export)  # noqa: E402, E702, I001
from transpath.cli.serve import serve; app.command("serve")(serve)  # noqa: E402, E702, I001
# -----------------------------------------------------------------------------


class OutputError(Exception):
    """Writing to stdout or stderr failed (a closed pipe, a full disk...).

    Deliberately not an ``OSError``: no library on the way (typer catches ``EPIPE``
    and exits 1, the status of "goal unreachable") handles it before :func:`main`.
    """

    def __init__(self, stream: str, error: OSError):
        super().__init__(f"cannot write to standard {stream}: {error.strerror or error}")
        self.stream = stream
        self.errno = error.errno


class _GuardedStream:
    """``sys.stdout`` / ``sys.stderr`` as they are, except that a failed write or flush
    raises :class:`OutputError`."""

    def __init__(self, stream: Any, name: str):
        self._stream = stream
        self._name = name

    def write(self, text: Any) -> int:
        try:
            return self._stream.write(text)
        except OSError as e:
            raise OutputError(self._name, e) from e

    def writelines(self, lines: Any) -> None:
        for line in lines:
            self.write(line)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as e:
            raise OutputError(self._name, e) from e

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _click_classes(name: str) -> tuple[type[BaseException], ...]:
    """The exception class ``name`` of typer's vendored click (typer >= 0.29) and of
    click itself, where each is installed: typer raises the former, older typers the
    latter, and neither derives from the other."""
    out = []
    for module in ("typer._click.exceptions", "click.exceptions"):
        try:
            cls = getattr(importlib.import_module(module), name, None)
        except ImportError:
            continue
        if isinstance(cls, type) and cls not in out:
            out.append(cls)
    return tuple(out)


def _caused_by_interrupt(e: BaseException) -> bool:
    """Whether ``e`` was raised because of a KeyboardInterrupt (in its cause/context chain)."""
    seen = 0
    while e is not None and seen < 20:
        if isinstance(e, KeyboardInterrupt):
            return True
        e = e.__cause__ or e.__context__  # type: ignore[assignment]
        seen += 1
    return False


def _silence(fd: int) -> None:
    """Point ``fd`` at /dev/null, so that the interpreter's last flush cannot fail again
    (what Python's documentation on SIGPIPE recommends)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, fd)
    except OSError:
        pass


def _os_message(e: OSError) -> str:
    """``file: reason`` for an OSError (not Python's ``[Errno N] reason: 'file'``)."""
    if e.filename is not None and e.strerror:
        target = f" -> {e.filename2}" if e.filename2 is not None else ""
        return f"{e.filename}{target}: {e.strerror}"
    return e.strerror if e.strerror else str(e)


def _error(message: str, code: int = 2) -> None:
    """Print ``error: message`` on one line to stderr and exit with ``code``."""
    try:
        print(f"error: {message}", file=sys.stderr, flush=True)
    except (OSError, OutputError):
        pass
    sys.exit(code)


def main() -> None:
    """Console entry point: run the app, turn errors into one line and an exit status
    (:data:`EXIT_CODES`)."""
    stdout, stderr = sys.stdout, sys.stderr
    sys.stdout = _GuardedStream(stdout, "output")  # type: ignore[assignment]
    sys.stderr = _GuardedStream(stderr, "error")  # type: ignore[assignment]
    try:
        rc = _run()
        sys.stdout.flush()  # a full disk shows here at the latest, not at interpreter exit
    except OutputError as e:
        sys.stdout, sys.stderr = stdout, stderr
        _silence(1 if e.stream == "output" else 2)
        if e.errno == errno.EPIPE:
            sys.exit(EXIT_BROKEN_PIPE)  # the reader went away: nothing to report
        _error(str(e))
    finally:
        sys.stdout, sys.stderr = stdout, stderr
    if isinstance(rc, int) and rc != 0:
        sys.exit(rc)


def _run() -> Any:
    """Run the app; user errors become one line on stderr and ``sys.exit``. Returns the
    exit status typer hands back (non-standalone mode returns the code of ``Exit``)."""
    try:
        rc = app(standalone_mode=False)
    except typer.Exit as e:
        sys.exit(e.exit_code)
    except typer.Abort:
        print("Aborted.", file=sys.stderr)
        sys.exit(130)
    except KeyboardInterrupt:
        print("Interrupted.", file=sys.stderr)
        sys.exit(130)
    except OutputError:
        raise
    except SystemError as e:
        # a Ctrl-C that lands inside a compiled (numba) kernel surfaces as "returned a
        # result with an exception set", with the KeyboardInterrupt chained to it
        if not _caused_by_interrupt(e):
            raise
        print("Interrupted.", file=sys.stderr)
        sys.exit(130)
    except MemoryError as e:  # numpy's _ArrayMemoryError included
        detail = f" ({e})" if str(e) else ""
        _error(f"out of memory{detail}; use a smaller input or setting")
    except ValueError as e:  # TranspathError included
        _error(str(e))
    except OSError as e:  # a file that is missing, a folder, unreadable, unwritable...
        if e.errno == errno.EPIPE:
            raise OutputError("output", e) from e
        _error(_os_message(e))
    except RuntimeError as e:  # torch's CPU/GPU allocators raise RuntimeError when out of memory
        text = str(e)
        if "allocate" not in text and "out of memory" not in text.lower():
            raise
        _error(f"out of memory ({text.splitlines()[0][:200]}); use a smaller input or setting")
    except Exception as e:  # click's usage errors: typer's vendored click, or click
        if isinstance(e, _click_classes("NoArgsIsHelpError")):
            typer.echo(e.ctx.get_help())  # type: ignore[attr-defined]  # no arguments: help
            sys.exit(0)
        if isinstance(e, _click_classes("ClickException")):
            e.show()  # type: ignore[attr-defined]  # the usage line, then "Error: ..."
            code = int(getattr(e, "exit_code", 2))
            sys.exit(2 if code == 1 else code)  # 1 means "goal unreachable" here
        raise
    if rc == 130:  # typer/click (standalone_mode=False) *return* 130 after a Ctrl-C
        print("Interrupted.", file=sys.stderr)
    return rc
