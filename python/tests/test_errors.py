"""Bad input from Python: every class is a RedresError (a ValueError) or a TypeError with a
message naming what is wrong -- never a panic or a crash. And inputs that are only unusual
(other dtypes, strides, read-only, lists) just work."""

import numpy as np
import pytest

import redres
from redres import RedresError

X = [30.0, 20.0, 10.0, 0.0, 0.6, 0.4]
Q0 = np.array([0.3, -0.4, 0.9, 0.2, -1.0, 0.8, 0.1])


def test_redres_error_is_a_value_error():
    assert issubclass(RedresError, ValueError)
    assert RedresError.__module__ == "redres"


# 1. Non-finite numbers, named by position.
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_numbers(arm, bad):
    q = Q0.copy()
    q[2] = bad
    with pytest.raises(RedresError, match=r"joints\[2\] is not finite"):
        arm.fk(q)
    with pytest.raises(RedresError, match=r"q\[1\]: joints\[2\] is not finite"):
        arm.jacobian(np.stack([Q0, q]))
    with pytest.raises(RedresError, match="not finite"):
        arm.manipulability(q)
    T = arm.fk(Q0)
    T[1, 3] = bad
    with pytest.raises(RedresError, match=r"T\[1, 3\] is not finite"):
        arm.ik(T, 0.0)
    x = list(X)
    x[4] = bad
    with pytest.raises(RedresError, match=r"pose\[4\] is not finite"):
        arm.feasible_phi(x)
    with pytest.raises(RedresError, match="phi is not finite"):
        arm.ik(X, bad)


# 2. Wrong shapes.
@pytest.mark.parametrize("shape", [(6,), (8,), (7, 1), (2, 3, 7), (0,), ()])
def test_wrong_joint_shapes(arm, shape):
    with pytest.raises(RedresError, match=r"q: expected shape \(7,\) or \(N, 7\)"):
        arm.fk(np.zeros(shape))


@pytest.mark.parametrize("shape", [(3, 3), (4, 3), (5,), (12,), (2, 2, 4, 4), ()])
def test_wrong_pose_shapes(arm, shape):
    with pytest.raises(RedresError, match=r"expected shape \(4, 4\) or \(6,\)"):
        arm.ik(np.zeros(shape), 0.0)


def test_batch_where_one_is_expected_and_back(arm):
    with pytest.raises(RedresError, match="use ik_batch"):
        arm.ik(np.stack([arm.pose(X)] * 2), 0.0)
    with pytest.raises(RedresError, match="use ik for one pose"):
        arm.ik_batch(arm.pose(X), [0.0])
    with pytest.raises(RedresError, match="expected one pose"):
        arm.feasible_phi(np.zeros((3, 6)))
    with pytest.raises(RedresError, match="recover takes one joint vector"):
        arm.recover(np.zeros((2, 7)))
    with pytest.raises(RedresError, match=r"phis: expected shape \(2,\)"):
        arm.ik_batch(np.stack([arm.pose(X)] * 2), [0.0, 1.0, 2.0])


# 3. Not numbers at all.
@pytest.mark.parametrize(
    "bad",
    ["abc", None, {"a": 1}, object(), [1, "x", 3, 4, 5, 6, 7], [[1, 2], [3]],
     np.zeros(7, dtype=complex), np.zeros(7, dtype=bool), np.array(["1"] * 7)],
)
def test_not_numbers(arm, bad):
    with pytest.raises(TypeError, match="q: expected"):
        arm.fk(bad)


@pytest.mark.parametrize("bad", ["0.5", None, [0.5], 1j, True])
def test_phi_not_a_number(arm, bad):
    with pytest.raises(TypeError, match="phi: expected a real number"):
        arm.ik(X, bad)


