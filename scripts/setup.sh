#!/usr/bin/env bash
# Set up transpath: a virtualenv in .venv with the CPU build of torch and transpath
# installed editable, then the search kernels compiled into the user cache
# (~/.cache/transpath/numba). Idempotent: when .venv is already set up for this
# pyproject.toml (and these options) it only checks.
#
#   scripts/setup.sh            what the library, the CLI and the demo need
#   scripts/setup.sh --dev      also the dev tools and every optional engine the tests
#                               exercise (pytest, ruff, hypothesis, ray, onnx, openvino, ...)
#   scripts/setup.sh --browser  also chromium + chromedriver through apt-get (as root), for
#                               the playground's end-to-end browser test (CI uses this)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

BROWSER=0
DEV=0
for arg in "$@"; do
    case "$arg" in
        --browser) BROWSER=1 ;;
        --dev) DEV=1 ;;
        -h|--help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "usage: scripts/setup.sh [--dev] [--browser]  (unknown argument: $arg)" >&2
           exit 2 ;;
    esac
done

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

# --browser: Debian's chromium + chromedriver drive the playground's end-to-end browser
# test (tests/test_web_e2e.py); installed when missing and possible (root with apt-get).
# Without it nothing is installed system-wide and that test is skipped.
if [ "$BROWSER" = 1 ] && { ! command -v chromium >/dev/null 2>&1 \
        || ! command -v chromedriver >/dev/null 2>&1; }; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "setup: installing chromium and chromium-driver (apt-get)" >&2
        export DEBIAN_FRONTEND=noninteractive
        apt-get install -y -q chromium chromium-driver >/dev/null 2>&1 \
            || { apt-get update -q >/dev/null 2>&1 \
                 && apt-get install -y -q chromium chromium-driver >/dev/null 2>&1; } \
            || echo "setup: could not install chromium; the browser test will be skipped" >&2
    else
        echo "setup: chromium/chromedriver not found; the browser test will be skipped" >&2
    fi
fi

stamp="$VENV/.transpath-setup"
want="$(sha256sum < pyproject.toml | cut -d' ' -f1) $(pwd)"
have="$(cat "$stamp" 2>/dev/null || true)"
# a --dev setup also serves a plain one; a plain one does not serve --dev
if [ "$DEV" = 0 ] && [ "$have" = "$want dev" ]; then want="$have"; fi
[ "$DEV" = 1 ] && want="$want dev"
if [ "$have" = "$want" ] \
        && "$VENV/bin/python" -c 'import torch, transpath' 2>/dev/null; then
    exit 0
fi

# torch first, pinned, so that pip picks the CPU wheel (a bare requirement can
# pull a multi-GB CUDA build), then transpath itself.
"$VENV/bin/python" -m pip install torch==2.13.0
if [ "$DEV" = 1 ]; then
    "$VENV/bin/python" -m pip install -e ".[dev]"
else
    "$VENV/bin/python" -m pip install -e .
fi
# compile the search kernels now (numba, into the user cache): the first demo or plan()
# then starts at once; prints its own progress line when it compiles
echo "setup: compiling the search kernels (once; a few minutes on 2 cores)" >&2
"$VENV/bin/python" -c 'import transpath.search as s; s.warmup()'
echo "$want" > "$stamp"
echo "setup: done ($VENV)" >&2
