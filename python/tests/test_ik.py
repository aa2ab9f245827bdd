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


def test_fast_and_general_input_paths_agree_bit_for_bit(arm, joints_1000):
    """A C-contiguous float64 (4, 4) is read directly; Fortran order, a strided view,
    float32 widened, big-endian, a nested list all go the general way and must give the
    same bits (float32 is compared against its own widened float64)."""
    for q in joints_1000[:100]:
        T, phi, br = arm.recover(q)
        ref = arm.ik(T, phi, br)
        big = np.zeros((4, 8))
        big[:, ::2] = T
        for other in [np.asfortranarray(T), big[:, ::2], T.astype(">f8"), T.tolist(),
                      np.float64(phi)]:
            if isinstance(other, np.float64):
                assert np.array_equal(arm.ik(T, other, br), ref)
            else:
                assert np.array_equal(arm.ik(other, phi, br), ref)
                assert np.array_equal(arm.ik_all(other, phi), arm.ik_all(T, phi))
        T32 = T.astype(np.float32)
        try:
            want = arm.ik(T32.astype(np.float64), phi, br)
        except redres.RedresError as e:  # float32 may not be a rotation within 1e-9
            with pytest.raises(redres.RedresError, match=str(e).split(":")[0]):
                arm.ik(T32, phi, br)
        else:
            assert np.array_equal(arm.ik(T32, phi, br), want)
    Ts, phis = batch_inputs(arm, 200, 8)
    Q, ok = arm.ik_batch(Ts, phis)
    assert ok.all()
    for other in [np.asfortranarray(Ts), np.repeat(Ts, 2, axis=0)[::2], Ts.astype(">f8"),
                  Ts.tolist(), list(Ts)]:
        Q2, ok2 = arm.ik_batch(other, phis)
        assert np.array_equal(Q2, Q) and ok2.all()
    for phi_other in [phis.tolist(), np.repeat(phis, 2)[::2], phis.astype(">f8")]:
        assert np.array_equal(arm.ik_batch(Ts, phi_other)[0], Q)


def test_out_arrays_are_filled_and_returned(arm, joints_1000):
    o7, o87 = np.full(7, 5.0), np.full((8, 7), 5.0)
    for q in joints_1000[:50]:
        T, phi, br = arm.recover(q)
        r = arm.ik(T, phi, br, out=o7)
        assert r is o7 and np.array_equal(o7, arm.ik(T, phi, br))
        r = arm.ik_all(T, phi, out=o87)
        assert r is o87 and np.array_equal(o87, arm.ik_all(T, phi))
    Ts, phis = batch_inputs(arm, 300, 9)
    ref, ok_ref = arm.ik_batch(Ts, phis)
    Q = np.full((len(Ts), 7), 5.0)
    Q2, ok = arm.ik_batch(Ts, phis, out=Q)
    assert Q2 is Q and np.array_equal(Q, ref, equal_nan=True) and np.array_equal(ok, ok_ref)
    # A failing row is written NaN, not left as it was.
    bad = Ts.copy()
    bad[0, 0, 3] = 1e6
    Q2, ok = arm.ik_batch(bad, phis, out=Q)
    assert not ok[0] and np.isnan(Q[0]).all() and np.array_equal(Q[1:], ref[1:])
    # The arm with a tool, base, offsets, directions and limits: same results.
    a = redres.Arm(tool=[5, -3, 15, 0.2, -0.1, 0.4], base=[100, 50, 20, 0.1, 0.2, 0.3],
                   joint_offsets=[0.1, -0.2, 0.3, 0, 0.5, -0.4, 0.2],
                   joint_directions=[1, -1, 1, 1, -1, 1, 1], limits=[(-4, 4)] * 7)
    for q in joints_1000[:50]:
        T, phi, br = a.recover(q)
        assert np.array_equal(a.ik_all(T, phi, out=o87), a.ik_all(T, phi), equal_nan=True)
        assert np.array_equal(a.ik(T, phi, br, out=o7), a.ik(T, phi, br))


