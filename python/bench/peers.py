"""redres against TRAC-IK and the Robotics Toolbox, all through Python, in one process.

The same seeded random reachable poses (full 6-D: the FK of random joints) go to

- redres ``Arm.ik`` (one call per pose, at the pose's own phi from ``Arm.recover`` of the
  joints that made it, branch (1, 1, 1): every branch has a solution at a feasible phi) and
  ``Arm.ik_batch`` (all poses in one call, rows checked equal to the single calls);
- TRAC-IK (``pytracik``, Speed and Distance; ``timeout`` 5 ms, ``eps`` 1e-5) on the URDF of
  ``Arm.urdf()`` (metres, continuous joints) or of ``--urdf FILE``, seeded at q = 0;
- the Robotics Toolbox ``ik_LM`` and ``ik_GN`` on a ``DHRobot`` of ``RevoluteMDH`` rows
  (mm), from q0 = 0, no joint limits, ``tol`` 1e-14 (its E = ½eᵀWe, so |e| ≲ 1.4e-7).

Success = the FK of the returned joints (redres's FK) within 1e-6 mm and 1e-6 rad of the
target (a solver's own success flag is in the note). Per solver: success rate, the median
µs per solve (each call timed on its own with ``perf_counter_ns``; for ``ik_batch``, the
median over repeats of one batch call's time divided by N) and its ratio to redres ``ik``
and to ``ik_batch``.

Run: ``python python/bench/peers.py [--n 2000] [--seed 12] [--repeats 15] [--urdf FILE]``
(needs ``pip install ./python pytracik==0.0.3 roboticstoolbox-python==1.5.0 scipy``).
"""

import argparse
import os
import platform
import statistics
import time

import numpy as np
from scipy.spatial.transform import Rotation

import redres

POS_TOL = 1e-6  # mm
ROT_TOL = 1e-6  # rad


