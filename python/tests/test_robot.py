"""Tool, base, joint conventions and limits: FK and the TCP Jacobian against the Robotics
Toolbox with base and tool applied as plain 4x4 products in numpy, IK round trips on random
robots, limits, and every bad-input class of the new arguments."""

import numpy as np
import pytest

import redres
from conftest import rtb_robot
from redres import RedresError

TWO_PI = 2 * np.pi


def rpy_matrix(v):
    """(4, 4) of [x, y, z, roll, pitch, yaw]: R = Rz(yaw) Ry(pitch) Rx(roll), in numpy."""
    x, y, z, r, p, w = v
    cr, sr, cp, sp, cw, sw = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(w), np.sin(w)
    rz = np.array([[cw, -sw, 0], [sw, cw, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    T = np.eye(4)
    T[:3, :3] = rz @ ry @ rx
    T[:3, 3] = [x, y, z]
    return T


def random_robot(rng, limited=True):
    """A random robot as keyword arguments: base, tool (6-vectors or 4x4), offsets,
    directions, and (if limited) limits of 2*pi or more on some joints, None on others."""
    base = np.concatenate([rng.uniform(-200, 200, 3), rng.uniform(-np.pi, np.pi, 3)])
    tool = np.concatenate([rng.uniform(-30, 30, 3), rng.uniform(-np.pi, np.pi, 3)])
    kw = dict(
        geometry=rng.uniform(5, 40, 4),
        base=rpy_matrix(base) if rng.random() < 0.5 else base,
        tool=rpy_matrix(tool) if rng.random() < 0.5 else tool,
        joint_offsets=rng.uniform(-np.pi, np.pi, 7),
        joint_directions=rng.choice([-1, 1], 7),
    )
    if limited:
        # Each limit spans at least 2*pi, so every angle has a representative within it.
        lim = []
        for _ in range(7):
            if rng.random() < 0.3:
                lim.append(None)
            else:
                lo = rng.uniform(-2 * TWO_PI, -np.pi)
                lim.append((lo, lo + rng.uniform(TWO_PI, 2 * TWO_PI)))
        kw["limits"] = lim
    return kw


def as_matrix(x):
    x = np.asarray(x, float)
    return x if x.shape == (4, 4) else rpy_matrix(x)


@pytest.fixture(scope="module")
def robots():
    rng = np.random.default_rng(1012)
    return [random_robot(rng) for _ in range(20)]


def test_fk_matches_toolbox_with_base_and_tool(robots):
    """T_tcp = base @ T_0_7(direction*q + offset) @ tool, with the Toolbox's T_0_7:
    1000 joint vectors over 20 random robots, <= 1e-9 mm."""
    rng = np.random.default_rng(7)
    worst_pos = worst_rot = worst_w = 0.0
    for kw in robots:
        arm = redres.Arm(**kw)
        rtb = rtb_robot(tuple(kw["geometry"]))
        base, tool = as_matrix(kw["base"]), as_matrix(kw["tool"])
        Q = rng.uniform(-np.pi, np.pi, (50, 7))
        T = arm.fk(Q)
        W = arm.fk(Q, wrist=True)
        for q, t, w in zip(Q, T, W):
            wrist = base @ rtb.fkine(kw["joint_directions"] * q + kw["joint_offsets"]).A
            ref = wrist @ tool
            worst_pos = max(worst_pos, np.linalg.norm(t[:3, 3] - ref[:3, 3]))
            worst_rot = max(worst_rot, np.abs(t[:3, :3] - ref[:3, :3]).max())
            worst_w = max(worst_w, np.abs(w - wrist).max())
            assert np.array_equal(t[3], [0, 0, 0, 1])
    assert worst_pos <= 1e-9, worst_pos
    assert worst_rot <= 1e-12, worst_rot
    assert worst_w <= 1e-9, worst_w


def test_tcp_jacobian_matches_toolbox(robots):
    """The TCP Jacobian in the world from the Toolbox's jacob0 at W: rotated by the base,
    v_tcp = v_W + w x (p_tcp - p_W), columns times the joint directions; and against central
    differences of redres's own FK."""
    rng = np.random.default_rng(8)
    worst = 0.0
    for kw in robots[:10]:
        arm = redres.Arm(**kw)
        rtb = rtb_robot(tuple(kw["geometry"]))
        R = as_matrix(kw["base"])[:3, :3]
        for q in rng.uniform(-np.pi, np.pi, (20, 7)):
            jw = rtb.jacob0(kw["joint_directions"] * q + kw["joint_offsets"])  # (v; w), frame 0
            v, w = R @ jw[:3], R @ jw[3:]
            r = arm.fk(q)[:3, 3] - arm.fk(q, wrist=True)[:3, 3]
            v = v + np.cross(w.T, r).T
            ref = np.vstack([w, v]) * kw["joint_directions"]
            J = arm.jacobian(q)
            worst = max(worst, np.abs(J - ref).max())
            # Central differences of the TCP position: the linear rows.
            h = 1e-6
            fd = np.empty((3, 7))
            for j in range(7):
                e = np.zeros(7)
                e[j] = h
                fd[:, j] = (arm.fk(q + e)[:3, 3] - arm.fk(q - e)[:3, 3]) / (2 * h)
            assert np.abs(fd - J[3:]).max() <= 1e-5 * max(1.0, np.abs(J[3:]).max())
    assert worst <= 1e-9, worst


def test_manipulability_is_the_tcp_jacobian_determinant(robots):
    """omega at W equals sqrt(det(J_tcp J_tcp^T)) in the world: the factor has det 1."""
    rng = np.random.default_rng(9)
    for kw in robots[:10]:
        arm = redres.Arm(**kw)
        Q = rng.uniform(-np.pi, np.pi, (20, 7))
        w = arm.manipulability(Q)
        J = arm.jacobian(Q)
        ref = np.sqrt(np.abs(np.linalg.det(J @ J.transpose(0, 2, 1))))
        assert np.abs(w - ref).max() <= 1e-8 * max(1.0, ref.max())
        plain = redres.Arm(kw["geometry"])
        assert np.allclose(w, plain.manipulability(kw["joint_directions"] * Q + kw["joint_offsets"]),
                           rtol=1e-12, atol=1e-12)


def test_ik_round_trips_on_random_robots(robots):
    """recover(q) then ik(T, phi, branch, seed=q) gives q back, and ik without a seed gives
    joints within the limits with fk equal to T, on 20 random robots x 50 joint vectors."""
    rng = np.random.default_rng(10)
    worst_q = worst_t = 0.0
    solved = 0
    for kw in robots:
        arm = redres.Arm(**kw)
        lim = arm.limits
        for _ in range(50):
            q = np.array([rng.uniform(max(lo, -10), min(hi, 10)) for lo, hi in lim])
            T = arm.fk(q)
            T2, phi, br = arm.recover(q)
            assert np.abs(T2 - T).max() <= 1e-9
            back = arm.ik(T, phi, br, seed=q)
            worst_q = max(worst_q, np.abs(back - q).max())
            q0 = arm.ik(T, phi, br)
            assert np.all((q0 >= lim[:, 0]) & (q0 <= lim[:, 1]))
            worst_t = max(worst_t, np.abs(arm.fk(q0) - T).max())
            # The representative nearest 0 within the limits: q0 differs from q by 2*pi*k.
            k = (q0 - q) / TWO_PI
            assert np.abs(k - np.round(k)).max() <= 1e-9
            solved += 1
    assert solved == 1000
    assert worst_q <= 1e-9, worst_q
    assert worst_t <= 1e-9, worst_t


def test_ik_all_and_batch_on_a_robot(robots):
    kw = robots[0]
    arm = redres.Arm(**kw)
    rng = np.random.default_rng(11)
    Q = rng.uniform(-np.pi, np.pi, (500, 7))
    Ts = arm.fk(Q)
    phis = np.array([arm.recover(q)[1] for q in Q])
    Qb, ok = arm.ik_batch(Ts, phis, (1, -1, 1))
    assert ok.any()
    for i in range(500):
        if ok[i]:
            assert np.array_equal(Qb[i], arm.ik(Ts[i], phis[i], (1, -1, 1)))
        else:
            with pytest.raises(RedresError):
                arm.ik(Ts[i], phis[i], (1, -1, 1))
    A = arm.ik_all(Ts[0], phis[0])
    for row, br in zip(A, redres.Arm.branches()):
        assert np.array_equal(row, arm.ik(Ts[0], phis[0], br))
        assert np.abs(arm.fk(row) - Ts[0]).max() <= 1e-9


def test_feasible_and_singular_phi_are_the_wrist_poses():
    """feasible_phi / singular_phis of a TCP pose are the model's of base^-1 T tool^-1."""
    kw = random_robot(np.random.default_rng(12), limited=False)
    kw["joint_offsets"] = np.zeros(7)
    kw["joint_directions"] = np.ones(7)
    arm = redres.Arm(**kw)
    plain = redres.Arm(kw["geometry"])
    base, tool = as_matrix(kw["base"]), as_matrix(kw["tool"])
    for q in np.random.default_rng(13).uniform(-np.pi, np.pi, (20, 7)):
        T = arm.fk(q)
        W = np.linalg.inv(base) @ T @ np.linalg.inv(tool)
        assert np.abs(W - plain.fk(q)).max() <= 1e-9
        a, b = arm.feasible_phi(T), plain.feasible_phi(plain.fk(q))
        assert len(a) == len(b) and np.allclose(a, b, atol=1e-9)
        sa = [(d["phi"], d["condition"]) for d in arm.singular_phis(T)]
        sb = [(d["phi"], d["condition"]) for d in plain.singular_phis(plain.fk(q))]
        assert len(sa) == len(sb)
        assert all(abs(x[0] - y[0]) <= 1e-9 and x[1] == y[1] for x, y in zip(sa, sb))
        _, phi, _ = arm.recover(q)
        assert any(lo - 1e-12 <= phi <= hi + 1e-12 for lo, hi in a)


def test_limits_choose_the_representative_and_refuse():
    # Joint 1 limited to [3, 9] rad (beyond pi): IK returns the representative within it.
    arm = redres.Arm(limits=[(3.0, 9.0)] + [None] * 6)
    q = np.array([0.5, -0.4, 0.9, 0.2, -1.0, 0.8, 0.1])
    T, phi, br = arm.recover(q)
    got = arm.ik(T, phi, br)
    assert abs(got[0] - (0.5 + TWO_PI)) <= 1e-9 and np.abs(got[1:] - q[1:]).max() <= 1e-9
    assert np.array_equal(arm.limits[0], [3.0, 9.0]) and np.all(np.isinf(arm.limits[1:]))
    # Joint 1 limited to [1, 2]: q1 = 0.5 has no representative within it.
    tight = redres.Arm(limits=[(1.0, 2.0)] + [None] * 6)
    with pytest.raises(RedresError, match=r"joint 1: no 2π-representative of 0.5"):
        tight.ik(T, phi, br)
    Qb, ok = tight.ik_batch(T[None], [phi], br)
    assert not ok[0] and np.isnan(Qb[0]).all()
    A = tight.ik_all(T, phi)
    assert np.isnan(A[redres.Arm.branches().index(br)]).all()


def test_the_arguments_round_trip_and_defaults_are_the_paper_arm(robots):
    for kw in robots[:5]:
        arm = redres.Arm(**kw)
        again = redres.Arm(arm.geometry, tool=arm.tool, base=arm.base,
                           joint_offsets=arm.joint_offsets,
                           joint_directions=arm.joint_directions, limits=arm.limits)
        assert again == arm
        assert np.abs(arm.tool - as_matrix(kw["tool"])).max() <= 1e-15
        assert arm.joint_directions == list(kw["joint_directions"])
        assert "tool=..." in repr(arm) and "limits=..." in repr(arm)
    same = redres.Arm(tool=np.eye(4), base=[0, 0, 0, 0, 0, 0], joint_offsets=np.zeros(7),
                      joint_directions=[1] * 7, limits=None)
    assert same == redres.Arm() and repr(same) == "redres.Arm(geometry=[10, 20, 30, 20])"
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (100, 7))
    assert np.array_equal(same.fk(q), redres.Arm().fk(q))


def test_urdf_carries_tool_and_limits():
    arm = redres.Arm(tool=[0, 0, 15, 0, 0, 0], limits=[(-3.0, 3.0)] + [None] * 6)
    text = arm.urdf()
    assert '<link name="tool"' in text
    assert '<joint name="joint1" type="revolute">' in text
    assert '<joint name="joint2" type="continuous">' in text


@pytest.mark.parametrize(
    "kw,err,msg",
    [
        (dict(tool=np.eye(3)), RedresError, r"tool: expected shape \(4, 4\) or \(6,\)"),
        (dict(tool=[0, 0, np.nan, 0, 0, 0]), RedresError, "not finite"),
        (dict(base=np.diag([1.0, 1.0, -1.0, 1.0])), RedresError, "not a proper rotation"),
        (dict(base=np.eye(4) + np.eye(4, k=-3)), RedresError, "bottom row"),
        (dict(tool="abc"), TypeError, "tool: expected"),
        (dict(joint_offsets=np.zeros(6)), RedresError, "joint_offsets: expected 7 numbers"),
        (dict(joint_offsets=[0, 0, 0, np.inf, 0, 0, 0]), RedresError,
         r"joint_offsets\[3\] is not finite"),
        (dict(joint_directions=[1, 1, 0, 1, 1, 1, 1]), RedresError,
         r"joint_directions\[2\] = 0: a direction is 1 or -1"),
        (dict(joint_directions=[1, 1, 1, 1, 1, 1, 1.5]), RedresError, r"joint_directions\[6\]"),
        (dict(limits=[(1.0, -1.0)] + [None] * 6), RedresError, r"joint 1: \[1, -1\]"),
        (dict(limits=[None] * 6 + [(0.0, np.inf)]), RedresError, r"joint 7: \[0, inf\]"),
        (dict(limits=[None] * 6), RedresError, "limits: expected 7 entries"),
        (dict(limits=[None] * 6 + [(1.0,)]), RedresError, r"limits\[6\]: expected \[min, max\]"),
        (dict(limits=np.full((7, 2), np.nan)), RedresError, r"joint 1: \[NaN, NaN\]"),
        (dict(limits=[None] * 6 + ["x"]), TypeError, r"limits\[6\]"),
    ],
)
def test_bad_robot_arguments(kw, err, msg):
    with pytest.raises(err, match=msg):
        redres.Arm(**kw)


def test_seed_is_checked():
    arm = redres.Arm()
    T = arm.pose([30, 0, 10, 0.2, 0.3, 0.5])
    with pytest.raises(RedresError, match="seed: expected 7 numbers"):
        arm.ik(T, 0.5, seed=np.zeros(6))
    with pytest.raises(RedresError, match="seed"):
        arm.ik(T, 0.5, seed=[0, 0, 0, np.nan, 0, 0, 0])
    assert np.array_equal(arm.ik(T, 0.5, seed=None), arm.ik(T, 0.5))


def test_from_toml_reads_base_tool_and_joint_conventions(tmp_path):
    f = tmp_path / "robot.toml"
    f.write_text(
        "[robot]\n"
        "geometry = [10.0, 20.0, 30.0, 20.0]\n"
        "base = [500.0, 0.0, 200.0, 0.0, 0.0, 1.5707963267948966]\n"
        "tool = [0.0, 0.0, 15.0, 0.0, 0.0, 0.0]\n"
        "joint_offsets = [0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.0, 0.0]\n"
        "joint_directions = [1, -1, 1, 1, 1, 1, 1]\n"
    )
    from_file = redres.Arm.from_toml(f)
    direct = redres.Arm(
        base=[500, 0, 200, 0, 0, np.pi / 2],
        tool=[0, 0, 15, 0, 0, 0],
        joint_offsets=[0, np.pi / 2, 0, 0, 0, 0, 0],
        joint_directions=[1, -1, 1, 1, 1, 1, 1],
    )
    q = np.array([0.3, -0.4, 0.9, 0.2, -1.0, 0.8, 0.1])
    assert np.array_equal(from_file.fk(q), direct.fk(q))
    assert not np.allclose(from_file.fk(q), redres.Arm().fk(q))