def test_a_wrong_out_is_refused_and_left_untouched(arm):
    T = arm.pose([30, 0, 10, 0.2, 0.3, 0.5])
    ro = np.full(7, 5.0)
    ro.flags.writeable = False
    cases = [
        (np.full(8, 5.0), redres.RedresError, r"out: expected shape \(7,\), got \(8,\)"),
        (np.full((1, 7), 5.0), redres.RedresError, r"out: expected shape \(7,\), got \(1, 7\)"),
        (np.full(7, 5.0, np.float32), TypeError, "out: expected a numpy float64 array of shape \\(7,\\), got an array of dtype float32"),
        (np.full(7, 5, np.int64), TypeError, "dtype int64"),
        ([5.0] * 7, TypeError, "got list"),
        (np.full(14, 5.0)[::2], redres.RedresError, "out: must be C-contiguous"),
        (ro, redres.RedresError, "out: the array is read-only"),
    ]
    for out, err, msg in cases:
        before = np.array(out, dtype=np.float64, copy=True)
        with pytest.raises(err, match=msg):
            arm.ik(T, 0.5, out=out)
        assert np.array_equal(np.asarray(out, dtype=np.float64), before)
    with pytest.raises(redres.RedresError, match=r"out: expected shape \(8, 7\), got \(7, 8\)"):
        arm.ik_all(T, 0.5, out=np.empty((7, 8)))
    with pytest.raises(redres.RedresError, match=r"out: expected shape \(8, 7\), got \(56,\)"):
        arm.ik_all(T, 0.5, out=np.empty(56))
    with pytest.raises(redres.RedresError, match=r"out: must be C-contiguous"):
        arm.ik_all(T, 0.5, out=np.empty((7, 8)).T)
    Ts = np.stack([T, T, T])
    for shape in [(2, 7), (3, 6), (4, 7), (21,)]:
        with pytest.raises(redres.RedresError, match=r"out: expected shape \(3, 7\)"):
            arm.ik_batch(Ts, 0.5, out=np.empty(shape))
    with pytest.raises(TypeError, match="out: expected a numpy float64 array of shape \\(3, 7\\)"):
        arm.ik_batch(Ts, 0.5, out=np.empty((3, 7), np.float32))
    # A failed solve leaves out as it was; the error is the one without out.
    o = np.full(7, 5.0)
    with pytest.raises(redres.RedresError, match="outside the feasible set"):
        arm.ik([30, 10, 10, 0.6, 0.4, 1.2], 3.0, out=o)
    assert (o == 5.0).all()
    # out=None is the default.
    assert np.array_equal(arm.ik(T, 0.5, out=None), arm.ik(T, 0.5))


def raised(f, *args, **kw):
    """(type, message) of the error f raises, or ("ok", result) when it returns."""
    try:
        return "ok", f(*args, **kw)
    except Exception as e:  # noqa: BLE001 - the type is what is compared
        return type(e), str(e)


def same_outcome(a, b):
    if a[0] == "ok" and b[0] == "ok":
        return np.array_equal(a[1], b[1], equal_nan=True)
    return a == b


def unaligned_copy(x):
    """x (float64) copied into a buffer at an odd byte offset: C-contiguous, not aligned."""
    buf = bytearray(x.nbytes + 1)
    u = np.frombuffer(buf, dtype=np.float64, count=x.size, offset=1).reshape(x.shape)
    u[...] = x
    assert (not u.flags.aligned or x.size == 0) and u.flags.c_contiguous
    return u


class Sub(np.ndarray):
    pass


