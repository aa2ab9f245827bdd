#!/usr/bin/env python3
"""Wall time of `redres plan`, ms resolution: `time.perf_counter` around `subprocess.run`.

Alternates the builds (and the configs, and with/without figures) run by run, so that a
noisy machine slows every series alike; prints medians, min, max and each build's ratio to
the first one, and the load average during the runs. Cargo does not run this file (it is
not a `.rs` bench); BENCHMARKS.md names it where its numbers are used.

    python3 benches/plan_wall.py 20 main=OLD_BINARY new=target/release/redres
    python3 benches/plan_wall.py 12 new=target/release/redres \
        --config configs/case3.toml --config configs/case4.toml --no-figures-only
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time


def parse_builds(args, script):
    """`LABEL=BINARY` arguments as (label, path) pairs; exits naming the bad one."""
    builds = []
    for b in args:
        if "=" not in b:
            sys.exit(f"{script}: {b!r} is not LABEL=BINARY")
        label, path = b.split("=", 1)
        if not os.access(path, os.X_OK):
            sys.exit(f"{script}: {path} is not an executable")
        builds.append((label, path))
    return builds


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=int, help="alternations")
    ap.add_argument("builds", nargs="+", metavar="LABEL=BINARY", help="redres binaries")
    ap.add_argument("--config", action="append", help="config (repeatable; default configs/case3.toml)")
    ap.add_argument("--no-figures-only", action="store_true", help="skip the runs with figures")
    a = ap.parse_args()
    builds = parse_builds(a.builds, "plan_wall.py")
    configs = a.config or ["configs/case3.toml"]
    modes = {"nofig": ["--no-figures"]} if a.no_figures_only else {"nofig": ["--no-figures"], "fig": []}
    res = {(l, c, m): [] for l, _ in builds for c in configs for m in modes}
    loads = []
    tmp = tempfile.mkdtemp(prefix="plan-wall-")
    for _ in range(a.runs):
        for c in configs:
            for m, flags in modes.items():
                for l, b in builds:
                    out = os.path.join(tmp, f"{l}-{m}")
                    t0 = time.perf_counter()
                    r = subprocess.run([b, "plan", c, "--out", out] + flags,
                                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
                    dt = time.perf_counter() - t0
                    if r.returncode != 0:
                        sys.exit(f"plan_wall.py: {l} {c} {m} failed: {r.stderr.decode().strip()}")
                    res[(l, c, m)].append(dt)
        loads.append(os.getloadavg()[0])
    for c in configs:
        for m in modes:
            base = statistics.median(res[(builds[0][0], c, m)])
            for l, _ in builds:
                v = sorted(res[(l, c, m)])
                med = statistics.median(v)
                print(f"{c} {m:5s} {l:8s} median {med * 1000:7.1f} ms  min {v[0] * 1000:7.1f}  "
                      f"max {v[-1] * 1000:7.1f}  ratio to {builds[0][0]} {med / base:.3f}  (n={len(v)})")
    print(f"load (1 min) during: {min(loads):.2f}-{max(loads):.2f}")


if __name__ == "__main__":
    main()
