#!/usr/bin/env bash
# Install what the browser test of `redres view` (tests/view.rs) needs on a fresh Debian
# machine: Debian's chromium (never a downloaded browser build), Node.js ≥ 18 with npm,
# and playwright-core as pinned by tests/browser/package-lock.json.
# Called from .ci/run before `cargo test`; idempotent (installs only what is missing,
# reinstalls node_modules only when it differs from the lock file).
set -euo pipefail
cd "$(dirname "$0")/.."

sudo_() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

need=()
command -v chromium >/dev/null 2>&1 || need+=(chromium)
command -v node >/dev/null 2>&1 || need+=(nodejs)
command -v npm >/dev/null 2>&1 || need+=(npm)
if [ "${#need[@]}" -gt 0 ]; then
  echo "apt-get install ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  sudo_ apt-get update -qq
  sudo_ apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

chromium --version 2>/dev/null | head -n 1
node_major=$(node -p 'process.versions.node.split(".")[0]')
if [ "$node_major" -lt 18 ]; then
  echo "node $(node --version) is too old: playwright-core needs Node.js ≥ 18" >&2
  exit 1
fi
echo "node $(node --version), npm $(npm --version)"

# npm ci only when node_modules does not hold exactly what the lock file pins (npm keeps
# its own copy of the lock in node_modules/.package-lock.json).
cd tests/browser
want=$(node -p 'require("./package-lock.json").packages["node_modules/playwright-core"].version')
have=$(node -p 'try { require("./node_modules/playwright-core/package.json").version } catch { "" }')
if [ "$want" != "$have" ]; then
  # playwright-core downloads no browser at install time; the variable makes sure of it.
  PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error
fi
echo "playwright-core $(node -p 'require("./node_modules/playwright-core/package.json").version')"
