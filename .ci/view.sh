#!/usr/bin/env bash
# Install what the browser test of `redres view` (tests/view.rs) needs: Debian's chromium
# (never a downloaded browser build) and playwright-core from tests/browser/package-lock.json.
# Called from .ci/run before the tests; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v chromium >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq chromium >/dev/null
fi
chromium --version 2>/dev/null | head -n 1
command -v node >/dev/null || { echo "node not found: the browser test needs Node.js" >&2; exit 1; }
# playwright-core downloads no browser at install time; this makes sure of it.
(cd tests/browser && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