# 4. Not a rotation, or not a homogeneous transform.
def test_not_a_rotation(arm):
    T = arm.pose(X)
    S = T.copy()
    S[0, 1] += 1e-3
    with pytest.raises(RedresError, match="not a proper rotation"):
        arm.ik(S, 0.0)
    M = T.copy()
    M[:3, 0] *= -1  # a reflection: orthonormal, det -1
    with pytest.raises(RedresError, match="det"):
        arm.ik(M, 0.0)
    B = T.copy()
    B[3] = [0, 0, 1, 1]
    with pytest.raises(RedresError, match=r"bottom row must be \[0, 0, 0, 1\]"):
        arm.ik(B, 0.0)


# 5. Branches.
@pytest.mark.parametrize(
    "bad,exc,msg",
    [((1, 0, 1), RedresError, "each sign must be 1 or -1"),
     ((1, 1), RedresError, "expected 3 signs"),
     ((1, 1, 1, 1), RedresError, "expected 3 signs"),
     ((1.0, 1, 1), TypeError, "branch: expected three integers"),
     ("+++", TypeError, "branch: expected three integers"),
     (1, TypeError, "branch: expected three integers")],
)
def test_bad_branch(arm, bad, exc, msg):
    with pytest.raises(exc, match=msg):
        arm.ik(X, 0.0, bad)
    with pytest.raises(exc, match=msg):
        arm.ik_batch([X], [0.0], bad)


# 6. Poses without a solution.
def test_unreachable_and_on_axis(arm):
    with pytest.raises(RedresError, match="position unreachable"):
        arm.ik([500.0, 0, 0, 0, 0, 0], 0.0)
    with pytest.raises(RedresError, match="position unreachable"):
        arm.feasible_phi([500.0, 0, 0, 0, 0, 0])
    with pytest.raises(RedresError, match="joint-1 axis"):
        arm.ik([0.0, 0.0, 40.0, 0, 0, 0], 0.0)
    with pytest.raises(RedresError, match="joint-1 axis"):
        arm.recover([0.0, np.pi / 2, 0.0, np.pi / 2, 0.0, 0.0, 0.0])  # W straight above S
    with pytest.raises(RedresError, match="outside the feasible set"):
        arm.ik([30.0, 10.0, 10.0, 0.6, 0.4, 1.2], 3.0)
    with pytest.raises(RedresError, match="position unreachable"):
        arm.ik([1e300, 0, 0, 0, 0, 0], 0.0)


# 7. Geometry and limits.
@pytest.mark.parametrize(
    "g,msg",
    [([10, -1, 30, 20], "d2 = -1"), ([10, 20, np.nan, 20], "d3 = NaN"),
     ([0, 20, 30, 20], "d1 = 0"), ([10, 20, 30, 2e6], "d4 = 2000000"),
     ([10, 20, 30], "expected 4"), ([[10, 20], [30, 20]], "expected 4 numbers")],
)
def test_bad_geometry(g, msg):
    with pytest.raises(RedresError, match=msg):
        redres.Arm(g)


@pytest.mark.parametrize(
    "lim,msg",
    [(np.tile([1.0, -1.0], (7, 1)), r"joint 1: \[1, -1\] is not a finite interval"),
     (np.tile([-1.0, np.inf], (7, 1)), r"joint 1: \[-1, inf\]"),
     (np.zeros((6, 2)), r"shape \(7, 2\)"), (np.full((7, 2), np.nan), "not a finite interval")],
)
def test_bad_limits(lim, msg):
    with pytest.raises(RedresError, match=msg):
        redres.Arm(limits=lim)


def test_geometry_not_numbers():
    with pytest.raises(TypeError, match="geometry: expected"):
        redres.Arm("10,20,30,20")
    with pytest.raises(TypeError):
        redres.Arm(toll=np.eye(4))  # an unexpected keyword


