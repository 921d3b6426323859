#!/usr/bin/env bash
# Set up transpath for development: a virtualenv in .venv with the CPU build of
# torch and transpath installed editable with its dev tools (pytest, ruff, ...).
# Idempotent: when .venv is already set up for this pyproject.toml it only checks.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

PYTHON="${PYTHON:-python3}"
VENV=".venv"

if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 10))' 2>/dev/null; then
    echo "error: transpath needs Python >= 3.10 ($PYTHON is $("$PYTHON" -V 2>&1 || echo missing))" >&2
    exit 1
fi
if [ ! -x "$VENV/bin/python" ]; then
    echo "setup: creating $VENV" >&2
    "$PYTHON" -m venv "$VENV"
fi

stamp="$VENV/.transpath-setup"
want="$(sha256sum < pyproject.toml | cut -d' ' -f1) $(pwd)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] \
        && "$VENV/bin/python" -c 'import torch, transpath' 2>/dev/null; then
    exit 0
fi

# torch first, pinned, so that pip picks the CPU wheel (a bare requirement can
# pull a multi-GB CUDA build), then transpath itself.
"$VENV/bin/python" -m pip install torch==2.13.0
"$VENV/bin/python" -m pip install -e ".[dev]"
echo "$want" > "$stamp"
echo "setup: done ($VENV)" >&2
