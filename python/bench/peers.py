"""redres against EAIK, TRAC-IK and the Robotics Toolbox, all through Python, in one process.

The same seeded random reachable poses (full 6-D: the FK of random joints) go to

- redres ``Arm.ik`` (one call per pose, at the pose's own phi from ``Arm.recover`` of the
  joints that made it, branch (1, 1, 1): every branch has a solution at a feasible phi),
  also with ``out=`` (one preallocated (7,) array), ``Arm.ik_all`` (all 8 branches, also
  with ``out=``) and ``Arm.ik_batch`` (all poses in one call, also with ``out=``; rows
  checked equal to the single calls);
- EAIK (``eaik.IK_HP.HPRobot`` from the arm's joint axes and points at q = 0, joint 4
  locked with ``fixed_axes=[(3, q4)]``; all 8 solutions a call, and ``IK_batched`` with 2
  worker threads, the cores here) on poses whose q4 is that constant, beside redres
  ``ik_all`` and ``ik_batch`` on the same poses; each of EAIK's solutions is checked (not
  timed) to map back to itself through redres ``recover`` -> ``ik``;
- TRAC-IK (``pytracik``, Speed and Distance; ``timeout`` 5 ms, ``eps`` 1e-5) on the URDF of
  ``Arm.urdf()`` (metres, continuous joints) or of ``--urdf FILE``, seeded at q = 0;
- the Robotics Toolbox ``ik_LM`` and ``ik_GN`` on a ``DHRobot`` of ``RevoluteMDH`` rows
  (mm), from q0 = 0, no joint limits, ``tol`` 1e-14 (its E = ½eᵀWe, so |e| ≲ 1.4e-7).

Success = the FK of the returned joints (redres's FK) within 1e-6 mm and 1e-6 rad of the
target (for the calls returning 8 solutions, all 8 must be; a solver's own success flag is
in the note). Per solver: success rate, the median µs per solve and its ratio to redres
``ik``, to ``ik_batch`` and to EAIK's call. The inputs are made before the clock runs (a
list of C-contiguous (4, 4) float64 arrays, a list of Python floats). Calls are timed in
blocks of ``--block`` consecutive calls with ``perf_counter_ns`` (the median over blocks of
the block's time divided by its calls, over two passes, the faster kept; the loop and the
clock are included, ~0.03 µs a call; redres's and EAIK's calls without ``out=`` are made
directly in the loop, the ``out=`` ones and the other peers through a ``lambda``, ~0.05 µs
more); a batch call is timed whole, the median over
``--repeats`` calls divided by N.

With ``--calibrated``, only redres against TRAC-IK on two calibrated arms (the paper's arm
with seeded per-joint corrections of up to 0.2 mm / 1 mrad and 0.5 mm / 3 mrad, loaded from a
``[robot.calibration]`` robot file): TRAC-IK reads ``Arm.urdf()``, the true chain, from
``base_link`` to ``tool``; the poses are the chain's FK of the seeded joints; redres solves at
each pose's own phi and branch (``recover``), exact IK on the chain; success by the chain's
FK.

Run: ``python python/bench/peers.py [--n 2000] [--seed 12] [--repeats 15] [--block 20]
[--urdf FILE] [--calibrated]`` (needs ``pip install ./python pytracik==0.0.3 roboticstoolbox-python==1.5.0
eaik==1.2.2 scipy``). ``OPENBLAS_NUM_THREADS`` is 1 unless set (see below).
"""

import argparse
import os
import platform
import statistics
import time

# numpy's OpenBLAS keeps worker threads that can spin on the other core (they showed in
# profiles of redres calls; a loop of `ik_all` alone ran 3.3 µs a call with them and 1.3
# without, on the 2-core machine of 2026-12-21; in this script the difference was within
# the noise). No timed call uses BLAS. Set before numpy is imported; set it yourself to
# override.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import importlib.util  # noqa: E402
import sys  # noqa: E402

# Every peer is needed (no solver is silently left out of the table): name the missing
# ones and the command that installs them, in one line, instead of a traceback midway.
_NEEDED = {
    "numpy": "numpy",
    "scipy": "scipy",
    "redres": "./python",
    "pytracik": "pytracik==0.0.3",
    "roboticstoolbox": "roboticstoolbox-python==1.5.0",
    "eaik": "eaik==1.2.2",
}
_MISSING = [pkg for mod, pkg in _NEEDED.items() if importlib.util.find_spec(mod) is None]
if _MISSING:
    sys.exit(
        f"peers.py: missing {', '.join(_MISSING)}: run `python3 -m pip install "
        f"{' '.join(_MISSING)}` from the repository's root"
    )

