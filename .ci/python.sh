#!/usr/bin/env bash
# Python package (python/): install what a fresh machine lacks, build and install the
# package with pip (maturin backend), run its pytest suite. Called from .ci/run.
# Fails when pytest fails or collects no test (its exit code 5).
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v cargo >/dev/null 2>&1; then
  [ -f "$HOME/.cargo/env" ] && . "$HOME/.cargo/env"
fi
command -v cargo >/dev/null || { echo "cargo not found: install Rust with rustup" >&2; exit 1; }
PY="${PYTHON:-python3}"
command -v "$PY" >/dev/null || { echo "$PY not found: install Python >= 3.9" >&2; exit 1; }
"$PY" -m pip --version >/dev/null 2>&1 || "$PY" -m ensurepip --upgrade

# Test requirements (the package itself pulls numpy; maturin comes with the build).
need=()
"$PY" -c "import pytest" 2>/dev/null || need+=("pytest>=7")
"$PY" -c "import roboticstoolbox" 2>/dev/null || need+=("roboticstoolbox-python==1.5.0")
if [ "${#need[@]}" -gt 0 ]; then
  "$PY" -m pip install "${need[@]}"
fi

"$PY" -m pip install ./python
"$PY" -c "import redres; print('redres', redres.__version__, 'from', redres.__file__)"

set +e
"$PY" -m pytest -q python/tests
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: failing" >&2
  exit 1
fi
exit "$rc"
