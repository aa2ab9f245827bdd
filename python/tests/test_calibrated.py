"""redres.Arm on a calibrated robot (issue 21): a Case-3 config with a ``[robot.calibration]``
table, the same robot as a ``[robot.chain]`` file and as ``urdf = ...``. FK, the Jacobian,
ω, ik, ik_all, ik_batch and recover are those of the true chain, checked here against an
independent FK of the exported URDF (numpy, read with xml.etree), and Case 3 planned from
Python is exact on the chain and byte-identical to ``redres plan``."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import redres
from conftest import REPO
from test_plan import cli_plan

# Calibration-sized corrections: up to 0.2 mm and 1 mrad per joint origin (a seeded draw).
MM, RAD = 0.2, 1e-3
NAMES = ["dx", "dy", "dz", "droll", "dpitch", "dyaw"]


def corrections(seed=2021):
    g = np.random.default_rng(seed)
    c = g.uniform(-1, 1, (7, 6))
    c[:, :3] *= MM
    c[:, 3:] *= RAD
    return c


def calibration_table(c):
    lines = ["", "[robot.calibration]"]
    for i, row in enumerate(c):
        items = ", ".join(f"{n} = {float(v)!r}" for n, v in zip(NAMES, row))
        lines.append(f"joint{i + 1} = {{ {items} }}")
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("calibrated")
    cfg = d / "case3_calibrated.toml"
    text = (REPO / "configs" / "case3.toml").read_text() + calibration_table(corrections())
    cfg.write_text(text)
    return d, cfg


@pytest.fixture(scope="module")
def cal(files):
    arm = redres.Arm.from_toml(files[1])
    assert arm.is_calibrated
    return arm


def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def axis_angle(a, t):
    a = np.asarray(a, float) / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k @ k


def urdf_fk(text):
    """FK of a serial URDF (mm) from its text: the joints from the root link to the leaf,
    revolute/continuous ones driven by q in file order."""
    root = ET.fromstring(text)
    joints = {j.find("parent").get("link"): j for j in root.findall("joint")}
    children = {j.find("child").get("link") for j in root.findall("joint")}
    link = next(l.get("name") for l in root.findall("link") if l.get("name") not in children)
    chain = []
    while link in joints:
        j = joints[link]
        o = j.find("origin")
        xyz = np.array([float(v) for v in o.get("xyz").split()]) * 1000.0
        rpy = [float(v) for v in o.get("rpy").split()]
        ax = j.find("axis")
        axis = None if j.get("type") == "fixed" else [float(v) for v in ax.get("xyz").split()]
        chain.append((xyz, rpy_matrix(*rpy), axis))
        link = j.find("child").get("link")
    assert sum(a is not None for _, _, a in chain) == 7

    def fk(q):
        T, k = np.eye(4), 0
        for xyz, r, axis in chain:
            step = np.eye(4)
            step[:3, :3], step[:3, 3] = r, xyz
            T = T @ step
            if axis is not None:
                m = np.eye(4)
                m[:3, :3] = axis_angle(axis, q[k])
                T, k = T @ m, k + 1
        return T

    return fk


def pos_err(a, b):
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3]))


def rot_err(a, b):
    e = a[:3, :3].T @ b[:3, :3]
    v = np.array([e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]]) / 2
    return float(np.arctan2(np.linalg.norm(v), (np.trace(e) - 1) / 2))


@pytest.fixture(scope="module")
def true_fk(cal):
    return urdf_fk(cal.urdf())


@pytest.fixture(scope="module")
def qs():
    return np.random.default_rng(77).uniform(-np.pi, np.pi, (60, 7))


def test_fk_jacobian_omega_are_the_true_chain(cal, true_fk, qs):
    nominal = cal.nominal()
    assert not nominal.is_calibrated and "chain=" in repr(cal)
    T = cal.fk(qs)
    dev = 0.0
    for q, t in zip(qs, T):
        ref = true_fk(q)
        assert pos_err(t, ref) <= 1e-9 and rot_err(t, ref) <= 1e-12
        dev = max(dev, pos_err(nominal.fk(q), ref))
    # The calibration matters: the nominal arm is off by far more than the tolerance.
    assert dev > 1e-2, dev
    # Jacobian: central differences of the independent FK (angular rows from dR Rᵀ).
    h = 1e-6
    for q in qs[:10]:
        J = cal.jacobian(q)
        num = np.zeros((6, 7))
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = h
            tp, tm = true_fk(q + dq), true_fk(q - dq)
            dr = (tp[:3, :3] - tm[:3, :3]) / (2 * h) @ true_fk(q)[:3, :3].T
            num[:3, j] = [dr[2, 1], dr[0, 2], dr[1, 0]]
            num[3:, j] = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
        assert np.abs(J - num).max() <= 1e-6 * max(1.0, np.abs(J).max())
        # ω on the true chain: √det(J Jᵀ) (at the TCP or W alike), not the nominal closed form.
        w = cal.manipulability(q)
        assert abs(w - np.sqrt(np.linalg.det(J @ J.T))) <= 1e-9 * w
    w_cal, w_nom = cal.manipulability(qs), nominal.manipulability(qs)
    assert np.abs(w_cal - w_nom).max() > 1e-6 * w_nom.max()


def test_recover_ik_round_trip_exact_on_the_chain(cal, true_fk, qs):
    nominal = cal.nominal()
    n, worst = 0, 0.0
    for q in qs:
        try:
            T, phi, br = cal.recover(q)
        except redres.RedresError:
            continue
        assert pos_err(T, true_fk(q)) <= 1e-9
        try:
            q2 = cal.ik(T, phi, br, seed=q)
        except redres.RedresError as e:
            # Never approximate: a failure is a typed error that says why.
            assert str(e)
            continue
        n += 1
        worst = max(worst, pos_err(true_fk(q2), T))
        assert rot_err(true_fk(q2), T) <= 1e-11
        # The same solution: joints back, and the same phi and branch.
        assert np.abs(q2 - q).max() <= 1e-7, (q, q2)
        T3, phi3, br3 = cal.recover(q2)
        assert br3 == br and abs(phi3 - phi) <= 1e-10
        # The nominal closed form at the same (T, phi, branch) is not on the chain: either
        # it has no solution there (phi outside the nominal arm's feasible set of this
        # pose, which the true chain may exceed) or its joints miss the pose on the chain.
        try:
            qn = nominal.ik(T, phi, br, seed=q)
        except redres.RedresError as e:
            assert "outside the feasible set" in str(e) or "unreachable" in str(e), str(e)
            continue
        assert pos_err(true_fk(qn), T) > 1e-6
    assert worst <= 1e-9, worst
    assert n >= 50, n


def test_ik_all_rows_exact_on_the_chain(cal, true_fk, qs):
    rows = 0
    for q in qs[:20]:
        T, phi, _ = cal.recover(q)
        try:
            Q = cal.ik_all(T, phi)
        except redres.RedresError as e:
            assert str(e)
            continue
        assert Q.shape == (8, 7)
        for b, row in zip(redres.Arm.branches(), Q):
            assert np.isfinite(row).all()  # continuous joints: no NaN rows
            assert pos_err(true_fk(row), T) <= 1e-9 and rot_err(true_fk(row), T) <= 1e-11
            _, phi_b, br_b = cal.recover(row)
            assert br_b == b and abs(phi_b - phi) <= 1e-10
            rows += 1
    assert rows >= 8 * 15, rows


def test_ik_batch_is_the_exact_ik_per_row(cal, true_fk, qs):
    Ts, phis, brs = [], [], []
    for q in qs:
        T, phi, br = cal.recover(q)
        Ts.append(T)
        phis.append(phi)
        brs.append(br)
    Ts, phis = np.array(Ts), np.array(phis)
    for br in [(1, 1, 1), (-1, 1, -1)]:
        Q, ok = cal.ik_batch(Ts, phis, br)
        assert ok.sum() >= 50
        for i in range(len(Ts)):
            if ok[i]:
                q1 = cal.ik(Ts[i], phis[i], br)
                assert np.array_equal(Q[i], q1)
                assert pos_err(true_fk(Q[i]), Ts[i]) <= 1e-9
                assert cal.recover(Q[i])[2] == br
            else:
                assert np.isnan(Q[i]).all()
                with pytest.raises(redres.RedresError):
                    cal.ik(Ts[i], phis[i], br)
    # Same joints for any thread count (rows are independent solves): xyzrpy input too.
    Q6, ok6 = cal.ik_batch(np.array([[30, 0, 10, 0.2, 0.3, 0.5]] * 4), 0.5)
    assert ok6.all() and (Q6 == Q6[0]).all()


def test_chain_and_urdf_robot_files_are_the_same_arm(cal, files, true_fk, qs):
    d, _ = files
    (d / "arm.urdf").write_text(cal.urdf())
    (d / "robot_urdf.toml").write_text('[robot]\nurdf = "arm.urdf"\n')
    from_urdf = redres.Arm.from_toml(d / "robot_urdf.toml")
    assert from_urdf.is_calibrated
    # And as a [robot.chain] table (import-urdf's form), written by hand from the URDF.
    root = ET.fromstring(cal.urdf())
    lines = ["[robot.chain]"]
    for j in root.findall("joint"):
        o, name = j.find("origin"), j.get("name")
        xyz = [float(v) * 1000.0 for v in o.get("xyz").split()]
        rpy = [float(v) for v in o.get("rpy").split()]
        if j.get("type") == "fixed":
            lines.append(f"tool = {{ xyz = {xyz!r}, rpy = {rpy!r} }}")
        else:
            axis = [float(v) for v in j.find("axis").get("xyz").split()]
            lines.append(f"{name} = {{ xyz = {xyz!r}, rpy = {rpy!r}, axis = {axis!r} }}")
    (d / "robot_chain.toml").write_text("[robot]\n\n" + "\n".join(lines) + "\n")
    from_chain = redres.Arm.from_toml(d / "robot_chain.toml")
    assert from_chain.is_calibrated
    solved = 0
    for q in qs[:30]:
        T, phi, br = cal.recover(q)
        for other in [from_urdf, from_chain]:
            assert pos_err(other.fk(q), true_fk(q)) <= 1e-9
            T2, phi2, br2 = other.recover(q)
            assert br2 == br and abs(phi2 - phi) <= 1e-10 and pos_err(T2, T) <= 1e-9
            try:
                q1 = cal.ik(T, phi, br, seed=q)
            except redres.RedresError as e:
                with pytest.raises(redres.RedresError):
                    other.ik(T, phi, br, seed=q)
                continue
            q2 = other.ik(T, phi, br, seed=q)
            assert pos_err(true_fk(q2), T) <= 1e-9 and np.abs(q2 - q1).max() <= 1e-8
            solved += 1
    assert solved >= 2 * 25, solved


def test_case3_planned_on_a_calibrated_robot(cal, files, true_fk, tmp_path):
    _, cfg = files
    plan = redres.plan(cfg)
    assert plan.arm.is_calibrated
    # Every sample exact on the true chain (the independent FK of the URDF).
    worst = max(pos_err(true_fk(q), T) for q, T in zip(plan.q, plan.poses))
    worst_r = max(rot_err(true_fk(q), T) for q, T in zip(plan.q, plan.poses))
    assert worst <= 1e-9 and worst_r <= 1e-11, (worst, worst_r)
    assert plan.pos_err.max() <= 1e-9
    # The same bytes as the CLI on the same config.
    cli_out = tmp_path / "cli"
    cli_plan(cfg, cli_out, figures=False)
    py_out = tmp_path / "py"
    plan.save(py_out, figures=False)
    for f in ["joint_trajectory.json", "summary.json", "trajectory.csv"]:
        assert (py_out / f).read_bytes() == (cli_out / f).read_bytes(), f


def urdf_axes(text):
    """The world origins and unit axes of the 7 revolute joints of a serial URDF at q (a
    function of q), from its text as ``urdf_fk``."""
    root = ET.fromstring(text)
    joints = {j.find("parent").get("link"): j for j in root.findall("joint")}
    children = {j.find("child").get("link") for j in root.findall("joint")}
    link = next(l.get("name") for l in root.findall("link") if l.get("name") not in children)
    chain = []
    while link in joints:
        j = joints[link]
        o = j.find("origin")
        xyz = np.array([float(v) for v in o.get("xyz").split()]) * 1000.0
        rpy = [float(v) for v in o.get("rpy").split()]
        axis = None if j.get("type") == "fixed" else [float(v) for v in j.find("axis").get("xyz").split()]
        chain.append((xyz, rpy_matrix(*rpy), axis))
        link = j.find("child").get("link")

    def axes(q):
        T, k, out = np.eye(4), 0, []
        for xyz, r, axis in chain:
            step = np.eye(4)
            step[:3, :3], step[:3, 3] = r, xyz
            T = T @ step
            if axis is not None:
                a = np.asarray(axis, float) / np.linalg.norm(axis)
                out.append((T[:3, 3].copy(), T[:3, :3] @ a))
                m = np.eye(4)
                m[:3, :3] = axis_angle(axis, q[k])
                T, k = T @ m, k + 1
        return out, T

    return axes


def foot(p, u, q, v):
    """The foot on line (p, u) of the common perpendicular with line (q, v)."""
    w, c = p - q, u @ v
    return p + u * ((c * (v @ w) - u @ w) / (1 - c * c))


def cross_plane(o, a, s, n):
    return o + a * (((s - o) @ n) / (a @ n))


def point_seg(p, a, b):
    ab = b - a
    t = float(np.clip((p - a) @ ab / (ab @ ab), 0, 1)) if ab @ ab > 0 else 0.0
    return float(np.linalg.norm(p - (a + t * ab)))


def test_clearance_is_measured_on_the_true_chain(cal, qs):
    """Arm.clearance on a calibrated arm: the link capsules around this file's own points of
    the true chain (S the foot on axis 1 of the common perpendicular of axes 1 and 2, A and E
    where axes 3 and 4 cross the plane through S normal to axis 2, W the foot on axis 7 of
    the common perpendicular of axes 6 and 7, the TCP, O the foot of the world origin on
    axis 1), not the nominal arm's."""
    axes = urdf_axes(cal.urdf())
    (z, _) = axes(np.zeros(7))
    s = foot(z[0][0], z[0][1], z[1][0], z[1][1])
    o = z[0][0] - z[0][1] * (z[0][0] @ z[0][1])
    nominal = cal.nominal()
    g = np.random.default_rng(5)
    moved = 0.0
    for q in qs[:30]:
        ax, T = axes(q)
        n = ax[1][1]
        a = cross_plane(*ax[2], s, n)
        e = cross_plane(*ax[3], s, n)
        w = foot(ax[6][0], ax[6][1], ax[5][0], ax[5][1])
        pts = [o, s, a, e, w, T[:3, 3]]
        c = pts[g.integers(1, 6)] + g.uniform(-8, 8, 3)
        ball = {"shape": "sphere", "center": [float(x) for x in c], "radius": 1.0}
        d, pair, (p1, p2) = cal.clearance(q, [ball], self_collision=False)
        own = min(point_seg(c, pts[i], pts[i + 1]) - 2.0 - 1.0 for i in range(5))
        assert abs(d - own) <= 1e-9, (d, own, pair)
        assert pair[1] == "obstacles[0]"
        moved = max(moved, abs(d - nominal.clearance(q, [ball], self_collision=False)[0]))
    # The calibration matters: the nominal arm's capsules give other distances.
    assert moved > 1e-3, moved