import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

import redres  # noqa: E402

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


def timed_calls(solve, n, block=1):
    """Call solve(i) for every pose, timing blocks of `block` consecutive calls; returns
    (results, µs per call of each block)."""
    out, us = [], []
    clock = time.perf_counter_ns
    for start in range(0, n, block):
        stop = min(n, start + block)
        t0 = clock()
        for i in range(start, stop):
            out.append(solve(i))
        us.append((clock() - t0) * 1e-3 / (stop - start))
    return out, np.array(us)


def timed_direct(f, args, block):
    """f(*a) for each argument tuple, called directly in the loop (no wrapper function,
    so a call costs what it costs from user code), timed in blocks as `timed_calls`."""
    out, us = [], []
    clock = time.perf_counter_ns
    n = len(args)
    for start in range(0, n, block):
        chunk = args[start:start + block]
        t0 = clock()
        if len(chunk[0]) == 2:
            for x, y in chunk:
                out.append(f(x, y))
        else:
            for (x,) in chunk:
                out.append(f(x))
        us.append((clock() - t0) * 1e-3 / len(chunk))
    return out, np.array(us)


def best_of_two(solve, n, block, direct=None):
    """timed_calls (or timed_direct of `direct` = (f, args)) twice (the first pass warms
    the caches); the faster median is kept."""
    best = None
    for _ in range(2):
        r = timed_direct(*direct, block) if direct else timed_calls(solve, n, block)
        if best is None or np.median(r[1]) < np.median(best[1]):
            best = r
    return best


def timed_batch(call, repeats, n):
    """µs per pose of each of `repeats` calls, and the last result."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        r = call()
        times.append((time.perf_counter_ns() - t0) * 1e-3 / n)
    return times, r


def eaik_hp(arm):
    """EAIK's H (joint axes (7, 3)) and P (offsets between points on them (8, 3)) of the
    arm at q = 0, from redres's FK and Jacobian (column i: the axis h_i and v_i = h_i ×
    (p_end − p_i), so p_end + h_i × v_i is on axis i), and the rotation of the end frame
    at q = 0 (EAIK's end frame is the identity there)."""
    z = np.zeros(7)
    F = arm.fk(z, wrist=True)
    J = arm.jacobian(z)  # at the TCP = W (no tool)
    p_end = F[:3, 3]
    H = J[:3].T.copy()
    pts = np.array([p_end + np.cross(H[i], J[3:, i]) for i in range(7)])
    P = np.vstack([pts[0], np.diff(pts, axis=0), p_end - pts[-1]])
    return H, P, F[:3, :3]


def tracik_solves(urdf, tip, Ts, n, block):
    """TRAC-IK (Speed, then Distance) on `urdf` from base_link to `tip`, the poses `Ts` (mm)
    in metres, seed q = 0: yields (solve type, joints or None per pose, µs per block,
    success % by its own eps of 1e-5 m)."""
    import pytracik

    quats = Rotation.from_matrix(Ts[:, :3, :3]).as_quat()  # x, y, z, w
    pos_m = Ts[:, :3, 3] / 1000.0
    seed = np.zeros(7)
    for label, st in [("Speed", pytracik.SolveType.Speed), ("Distance", pytracik.SolveType.Distance)]:
        solver = pytracik.TRAC_IK("base_link", tip, urdf, 0.005, 1e-5, st)
        assert pytracik.get_num_joints(solver) == 7

        def tracik(i, solver=solver):
            r = pytracik.ik(solver, seed, *pos_m[i], *quats[i])
            return r[1:] if r[0] >= 0 else None

        qs, us = timed_calls(tracik, n, block)
        own = sum(q is not None for q in qs)
        yield label, qs, us, 100.0 * own / n


def calibrated_arm(mm, rad, seed):
    """The paper's arm with per-joint calibration corrections (seeded, uniform within ±mm
    and ±rad per component) as a ``[robot.calibration]`` robot file loads it."""
    import tempfile

    g = np.random.default_rng(seed)
    c = g.uniform(-1, 1, (7, 6)) * np.array([mm] * 3 + [rad] * 3)
    names = ["dx", "dy", "dz", "droll", "dpitch", "dyaw"]
    text = "[robot]\ngeometry = [10.0, 20.0, 30.0, 20.0]\n\n[robot.calibration]\n"
    for i, row in enumerate(c):
        text += f"joint{i + 1} = {{ " + ", ".join(f"{k} = {float(v)!r}" for k, v in zip(names, row)) + " }\n"
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "robot.toml")
        with open(path, "w") as f:
            f.write(text)
        arm = redres.Arm.from_toml(path)
    assert arm.is_calibrated
    return arm


