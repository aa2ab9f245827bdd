#!/usr/bin/env python3
"""Case 3 at 1000 and 10 000 samples: CPU, wall and peak RSS of `redres plan`, and their ratio.

Writes configs/case3.toml with `samples = 1000` and `samples = 10000` to a temporary folder,
then alternates the builds run by run (`os.wait4` gives each run's CPU time and peak RSS,
`time.perf_counter` its wall time); prints each build's medians and the 10 000 / 1000
ratios (issue 24: ≤ 12×, ≤ 200 MB). Cargo does not run this file; BENCHMARKS.md names it.

    python3 benches/plan_scaling.py 5 main=OLD_BINARY new=target/release/redres
"""
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

from plan_wall import parse_builds


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__.split("\n\n")[-1].strip())
    runs = int(sys.argv[1])
    builds = parse_builds(sys.argv[2:], "plan_scaling.py")
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    text = open(os.path.join(root, "configs", "case3.toml")).read()
    tmp = tempfile.mkdtemp(prefix="plan_scaling-")
    configs = {}
    for n in (1000, 10000):
        t, k = re.subn(r"(?m)^samples = \d+", f"samples = {n}", text)
        if k != 1:
            sys.exit("plan_scaling.py: configs/case3.toml has no single `samples = N` line")
        configs[n] = os.path.join(tmp, f"c{n}.toml")
        open(configs[n], "w").write(t)
    res = {}
    loads = []
    for _ in range(runs):
        for label, path in builds:
            for n, cfg in configs.items():
                t0 = time.perf_counter()
                p = subprocess.Popen(
                    [path, "plan", cfg, "--no-figures", "--out", os.path.join(tmp, "out")],
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
                _, status, ru = os.wait4(p.pid, 0)
                wall = time.perf_counter() - t0
                if status != 0:
                    sys.exit(f"plan_scaling.py: {path} failed on {cfg} (status {status})")
                res.setdefault((label, n), []).append((ru.ru_utime + ru.ru_stime, wall, ru.ru_maxrss / 1024))
        loads.append(os.getloadavg()[0])
    for label, _ in builds:
        a, z = res[(label, 1000)], res[(label, 10000)]
        med = lambda xs, i: statistics.median(x[i] for x in xs)
        print(
            f"{label:8} cpu {med(a, 0):.3f} / {med(z, 0):.3f} s = {med(z, 0) / med(a, 0):.2f}x; "
            f"wall {med(a, 1):.3f} / {med(z, 1):.3f} s = {med(z, 1) / med(a, 1):.2f}x; "
            f"peak RSS {med(a, 2):.1f} / {med(z, 2):.1f} MB  (n={runs})"
        )
    print(f"load (1 min) during: {min(loads):.2f}-{max(loads):.2f}")


if __name__ == "__main__":
    main()
