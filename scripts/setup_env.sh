#!/usr/bin/env bash
# Create .venv with a working Python 3.12 (PATH first, then pyenv) and install this package.
# Usage: scripts/setup_env.sh [extra]   e.g. `scripts/setup_env.sh test`. Safe to rerun.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
EXTRA="${1:-}"

python_ok() { "$1" -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 12) else 1)' >/dev/null 2>&1; }

find_python312() {
    local cand
    for cand in python3.12 python3 python; do
        if command -v "$cand" >/dev/null 2>&1 && python_ok "$cand"; then command -v "$cand"; return 0; fi
    done
    if command -v pyenv >/dev/null 2>&1 || [ -d "${PYENV_ROOT:-$HOME/.pyenv}" ]; then
        local root="${PYENV_ROOT:-$HOME/.pyenv}"
        command -v pyenv >/dev/null 2>&1 && root="$(pyenv root)"
        for cand in "$root"/versions/3.12*/bin/python3.12; do
            if [ -x "$cand" ] && python_ok "$cand"; then echo "$cand"; return 0; fi
        done
    fi
    return 1
}

if [ ! -x "$VENV/bin/python" ] || ! python_ok "$VENV/bin/python"; then
    if ! PY="$(find_python312)"; then
        echo "error: lerobot 0.6.1 needs Python 3.12, and none was found on PATH or in pyenv." >&2
        echo "       Install one (e.g. 'pyenv install 3.12.1') and rerun." >&2
        exit 1
    fi
    echo "[setup] creating $VENV with $PY"
    rm -rf "$VENV"
    "$PY" -m venv "$VENV"
    "$VENV/bin/python" -m pip install --quiet --upgrade pip
fi

SPEC="$ROOT"
[ -n "$EXTRA" ] && SPEC="$ROOT[$EXTRA]"
# Skip the slow resolver pass when the installed package already matches pyproject.toml.
STAMP="$VENV/.installed-$(sha1sum "$ROOT/pyproject.toml" | cut -c1-12)-${EXTRA:-base}"
if [ ! -f "$STAMP" ]; then
    echo "[setup] installing $SPEC (first run downloads torch, ~3 GB; a few minutes)"
    "$VENV/bin/python" -m pip install --quiet -e "$SPEC"
    touch "$STAMP"
else
    "$VENV/bin/python" -m pip install --quiet --no-deps -e "$SPEC" >/dev/null
fi
echo "[setup] ready: $VENV ($("$VENV/bin/python" --version))"
