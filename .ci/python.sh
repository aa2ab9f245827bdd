#!/usr/bin/env bash
# Python package (python/): install what a fresh machine lacks, build and install the
# package with pip (maturin backend) when its sources changed since the last install, and
# run its pytest suite. Run by `cargo test` (tests/python.rs) and usable alone.
# Fails when pytest fails or collects no test (its exit code 5).
# `.ci/python.sh deps` only installs the Python packages the tests need (pytest, the peers
# the suites compare with, maturin): tests/setup.rs runs it once before any test uses them.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v cargo >/dev/null 2>&1; then
  [ -f "$HOME/.cargo/env" ] && . "$HOME/.cargo/env"
fi
command -v cargo >/dev/null || { echo "cargo not found: install Rust with rustup" >&2; exit 1; }
PY="${PYTHON:-python3}"
command -v "$PY" >/dev/null || { echo "$PY not found: install Python >= 3.10" >&2; exit 1; }
"$PY" -m pip --version >/dev/null 2>&1 || "$PY" -m ensurepip --upgrade

# Test requirements: each installed only when its import fails (a second run installs
# nothing). The package itself pulls numpy.
need=()
"$PY" -c "import pytest" 2>/dev/null || need+=("pytest>=7")
"$PY" -c "import roboticstoolbox" 2>/dev/null || need+=("roboticstoolbox-python==1.5.0")
# eaik: an independent analytic IK (python/tests/test_eaik.py, python/bench/peers.py).
"$PY" -c "import eaik" 2>/dev/null || need+=("eaik==1.2.2")
"$PY" -c "import maturin" 2>/dev/null || need+=("maturin>=1.5,<2")
# toppra 0.6.10: the first 0.6 release with a wheel built against NumPy 2 (tests/time_optimal.rs).
"$PY" -c "import toppra" 2>/dev/null || need+=("toppra==0.6.10")
if [ "${#need[@]}" -gt 0 ]; then
  echo "pip install ${need[*]}"
  "$PY" -m pip install -q "${need[@]}"
fi
[ "${1:-}" = deps ] && exit 0

# The package: rebuilt and reinstalled only when a file it is built from changed since the
# installed copy was built. The stamp (a hash of those files and the checkout's path) is
# written next to the installed package, so that another checkout's install, or a change
# here, is always rebuilt.
stamp=$( { pwd; find Cargo.toml Cargo.lock src python/Cargo.toml python/pyproject.toml python/src python/redres \
          -type f ! -name '*.pyc' -print0 | sort -z | xargs -0 sha256sum; } | sha256sum | cut -d' ' -f1)
stamp_file=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/redres-source.stamp
if [ -f "$stamp_file" ] && [ "$(cat "$stamp_file")" = "$stamp" ] \
   && "$PY" -c "import redres" 2>/dev/null; then
  echo "redres package up to date (stamp $stamp)"
else
  "$PY" -m pip uninstall -q -y redres 2>/dev/null || true
  # No build isolation: maturin is installed above, so a second run needs no download.
  "$PY" -m pip install -q --no-build-isolation ./python
  echo "$stamp" > "$stamp_file"
fi
"$PY" -c "import redres; print('redres', redres.__version__, 'from', redres.__file__)"

set +e
"$PY" -m pytest -q -p no:cacheprovider python/tests
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests: failing" >&2
  exit 1
fi
exit "$rc"