def test_fast_path_raises_what_the_general_path_raises(arm):
    """Bad poses as exact C-contiguous float64 arrays (the fast path) and as lists (the
    general path) give the same error type and message: non-finite entries, a wrong bottom
    row, not a rotation, out of reach, W on the joint-1 axis, and wrong shapes."""
    T = arm.pose([30, 0, 10, 0.2, 0.3, 0.5])
    bad = []
    for (i, j), v in [((0, 0), np.nan), ((2, 3), np.inf), ((1, 2), -np.inf), ((3, 3), np.nan),
                      ((3, 0), 0.5), ((3, 3), 2.0), ((0, 0), 0.9), ((0, 3), 1e6)]:
        B = T.copy()
        B[i, j] = v
        bad.append(B)
    axis = np.eye(4)
    axis[2, 3] = 40.0  # W on the joint-1 axis
    flip = T.copy()
    flip[:3, 0] *= -1  # det -1
    bad += [axis, flip, np.zeros((3, 4)), np.zeros((4, 4, 1)), np.zeros(16), np.zeros((1, 4, 4)),
            np.zeros((2, 4, 4)), np.zeros((0, 4, 4)), np.float64(1.0) * np.ones(()), np.zeros(6) * np.nan]
    for B in bad:
        B = np.ascontiguousarray(B, dtype=np.float64)
        for call in [lambda x: arm.ik(x, 0.5), lambda x: arm.ik(x, 0.5, (1, -1, 1)),
                     lambda x: arm.ik_all(x, 0.5), lambda x: arm.ik(x, 0.5, out=np.empty(7)),
                     lambda x: arm.ik_all(x, 0.5, out=np.empty((8, 7)))]:
            # Byte-swapped: the same numbers, never the fast path; a list too (but an
            # empty list has lost its shape).
            fast, general = raised(call, B), raised(call, B.astype(">f8"))
            assert fast[0] != "ok" or B.shape in [(4, 4), (6,)], B
            assert same_outcome(fast, general), (B, fast, general)
            if B.size:
                assert same_outcome(fast, raised(call, B.tolist())), (B, fast)
        # The same numbers through every other layout take the general path: same outcome.
        for other in [np.asfortranarray(B), unaligned_copy(B), B.astype(">f8"), B.view(Sub)]:
            assert same_outcome(raised(arm.ik, other, 0.5), raised(arm.ik, B, 0.5)), (B, other)
    # Batches: a bad row is NaN with ok False on both paths; a bad shape the same error.
    Ts = np.stack([T] + [b for b in bad[:10]])
    fast, general = arm.ik_batch(Ts, 0.5), arm.ik_batch(Ts.tolist(), 0.5)
    assert np.array_equal(fast[0], general[0], equal_nan=True)
    assert fast[1].tolist() == general[1].tolist() == [True] + [False] * 10
    for B in [np.zeros((3, 4, 3)), np.zeros((4, 4)), np.zeros((3, 5)), np.zeros((2, 2, 4, 4)), np.zeros(6)]:
        assert same_outcome(raised(arm.ik_batch, B, 0.5), raised(arm.ik_batch, B.tolist(), 0.5)), B
    for phis in [np.zeros(3), np.zeros((11, 1)), "x", None]:
        assert same_outcome(raised(arm.ik_batch, Ts, phis), raised(arm.ik_batch, Ts.tolist(), phis))


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")  # np.asmatrix
def test_every_input_layout_gives_the_fast_paths_bits(arm, joints_1000):
    """Exact C-contiguous float64 input is read through its data pointer; read-only,
    unaligned, subclassed (np.matrix, an ndarray subclass), Fortran-ordered, byte-swapped
    and float32-widened copies of the same numbers must give the same bits."""
    for q in joints_1000[100:160]:
        T, phi, br = arm.recover(q)
        ref, ref_all = arm.ik(T, phi, br), arm.ik_all(T, phi)
        ro = T.copy()
        ro.flags.writeable = False
        for other in [ro, unaligned_copy(T), np.asmatrix(T), T.view(Sub), T.astype(">f8")]:
            assert np.array_equal(arm.ik(other, phi, br), ref)
            assert np.array_equal(arm.ik_all(other, phi), ref_all, equal_nan=True)
        # A fresh result is an exact, writeable, C-ordered float64 ndarray of its own.
        r = arm.ik(T, phi, br)
        assert type(r) is np.ndarray and r.dtype == np.float64 and r.shape == (7,)
        assert r.flags.c_contiguous and r.flags.writeable and r.flags.owndata
        assert r is not arm.ik(T, phi, br)
        r2 = arm.ik_all(T, phi)
        assert type(r2) is np.ndarray and r2.shape == (8, 7) and r2.flags.owndata
    Ts, phis = batch_inputs(arm, 300, 21)
    Q, ok = arm.ik_batch(Ts, phis)
    ro = Ts.copy()
    ro.flags.writeable = False
    for other in [ro, unaligned_copy(Ts), Ts.view(Sub)]:
        Q2, ok2 = arm.ik_batch(other, phis)
        assert np.array_equal(Q2, Q) and np.array_equal(ok2, ok)
    assert type(Q) is np.ndarray and Q.shape == (300, 7) and Q.flags.c_contiguous
    # xyzrpy rows (N, 6) through the fast path and as a list.
    X = np.array([[30, 0, 10, 0.2, 0.3, 0.5], [25, 5, 12, -0.1, 0.4, 1.0]])
    assert np.array_equal(arm.ik_batch(X, 0.5)[0], arm.ik_batch(X.tolist(), 0.5)[0])


def test_ik_batch_out_sharing_memory_with_ts_reads_ts_first(arm):
    """`out` may be a view of Ts's own buffer: every row is solved from Ts as it was
    before the call (Ts is copied then), not from rows already overwritten."""
    Ts, phis = batch_inputs(arm, 64, 22)
    ref, _ = arm.ik_batch(Ts, phis)
    n = len(Ts)
    buf = np.empty(n * 16)
    view = buf.reshape(n, 4, 4)
    view[...] = Ts
    out = buf[3 : 3 + n * 7].reshape(n, 7)  # overlaps rows 0 .. n*7/16 of view
    Q, ok = arm.ik_batch(view, phis, out=out)
    assert Q is out and ok.all()
    assert np.array_equal(out, ref)


def test_out_fast_check_still_refuses_what_it_must(arm):
    """The header check on `out` accepts only an exact, native float64, C-contiguous,
    aligned, writeable array of the shape; everything else goes through the full check,
    which names the problem (or accepts a subclass, as before)."""
    T = arm.pose([30, 0, 10, 0.2, 0.3, 0.5])
    ref = arm.ik(T, 0.5)
    with pytest.raises(TypeError, match="dtype >f8"):
        arm.ik(T, 0.5, out=np.empty(7, ">f8"))
    with pytest.raises(redres.RedresError, match="not aligned"):
        arm.ik(T, 0.5, out=unaligned_copy(np.zeros(7)))
    with pytest.raises(redres.RedresError, match=r"expected shape \(7,\), got \(\)"):
        arm.ik(T, 0.5, out=np.empty(()))
    sub = np.zeros(7).view(Sub)
    assert arm.ik(T, 0.5, out=sub) is sub and np.array_equal(sub, ref)
    o = np.zeros(7)
    assert arm.ik(T, 0.5, out=o) is o and np.array_equal(o, ref)