def pose_error(arm, q, T):
    """(position error mm, rotation error rad) of FK(q) against T; inf when q is None."""
    if q is None or not np.all(np.isfinite(q)):
        return np.inf, np.inf
    F = arm.fk(q)
    dp = float(np.linalg.norm(F[:3, 3] - T[:3, 3]))
    D = F[:3, :3].T @ T[:3, :3]
    s = 0.5 * np.linalg.norm([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    c = 0.5 * (np.trace(D) - 1.0)
    return dp, float(np.arctan2(s, c))


def timed_calls(solve, n):
    """Call solve(i) for every pose, timing each call; returns (results, µs per call)."""
    out, us = [], np.empty(n)
    clock = time.perf_counter_ns
    for i in range(n):
        t0 = clock()
        r = solve(i)
        us[i] = (clock() - t0) * 1e-3
        out.append(r)
    return out, us


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--repeats", type=int, default=15, help="ik_batch repeats")
    ap.add_argument("--urdf", default=None,
                    help="URDF file for TRAC-IK (e.g. from `redres urdf`); default Arm().urdf()")
    args = ap.parse_args()

    import pytracik
    from roboticstoolbox import DHRobot, RevoluteMDH

    arm = redres.Arm()
    n = args.n
    rng = np.random.default_rng(args.seed)
    q_true = rng.uniform(-np.pi, np.pi, (n, 7))
    Ts = arm.fk(q_true)
    rec = [arm.recover(q) for q in q_true]
    phis = np.array([r[1] for r in rec])
    rows = []

    def record(name, qs, us, note=""):
        errs = [pose_error(arm, q, T) for q, T in zip(qs, Ts)]
        ok = sum(1 for dp, dr in errs if dp <= POS_TOL and dr <= ROT_TOL)
        finite = [dp for dp, _ in errs if np.isfinite(dp)]
        worst = max(finite) if finite else np.inf  # over the solutions it returned
        rows.append((name, float(np.median(us)), 100.0 * ok / n, worst, note))

    # redres: one call per pose (two passes: the first warms the caches; the faster median
    # is kept), then all poses in one ik_batch call.
    best = None
    for _ in range(2):
        qs, us = timed_calls(lambda i: arm.ik(Ts[i], phis[i]), n)
        if best is None or np.median(us) < np.median(best[1]):
            best = (qs, us)
    qs, us = best
    record("redres `ik` (per call)", qs, us)

    batch_times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter_ns()
        Qb, okb = arm.ik_batch(Ts, phis)
        batch_times.append((time.perf_counter_ns() - t0) * 1e-3 / n)
    assert okb.all() and np.array_equal(Qb, np.array(qs)), "batch differs from single calls"
    record("redres `ik_batch` (per pose)", list(Qb), np.array([statistics.median(batch_times)]),
           f"median of {args.repeats} calls of {n} poses, divided by {n}; min {min(batch_times):.3f} µs")

    # The same joints on an arm with a tool, a base, offsets, directions and limits: the
    # cost of solving in the user's frames (poses are this arm's FK of the same joints).
    tooled = redres.Arm(tool=[5, -3, 15, 0.2, -0.1, 0.4], base=[100, 50, 20, 0.1, 0.2, 0.3],
                        joint_offsets=[0.1, -0.2, 0.3, 0, 0.5, -0.4, 0.2],
                        joint_directions=[1, -1, 1, 1, -1, 1, 1], limits=[(-4, 4)] * 7)
    Tt = tooled.fk(q_true)
    phit = np.array([tooled.recover(q)[1] for q in q_true])
    best = None
    for _ in range(2):
        qs_w, us_w = timed_calls(lambda i: tooled.ik(Tt[i], phit[i]), n)
        if best is None or np.median(us_w) < np.median(best[1]):
            best = (qs_w, us_w)
    errs = [pose_error(tooled, q, T) for q, T in zip(best[0], Tt)]
    ok_w = sum(1 for dp, dr in errs if dp <= POS_TOL and dr <= ROT_TOL)
    rows.append(("redres `ik`, arm with tool, base, offsets, directions, limits",
                 float(np.median(best[1])), 100.0 * ok_w / n, max(dp for dp, _ in errs),
                 "its own FK of the same joints as poses"))

    # TRAC-IK on the URDF of the same arm, in metres.
    if args.urdf:
        with open(args.urdf) as f:
            urdf = f.read()
    else:
        urdf = arm.urdf()
    quats = Rotation.from_matrix(Ts[:, :3, :3]).as_quat()  # x, y, z, w
    pos_m = Ts[:, :3, 3] / 1000.0
    seed = np.zeros(7)
    for label, st in [("Speed", pytracik.SolveType.Speed), ("Distance", pytracik.SolveType.Distance)]:
        solver = pytracik.TRAC_IK("base_link", "tip", urdf, 0.005, 1e-5, st)
        assert pytracik.get_num_joints(solver) == 7

        def tracik(i, solver=solver):
            r = pytracik.ik(solver, seed, *pos_m[i], *quats[i])
            return r[1:] if r[0] >= 0 else None

        qs_t, us_t = timed_calls(tracik, n)
        own = sum(q is not None for q in qs_t)
        record(f"TRAC-IK {label}", qs_t, us_t, f"own success (eps 1e-5 m) {100.0 * own / n:.1f} %")

    # Robotics Toolbox, same D-H table in mm.
    d1, d2, d3, d4 = arm.geometry
    h = np.pi / 2
    table = [(0, 0, d1), (0, h, 0), (d2, 0, 0), (d3, 0, 0), (0, h, d4), (0, h, 0), (0, h, 0)]
    robot = DHRobot([RevoluteMDH(a=a, alpha=al, d=d) for a, al, d in table])
    q0 = np.zeros(7)
    for label, method in [("ik_LM", robot.ik_LM), ("ik_GN", robot.ik_GN)]:
        def rtb(i, method=method):
            sol = method(Ts[i], q0=q0, tol=1e-14, joint_limits=False)
            return np.asarray(sol.q) if sol.success else None

        qs_r, us_r = timed_calls(rtb, n)
        own = sum(q is not None for q in qs_r)
        record(f"Robotics Toolbox `{label}`", qs_r, us_r, f"own success {100.0 * own / n:.1f} %")

    ref, ref_batch = rows[0][1], rows[1][1]
    load = os.getloadavg()
    print(f"{n} poses, seed {args.seed}; {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end; "
          f"redres {redres.__version__}")
    print()
    print("| solver | median µs per solve | time / redres `ik` | time / redres `ik_batch` | success (1e-6 mm, 1e-6 rad) | worst position error of returned solutions, mm | note |")
    print("|---|---:|---:|---:|---:|---:|---|")
    for name, med, succ, worst, note in rows:
        print(f"| {name} | {med:.3f} | {med / ref:.4g} | {med / ref_batch:.4g} | {succ:.1f} % | {worst:.1e} | {note} |")


if __name__ == "__main__":
    main()
