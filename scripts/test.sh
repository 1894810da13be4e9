#!/usr/bin/env bash
# The test command: sets everything up on a fresh machine, then runs the whole suite.
# Usage: bash scripts/test.sh [pytest args]   (e.g. `-m "not slow"` for the quick subset)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup_env.sh" test
cd "$ROOT"
export HF_HUB_OFFLINE=1 MUJOCO_GL="${MUJOCO_GL:-egl}" PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-egl}"
set +e
"$ROOT/.venv/bin/python" -m ruff check lerobot_awac lerobot_policy_awac scripts tests
lint_rc=$?
"$ROOT/.venv/bin/python" -m pytest "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then echo "[test] pytest collected no tests"; rc=0; fi
if [ "$lint_rc" -ne 0 ]; then echo "[test] ruff found problems"; [ "$rc" -eq 0 ] && rc=$lint_rc; fi
exit "$rc"
