"""``transpath serve``: the browser playground (see :mod:`transpath.web`)."""

from __future__ import annotations

import signal
import socket

import typer

from transpath.errors import TranspathError


def _parse_weights(items: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items:
        mode, sep, path = item.partition("=")
        if not sep or mode not in ("ppm", "cf", "h") or not path:
            raise TranspathError(f"--weights {item!r}: expected MODE=FILE with MODE ppm, cf or h")
        out[mode] = path
    return out


def _check_weights(files: dict[str, str]) -> None:
    """Load each ``--weights`` file once at startup: a bad, crafted or wrong-mode file is
    refused in one line before the server listens, not inside a request."""
    from transpath.planning.network import load_planner_model

    for mode, path in files.items():
        try:
            load_planner_model(mode, path)
        except TranspathError as e:
            raise TranspathError(f"--weights {mode}: {e}") from None


def serve(
    host: str = typer.Option("127.0.0.1", "--host", help="Address to listen on."),
    port: int = typer.Option(8000, "--port", min=0, max=65535,
                             help="Port to listen on (0: any free port)."),
    weights: list[str] = typer.Option(
        [], "--weights", help="MODE=FILE: use FILE instead of the shipped weights for network "
        "mode ppm, cf or h (repeatable). Official-weight planners appear once "
        "`transpath weights fetch-official` has run."),
    data: str | None = typer.Option(
        None, "--data", help="A built TMP dataset folder: 'TMP test task' loads its test split "
        "(default: generated TMP-style maps)."),
    precision: str = typer.Option("fp32", "--precision",
                                  help="Network precision: fp32 (default: the exact "
                                       "reference), bf16 or auto (bf16 where supported)."),
    threads: int = typer.Option(2, "--threads", min=1, help="torch threads for the networks."),
    allowed_host: list[str] = typer.Option(
        [], "--allowed-host", metavar="NAME",
        help="Also answer requests whose Host header is NAME (repeatable; '*.example.org' "
        "for any subdomain). By default only the bind address's names are answered "
        "(DNS-rebinding protection)."),
    any_host: bool = typer.Option(
        False, "--any-host", help="Answer any Host header (e.g. behind a proxy that checks it)."),
) -> None:
    """Start the playground in the browser: draw a map, place a task, compare planners."""
    import torch
    import uvicorn

    from transpath.web.app import allowed_hosts_for, create_app, is_loopback
    from transpath.web.service import PlaygroundConfig

    if precision not in ("fp32", "bf16", "auto"):
        raise TranspathError(f"--precision: expected fp32, bf16 or auto, got {precision!r}")
    torch.set_num_threads(threads)
    hosts = None if any_host else allowed_hosts_for(host, allowed_host)
    files = _parse_weights(weights)
    _check_weights(files)
    app = create_app(PlaygroundConfig(weights=files, data=data, precision=precision),
                     allowed_hosts=hosts)
    try:  # fail with one line, before uvicorn logs a traceback
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind((host, port))
            port = s.getsockname()[1]  # --port 0: the free port the system chose
    except OSError as e:
        raise TranspathError(f"--host {host} --port {port}: cannot listen there ({e.strerror})"
                             ) from None
    if not is_loopback(host):
        typer.echo(f"warning: --host {host} makes the playground reachable from other "
                   "machines. Its API has no authentication and every request can take "
                   "seconds of CPU; serve on 127.0.0.1 (the default) unless you trust the "
                   "network.", err=True)
    if any_host:
        typer.echo("warning: --any-host: the Host header is not checked (no DNS-rebinding "
                   "protection).", err=True)
    typer.echo(f"transpath playground on http://{host}:{port}/ (Ctrl-C stops it)")
    server = _server(uvicorn.Config(app, host=host, port=port, log_level="warning"))
    server.run()
    if signal.SIGINT in server.signals:  # shut down cleanly, then exit as Ctrl-C does (130)
        raise KeyboardInterrupt


def _server(config):  # noqa: ANN001, ANN202 - uvicorn is imported lazily
    """A uvicorn server that remembers which signals stopped it (``.signals``)."""
    import uvicorn

    class Server(uvicorn.Server):
        def handle_exit(self, sig: int, frame) -> None:  # noqa: ANN001
            self.signals.append(sig)
            super().handle_exit(sig, frame)

    server = Server(config)
    server.signals = []
    return server