def calibrated(args):
    """redres against TRAC-IK on a calibrated arm: the same true chain (``Arm.urdf()`` of a
    calibrated robot writes it), the same poses (its FK of seeded random joints), success by
    the chain's FK."""

    n, B = args.n, args.block
    rows = []
    for mm, rad in [(0.2, 1e-3), (0.5, 3e-3)]:
        arm = calibrated_arm(mm, rad, args.seed)
        q_true = np.random.default_rng(args.seed).uniform(-np.pi, np.pi, (n, 7))
        Ts = arm.fk(q_true)
        rec = [arm.recover(q) for q in q_true]
        Tl = [np.ascontiguousarray(T) for T in Ts]
        pl = [float(r[1]) for r in rec]
        brs = [r[2] for r in rec]
        label = f"{mm} mm / {rad} rad"

        def record(name, qs, us, note=""):
            errs = [pose_error(arm, q, T) for q, T in zip(qs, Ts)]
            ok = sum(1 for dp, dr in errs if dp <= POS_TOL and dr <= ROT_TOL)
            finite = [dp for dp, _ in errs if np.isfinite(dp)]
            rows.append((label, name, float(np.median(us)), float(np.mean(us)), 100.0 * ok / n,
                         max(finite) if finite else np.inf, note))

        def ik(i):  # the pose's own phi and branch; a typed error is a failure
            try:
                return arm.ik(Tl[i], pl[i], brs[i])
            except redres.RedresError:
                return None

        qs, us = timed_calls(ik, n, 1)  # blocks of one call: the median is per pose
        fails = sum(q is None for q in qs)
        record("redres `ik` (exact IK on the chain, per call)", qs, us,
               f"own branch and phi of each pose; {fails} raised")
        # ik_batch per branch group (one call per branch present), timed whole.
        t0 = time.perf_counter_ns()
        Qb = np.full((n, 7), np.nan)
        for b in set(brs):
            idx = [i for i in range(n) if brs[i] == b]
            Q, ok = arm.ik_batch(Ts[idx], np.array(pl)[idx], b)
            Qb[idx] = Q
        dt = (time.perf_counter_ns() - t0) / 1e3 / n
        same = all(np.array_equal(a, b) for a, b in zip(qs, Qb) if a is not None)
        assert same, "ik_batch differs from ik"
        record("redres `ik_batch` (per pose)", list(Qb), np.array([dt]),
               "one call per branch, rows equal to `ik`; timed whole (a mean), 2 threads")
        urdf = arm.urdf()
        for st_label, qs_t, us_t, own in tracik_solves(urdf, "tool", Ts, n, B):
            record(f"TRAC-IK {st_label}", qs_t, us_t,
                   f"same URDF (true chain), seed q = 0; own success (eps 1e-5 m) {own:.1f} %")
    load = os.getloadavg()
    print(f"calibrated arm: {n} poses, seed {args.seed}; {os.cpu_count()} cores, load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end; redres {redres.__version__}")
    print()
    print("| corrections | solver | median µs per solve | mean µs per solve | success (1e-6 mm, 1e-6 rad, chain FK) | worst position error of returned solutions, mm | note |")
    print("|---|---|---:|---:|---:|---:|---|")
    for label, name, m, mean, succ, worst, note in rows:
        print(f"| {label} | {name} | {m:.3f} | {mean:.3f} | {succ:.1f} % | {worst:.1e} | {note} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--repeats", type=int, default=15, help="ik_batch repeats")
    ap.add_argument("--block", type=int, default=20, help="calls per timed block")
    ap.add_argument("--q4", type=float, default=0.7, help="EAIK's locked joint 4, rad")
    ap.add_argument("--urdf", default=None,
                    help="URDF file for TRAC-IK (e.g. from `redres urdf`); default Arm().urdf()")
    ap.add_argument("--calibrated", action="store_true",
                    help="only redres vs TRAC-IK on calibrated arms (the true chain's URDF)")
    args = ap.parse_args()
    if args.calibrated:
        return calibrated(args)

    from eaik.IK_HP import HPRobot
    from roboticstoolbox import DHRobot, RevoluteMDH

    arm = redres.Arm()
    n = args.n
    rng = np.random.default_rng(args.seed)
    q_true = rng.uniform(-np.pi, np.pi, (n, 7))
    Ts = arm.fk(q_true)
    rec = [arm.recover(q) for q in q_true]
    phis = np.array([r[1] for r in rec])
    rows = []
    B = args.block
    Tl = [np.ascontiguousarray(T) for T in Ts]
    pl = [float(p) for p in phis]

    def record(name, qs, us, note="", all8=False):
        if all8:  # every one of the 8 solutions of a pose must be FK-exact
            errs = [max((pose_error(arm, q, T) for q in Q), key=lambda e: e[0] + e[1])
                    for Q, T in zip(qs, targets[0])]
        else:
            errs = [pose_error(arm, q, T) for q, T in zip(qs, targets[0])]
        ok = sum(1 for dp, dr in errs if dp <= POS_TOL and dr <= ROT_TOL)
        finite = [dp for dp, _ in errs if np.isfinite(dp)]
        worst = max(finite) if finite else np.inf  # over the solutions it returned
        rows.append((name, float(np.median(us)), 100.0 * ok / len(errs), worst, note))

    targets = [Ts]
    ik, ik_all = arm.ik, arm.ik_all
    qs, us = best_of_two(None, n, B, (ik, list(zip(Tl, pl))))
    record("redres `ik` (per call)", qs, us)
    qs_ref = np.array(qs)
    o7 = np.empty(7)
    qs_o, us_o = best_of_two(lambda i: ik(Tl[i], pl[i], out=o7).copy(), n, B)
    assert np.array_equal(np.array(qs_o), qs_ref), "out= differs"
    # The copy (for the check) is not part of the call: time again without it.
    _, us_o = best_of_two(lambda i: ik(Tl[i], pl[i], out=o7), n, B)
    record("redres `ik(..., out=)` (per call)", qs_o, us_o, "into one preallocated (7,) array")

    times, (Qb, okb) = timed_batch(lambda: arm.ik_batch(Ts, phis), args.repeats, n)
    assert okb.all() and np.array_equal(Qb, qs_ref), "batch differs from single calls"
    record("redres `ik_batch` (per pose)", list(Qb), np.array([statistics.median(times)]),
           f"median of {args.repeats} calls of {n} poses, divided by {n}; min {min(times):.3f} µs")
    Qo = np.empty((n, 7))
    times, (Qb, okb) = timed_batch(lambda: arm.ik_batch(Ts, phis, out=Qo), args.repeats, n)
    assert okb.all() and np.array_equal(Qo, qs_ref), "batch out= differs"
    record("redres `ik_batch(..., out=)` (per pose)", list(Qo), np.array([statistics.median(times)]),
           f"into one preallocated ({n}, 7) array; min {min(times):.3f} µs")

    # EAIK and redres ik_all: poses whose joint 4 is the locked q4 of the EAIK model.
    qe_true = q_true.copy()
    qe_true[:, 3] = args.q4
    Te = arm.fk(qe_true)
    Tel = [np.ascontiguousarray(T) for T in Te]
    phie = [float(arm.recover(q)[1]) for q in qe_true]
    H, P, R0 = eaik_hp(arm)
    bot = HPRobot(H, P, fixed_axes=[(3, args.q4)])
    # EAIK's end frame at q = 0 is the identity: its pose is T·R0ᵀ (R0 = I for this arm).
    Tee = [np.ascontiguousarray(np.block([[T[:3, :3] @ R0.T, T[:3, 3:]], [T[3:]]])) for T in Te]
    targets[0] = Te
    ik_e = bot.IK
    sols, us_e = best_of_two(None, n, B, (ik_e, [(T,) for T in Tee]))
    Qe = [np.asarray(s.Q) for s in sols]
    nls = sum(int(np.any(s.is_LS)) for s in sols)
    # Untimed: each EAIK solution maps back to itself through redres recover -> ik (with
    # its own seed exactly, within 1e-9 rad mod 2π from the default seed).
    worst_back = worst_mod = 0.0
    for Q in Qe:
        for qe in Q:
            T2, phi2, br2 = arm.recover(qe)
            worst_back = max(worst_back, float(np.abs(arm.ik(T2, phi2, br2, seed=qe) - qe).max()))
            d = (arm.ik(T2, phi2, br2) - qe + np.pi) % (2 * np.pi) - np.pi
            worst_mod = max(worst_mod, float(np.abs(d).max()))
    assert worst_back <= 1e-9 and worst_mod <= 1e-9, (worst_back, worst_mod)
    round_trip = (f"EAIK round trip: {sum(len(Q) for Q in Qe)} solutions map back through "
                  f"recover -> ik (worst {worst_back:.1e} rad with own seed, {worst_mod:.1e} mod 2π)")
    record("EAIK `IK` (per call, 8 solutions)", Qe, us_e,
           f"joint 4 locked at {args.q4}; poses with an LS solution: {nls}", all8=True)
    Qa, us_a = best_of_two(None, n, B, (ik_all, list(zip(Tel, phie))))
    record("redres `ik_all` (per call, 8 branches)", Qa, us_a, "same poses as EAIK", all8=True)
    o87 = np.empty((8, 7))
    _, us_ao = best_of_two(lambda i: ik_all(Tel[i], phie[i], out=o87), n, B)
    assert np.array_equal(ik_all(Tel[0], phie[0], out=o87), Qa[0])
    record("redres `ik_all(..., out=)` (per call)", Qa, us_ao, "into one preallocated (8, 7) array",
           all8=True)
    Tee_arr = np.array(Tee)
    times, solb = timed_batch(lambda: bot.IK_batched(Tee_arr, num_worker_threads=2), args.repeats, n)
    assert all(np.array_equal(np.asarray(a.Q), b) for a, b in zip(solb, Qe)), "EAIK batch differs"
    record("EAIK `IK_batched` (per pose, 8 solutions)", Qe, np.array([statistics.median(times)]),
           f"2 worker threads; median of {args.repeats} calls of {n} poses; min {min(times):.3f} µs",
           all8=True)
    phie_a = np.array(phie)
    times, (Qbe, okbe) = timed_batch(lambda: arm.ik_batch(Te, phie_a), args.repeats, n)
    assert okbe.all()
    record("redres `ik_batch` on the EAIK poses (per pose, 1 branch)", list(Qbe),
           np.array([statistics.median(times)]), f"min {min(times):.3f} µs")
    targets[0] = Ts

    # The same joints on an arm with a tool, a base, offsets, directions and limits: the
    # cost of solving in the user's frames (poses are this arm's FK of the same joints).
    tooled = redres.Arm(tool=[5, -3, 15, 0.2, -0.1, 0.4], base=[100, 50, 20, 0.1, 0.2, 0.3],
                        joint_offsets=[0.1, -0.2, 0.3, 0, 0.5, -0.4, 0.2],
                        joint_directions=[1, -1, 1, 1, -1, 1, 1], limits=[(-4, 4)] * 7)
    Tt = tooled.fk(q_true)
    Ttl = [np.ascontiguousarray(T) for T in Tt]
    phit = [float(tooled.recover(q)[1]) for q in q_true]
    ik_t = tooled.ik
    best = best_of_two(None, n, B, (ik_t, list(zip(Ttl, phit))))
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
    for label, qs_t, us_t, own in tracik_solves(urdf, "tip", Ts, n, B):
        record(f"TRAC-IK {label}", qs_t, us_t, f"own success (eps 1e-5 m) {own:.1f} %")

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

        qs_r, us_r = timed_calls(rtb, n, B)
        own = sum(q is not None for q in qs_r)
        record(f"Robotics Toolbox `{label}`", qs_r, us_r, f"own success {100.0 * own / n:.1f} %")

    med = {name: m for name, m, *_ in rows}
    ref, ref_batch = med["redres `ik` (per call)"], med["redres `ik_batch` (per pose)"]
    ref_eaik = med["EAIK `IK` (per call, 8 solutions)"]
    load = os.getloadavg()
    print(f"{n} poses, seed {args.seed}; {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at the end; "
          f"redres {redres.__version__}")
    print(round_trip)
    print()
    print("| solver | median µs per solve | time / redres `ik` | time / redres `ik_batch` | time / EAIK `IK` | success (1e-6 mm, 1e-6 rad) | worst position error of returned solutions, mm | note |")
    print("|---|---:|---:|---:|---:|---:|---:|---|")
    for name, m, succ, worst, note in rows:
        print(f"| {name} | {m:.3f} | {m / ref:.4g} | {m / ref_batch:.4g} | {m / ref_eaik:.4g} | {succ:.1f} % | {worst:.1e} | {note} |")


if __name__ == "__main__":
    main()
