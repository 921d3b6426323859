"""``transpath weights ...``: fetch the official weights, inspect weights files."""

from __future__ import annotations

import json
from pathlib import Path

import typer

weights_app = typer.Typer(rich_markup_mode=None, help="Weights files: fetch the official TransPath weights, inspect.",
                          no_args_is_help=True)


@weights_app.command("fetch-official")
def fetch_official_cmd(
    dest: Path | None = typer.Option(
        None, "--dest", help="Folder for the converted files (default: the user cache, "
        "$TRANSPATH_CACHE/weights or ~/.cache/transpath/weights)."),
    from_dir: Path | None = typer.Option(
        None, "--from", help="Folder already holding focal.pth and cf.pth (no download)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Download the official TransPath weights, verify and convert them to safetensors."""
    from transpath.nn.official import fetch_official

    paths = fetch_official(dest=dest, from_dir=from_dir, progress=not quiet)
    for mode, path in paths.items():
        typer.echo(f"{mode}: {path}")


@weights_app.command("info")
def info_cmd(path: Path = typer.Argument(..., help="A .safetensors weights file.")) -> None:
    """Print a weights file's metadata (model config, source, metrics...)."""
    from transpath.nn.weights import load_weights

    model, metadata = load_weights(path)
    for key in sorted(metadata):
        value = metadata[key]
        if key == "config":
            value = json.dumps(json.loads(value), sort_keys=True)
        typer.echo(f"{key}: {value}")
    typer.echo(f"parameters: {model.num_parameters():,}")