def test_case4_planned_on_a_calibrated_robot(tmp_path):
    """Case 4's obstacles on the calibrated arm: every sample exact on the true chain and
    at least min_clearance from the balls by this file's own points and distances, the
    same bytes as ``redres plan``."""
    text = (REPO / "configs" / "case4.toml").read_text()
    text = text.replace("samples = 1000 ", "samples = 120 ").replace("count = 1440 ", "count = 360 ")
    assert "samples = 120" in text and "count = 360" in text
    cfg = tmp_path / "case4_calibrated.toml"
    cfg.write_text(text + calibration_table(corrections()))
    plan = redres.plan(cfg)
    assert plan.arm.is_calibrated
    true_fk = urdf_fk(plan.arm.urdf())
    axes = urdf_axes(plan.arm.urdf())
    assert max(pos_err(true_fk(q), T) for q, T in zip(plan.q, plan.poses)) <= 1e-9
    (z, _) = axes(np.zeros(7))
    s = foot(z[0][0], z[0][1], z[1][0], z[1][1])
    o = z[0][0] - z[0][1] * (z[0][0] @ z[0][1])
    balls = [(np.array([24.82, 13.22, 29.12]), 1.0), (np.array([24.11, 1.59, 18.07]), 1.0)]
    worst = np.inf
    for q, d in zip(plan.q, plan.clearance):
        ax, T = axes(q)
        n = ax[1][1]
        pts = [o, s, cross_plane(*ax[2], s, n), cross_plane(*ax[3], s, n),
               foot(ax[6][0], ax[6][1], ax[5][0], ax[5][1]), T[:3, 3]]
        own = min(point_seg(c, pts[i], pts[i + 1]) - 2.0 - r for i in range(5) for c, r in balls)
        assert own >= 1.0 - 1e-9 and d <= own + 1e-9, (own, d)
        worst = min(worst, own)
    cli_out = tmp_path / "cli"
    cli_plan(cfg, cli_out, figures=False)
    py_out = tmp_path / "py"
    plan.save(py_out, figures=False)
    for f in ["joint_trajectory.json", "summary.json", "trajectory.csv"]:
        assert (py_out / f).read_bytes() == (cli_out / f).read_bytes(), f