# 8. Configs.
def test_bad_configs(tmp_path):
    with pytest.raises(RedresError, match="No such file"):
        redres.plan(tmp_path / "missing.toml")
    with pytest.raises(RedresError, match="No such file"):
        redres.Arm.from_toml(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\ngeometry = [10, 20, 30]\n")
    with pytest.raises(RedresError, match="bad.toml"):
        redres.Arm.from_toml(bad)
    bad.write_text("[robot]\ngeometri = [10, 20, 30, 20]\n")
    with pytest.raises(RedresError, match="unknown field `geometri`"):
        redres.Arm.from_toml(bad)
    bad.write_text("[robot]\ngeometry = [10, -20, 30, 20]\n")
    with pytest.raises(RedresError, match="robot.geometry: invalid geometry: d2 = -20"):
        redres.Arm.from_toml(bad)
    bad.write_text("[robot\n")
    with pytest.raises(RedresError, match=r"config .*bad.toml: line 1: "):
        redres.Arm.from_toml(bad)
    with pytest.raises(RedresError, match=r"config line \d+: trajectory.kind: "):
        redres.plan_toml("[trajectory]\nkind = 3\n")
    with pytest.raises(RedresError, match="config"):
        redres.plan_toml("not toml at all")
    with pytest.raises(TypeError):
        redres.plan_toml(42)


def test_robot_toml(tmp_path):
    f = tmp_path / "robot.toml"
    f.write_text("[robot]\ngeometry = [11, 21, 31, 19]\nlimits = [" + ", ".join(["[-3, 3]"] * 7) + "]\n")
    arm = redres.Arm.from_toml(str(f))
    assert arm.geometry == (11.0, 21.0, 31.0, 19.0)
    assert np.array_equal(arm.limits, np.tile([-3.0, 3.0], (7, 1)))
    assert redres.Arm.from_toml(f) == arm


# 9. Unusual but valid inputs just work, with the same result as float64 C arrays.
def test_dtypes_strides_and_sequences(arm):
    rng = np.random.default_rng(1)
    Q = rng.uniform(-3, 3, (20, 7))
    ref_T = arm.fk(Q)
    F = np.asfortranarray(Q)
    assert not F.flags.c_contiguous
    assert np.array_equal(arm.fk(F), ref_T)
    wide = np.zeros((20, 14))
    wide[:, ::2] = Q
    assert np.array_equal(arm.fk(wide[:, ::2]), ref_T)
    assert np.array_equal(arm.fk(Q[::-1])[::-1], ref_T)
    ro = Q.copy()
    ro.setflags(write=False)
    assert np.array_equal(arm.fk(ro), ref_T)
    assert np.array_equal(arm.fk(Q.astype(">f8")), ref_T)
    assert np.array_equal(arm.fk(Q.tolist()), ref_T)
    assert np.array_equal(arm.fk(tuple(Q[0])), ref_T[0])
    q32 = Q.astype(np.float32)
    assert np.array_equal(arm.fk(q32), arm.fk(q32.astype(np.float64)))
    qi = np.array([0, 1, -1, 2, 0, 1, 3], dtype=np.int32)
    assert np.array_equal(arm.fk(qi), arm.fk(qi.astype(float)))
    # Poses: transposed storage, integer xyz-rpy, np.float32 phi, numpy int branch.
    T = arm.fk(Q[0])
    Tt = np.ascontiguousarray(T.T).T
    phi = arm.recover(Q[0])[1]
    br = np.array(arm.recover(Q[0])[2], dtype=np.int8)
    assert np.array_equal(arm.ik(Tt, phi, br), arm.ik(T, phi, tuple(br.tolist())))
    assert np.array_equal(arm.ik([30, 20, 10, 0, 1, 0], np.float32(0.5)), arm.ik([30.0, 20, 10, 0, 1, 0], float(np.float32(0.5))))
    Ts = arm.fk(Q)
    phis = np.array([arm.recover(x)[1] for x in Q])
    Qa, oka = arm.ik_batch(Ts, phis)
    Ts_strided = np.zeros((40, 4, 4))
    Ts_strided[::2] = Ts
    Qb, okb = arm.ik_batch(Ts_strided[::2], phis.astype(np.float64)[:, None][:, 0])
    assert np.array_equal(Qa, Qb, equal_nan=True) and np.array_equal(oka, okb)
