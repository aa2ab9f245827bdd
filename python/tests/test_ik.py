"""IK round trips, all 8 branches, the way back, and ik_batch against 10^4 single calls."""

import threading
import time

import numpy as np
import pytest

import redres


def angle_diff(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi).max()


def pose_errors(T, ref):
    """(position error mm, rotation angle rad) between two (4, 4) transforms."""
    dp = np.linalg.norm(T[:3, 3] - ref[:3, 3])
    D = T[:3, :3].T @ ref[:3, :3]
    s = 0.5 * np.linalg.norm([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    return dp, float(np.arctan2(s, (np.trace(D) - 1) / 2))  # accurate near 0


def test_round_trip_fk_recover_ik(arm, joints_1000):
    worst_q = worst_p = 0.0
    for q in joints_1000:
        T, phi, br = arm.recover(q)
        assert np.array_equal(T, arm.fk(q))
        q2 = arm.ik(T, phi, br)
        assert q2.shape == (7,)
        worst_q = max(worst_q, angle_diff(q2, q))
        worst_p = max(worst_p, pose_errors(arm.fk(q2), T)[0])
    assert worst_p <= 1e-9, worst_p
    assert worst_q <= 1e-6, worst_q


def test_ik_all_rows_are_the_branches(arm):
    T = arm.pose([30.0, 20.0, 10.0, 0.0, 0.6, 0.4])
    Q = arm.ik_all(T, 1.0)
    assert Q.shape == (8, 7)
    for q, br in zip(Q, arm.branches()):
        dp, dr = pose_errors(arm.fk(q), T)
        assert dp < 1e-9 and dr < 1e-9
        T2, phi, br2 = arm.recover(q)
        assert br2 == br and abs(phi - 1.0) < 1e-9
        assert np.array_equal(arm.ik(T, 1.0, br), q)
    assert len({tuple(np.round(q, 6)) for q in Q}) == 8
    assert redres.BRANCHES == arm.branches() and len(set(arm.branches())) == 8


def test_ik_default_branch_and_xyzrpy(arm):
    x = [30.0, 20.0, 10.0, 0.0, 0.6, 0.4]
    assert np.array_equal(arm.ik(x, 0.7), arm.ik(arm.pose(x), 0.7, (1, 1, 1)))
    assert np.array_equal(arm.ik(x, 0.7), arm.ik_all(x, 0.7)[0])


def test_feasible_phi_is_where_ik_works(arm):
    x = [30.0, 10.0, 10.0, 0.6, 0.4, 1.2]  # |SW| = sqrt(1000) mm: |phi| <= 2.6252
    (lo, hi), = arm.feasible_phi(x)
    assert lo == -hi and abs(hi - 2.6252) < 1e-4
    # |SW| = 30 mm: the whole circle.
    assert arm.feasible_phi([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]) == [(-np.pi, np.pi)]
    arm.ik(x, hi * 0.999)
    with pytest.raises(redres.RedresError, match="outside the feasible set"):
        arm.ik(x, hi + 1e-3)


def test_singular_phis_are_singular(arm):
    # X_e2 of the paper (Type II, |SW| = d2 + d3 - d4): singular at phi = 0 and pi.
    x = [30.0, 0.0, 10.0, 0.2, 0.3, 0.5]
    s = arm.singular_phis(x)
    assert s and all(set(d) == {"phi", "condition", "type", "branches"} for d in s)
    for d in s:
        for br in d["branches"]:
            try:
                q = arm.ik(x, d["phi"], br)
            except redres.RedresError:
                continue  # a singular phi on the boundary of the feasible set
            assert arm.manipulability(q) < 1e-6
    assert arm.singular_set(x)["singular_phis"] == s
    # W on the joint-1 axis: condition 3 for every phi.
    assert 3 in arm.singular_set([0.0, 0.0, 40.0, 0.0, 0.0, 0.0])["pose_conditions"]


def batch_inputs(arm, n, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (n, 7))
    Ts = arm.fk(q)
    phis = np.empty(n)
    for i, x in enumerate(q):
        phis[i] = arm.recover(x)[1]
    return Ts, phis


def test_ik_batch_equals_10k_single_calls(arm):
    n = 10_000
    Ts, phis = batch_inputs(arm, n, 7)
    # Rows that must fail: out of reach, phi infeasible, NaN, not a rotation.
    Ts[10, :3, 3] = [500.0, 0.0, 0.0]
    phis[20] = 3.1
    Ts[20, :3, 3] = [30.0, 10.0, 10.0]  # feasible |phi| <= 2.6252
    phis[30] = np.nan
    Ts[40, 0, 0] += 0.1
    for br in [(1, 1, 1), (-1, 1, -1)]:
        Q, ok = arm.ik_batch(Ts, phis, br)
        assert Q.shape == (n, 7) and ok.shape == (n,) and ok.dtype == np.bool_
        assert not ok[[10, 20, 30, 40]].any() and ok.sum() >= n - 4 - 10
        for i in range(n):
            if ok[i]:
                assert np.array_equal(Q[i], arm.ik(Ts[i], phis[i], br)), i
            else:
                assert np.isnan(Q[i]).all()
                with pytest.raises(redres.RedresError):
                    arm.ik(Ts[i], phis[i], br)


def test_ik_batch_default_branch_six_vectors_and_scalar_phi(arm):
    xs = np.array([[30.0, 20.0, 10.0, 0.0, 0.6, 0.4], [30.0, 10.0, 10.0, 0.6, 0.4, 1.2]])
    Q, ok = arm.ik_batch(xs, 0.5)
    assert ok.all()
    for phi in [np.float64(0.5), np.array(0.5), np.array([0.5, 0.5]), [0.5, 0.5]]:
        Q2, ok2 = arm.ik_batch(xs, phi)
        assert np.array_equal(Q2, Q) and ok2.all()
    for x, q in zip(xs, Q):
        assert np.array_equal(q, arm.ik(x, 0.5))
    Q0, ok0 = arm.ik_batch(np.zeros((0, 4, 4)), np.zeros(0))
    assert Q0.shape == (0, 7) and ok0.shape == (0,)


def test_ik_batch_releases_the_gil(arm):
    """Another Python thread runs while ik_batch computes: it could not if the GIL were held."""
    Ts, phis = batch_inputs(arm, 2000, 3)
    Ts = np.tile(Ts, (100, 1, 1))  # 2e5 poses
    phis = np.tile(phis, 100)
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.0005)

    th = threading.Thread(target=ticker)
    th.start()
    time.sleep(0.01)
    t0 = time.perf_counter()
    _, ok = arm.ik_batch(Ts, phis)
    t1 = time.perf_counter()
    stop.set()
    th.join()
    assert ok.all()
    inside = [t for t in ticks if t0 < t < t1]
    assert t1 - t0 > 0.02, "batch too short to observe"
    assert len(inside) >= 3, (len(inside), t1 - t0)
