"""The ``transpath`` command line: one module per command group in this package
(``solve``, ``data``, ``train``, ``evaluate``, ``weights``, ``serve``); this file only
assembles them. Errors meant for users (``TranspathError``, ``ValueError``,
``FileNotFoundError``) are printed on one line and exit with status 2.
"""

from __future__ import annotations

import sys

import typer

app = typer.Typer(
    rich_markup_mode=None,  # plain help: wraps at any width instead of cutting with "…"
    name="transpath",
    help="Grid pathfinding with learned heuristics (TransPath and beyond).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _root() -> None:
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


def _caused_by_interrupt(e: BaseException) -> bool:
    """Whether ``e`` was raised because of a KeyboardInterrupt (in its cause/context chain)."""
    seen = 0
    while e is not None and seen < 20:
        if isinstance(e, KeyboardInterrupt):
            return True
        e = e.__cause__ or e.__context__  # type: ignore[assignment]
        seen += 1
    return False


def main() -> None:
    """Console entry point: run the app, turn user errors into one-line messages."""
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
    except SystemError as e:
        # a Ctrl-C that lands inside a compiled (numba) kernel surfaces as "returned a
        # result with an exception set", with the KeyboardInterrupt chained to it
        if not _caused_by_interrupt(e):
            raise
        print("Interrupted.", file=sys.stderr)
        sys.exit(130)
    except MemoryError as e:  # numpy's _ArrayMemoryError included
        detail = f" ({e})" if str(e) else ""
        print(f"error: out of memory{detail}; use a smaller input or setting", file=sys.stderr)
        sys.exit(2)
    except (ValueError, FileNotFoundError, IsADirectoryError, PermissionError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    except RuntimeError as e:  # torch's CPU/GPU allocators raise RuntimeError when out of memory
        text = str(e)
        if "allocate" not in text and "out of memory" not in text.lower():
            raise
        print(f"error: out of memory ({text.splitlines()[0][:200]}); use a smaller input or "
              "setting", file=sys.stderr)
        sys.exit(2)
    except Exception as e:  # click usage errors and the like
        try:
            from click import ClickException
        except ModuleNotFoundError:  # typer >= 0.29 vendors click
            from typer._click.exceptions import ClickException

        if isinstance(e, ClickException):
            e.show()
            sys.exit(e.exit_code)
        raise
    # typer/click (standalone_mode=False) *return* 130 after a Ctrl-C instead of raising
    if isinstance(rc, int) and rc != 0:
        if rc == 130:
            print("Interrupted.", file=sys.stderr)
        sys.exit(rc)
