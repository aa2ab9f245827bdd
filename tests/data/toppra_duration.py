"""The time-optimal duration of a joint path by the `toppra` package (TOPP-RA), for
tests/time_optimal.rs: `python3 toppra_duration.py in.json` prints one JSON line.

in.json: {"s": [N], "q": [N][dof], "max_joint_speed": [dof], "max_joint_acceleration": [dof]}.
The path is toppra's SplineInterpolator through (s, q) with natural end conditions (the
spline redres uses), the grid is s itself, at rest at both ends.
Out: {"duration": T, "seconds": best wall time of the runs, "median": their median}, each run
the spline, the constraints and TOPPRA(...).compute_trajectory; 3 runs, or `--runs N`.
"""

import json
import sys
import time

import numpy as np
import toppra as ta


def main():
    runs = 3
    if "--runs" in sys.argv:
        runs = int(sys.argv[sys.argv.index("--runs") + 1])
    with open(sys.argv[1]) as f:
        d = json.load(f)
    s = np.array(d["s"], dtype=float)
    q = np.array(d["q"], dtype=float)
    v = np.array(d["max_joint_speed"], dtype=float)
    a = np.array(d["max_joint_acceleration"], dtype=float)
    ta.setup_logging("WARNING")
    times, duration = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        path = ta.SplineInterpolator(s, q, bc_type="natural")
        pc_vel = ta.constraint.JointVelocityConstraint(np.stack([-v, v], axis=1))
        pc_acc = ta.constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1))
        instance = ta.algorithm.TOPPRA([pc_vel, pc_acc], path, gridpoints=s)
        traj = instance.compute_trajectory(0, 0)
        times.append(time.perf_counter() - t0)
        if traj is None:
            raise SystemExit("toppra found no parameterisation")
        duration = float(traj.duration)
    times.sort()
    median = times[len(times) // 2]
    print(json.dumps({"duration": duration, "seconds": times[0], "median": median}))


if __name__ == "__main__":
    main()
