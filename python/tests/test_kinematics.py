"""FK, Jacobian and manipulability against the Robotics Toolbox for Python on 1000 random
joint vectors; batch calls against single calls."""

import numpy as np
import pytest

import redres
from conftest import rtb_robot


@pytest.fixture(scope="module")
def robot(arm):
    return rtb_robot(arm.geometry)


def test_fk_matches_robotics_toolbox(arm, robot, joints_1000):
    T = arm.fk(joints_1000)
    assert T.shape == (1000, 4, 4) and T.dtype == np.float64
    worst_pos = worst_rot = 0.0
    for q, t in zip(joints_1000, T):
        ref = robot.fkine(q).A
        worst_pos = max(worst_pos, np.linalg.norm(t[:3, 3] - ref[:3, 3]))
        worst_rot = max(worst_rot, np.abs(t[:3, :3] - ref[:3, :3]).max())
        assert np.array_equal(t[3], [0, 0, 0, 1])
    assert worst_pos <= 1e-9, worst_pos  # mm
    assert worst_rot <= 1e-12, worst_rot


def test_geometry_reaches_the_toolbox_model(robot):
    """Another geometry: the link lengths are really used (not the paper's constants)."""
    g = (12.0, 25.0, 31.0, 17.0)
    arm = redres.Arm(g)
    ref = rtb_robot(g)
    q = np.random.default_rng(5).uniform(-np.pi, np.pi, (50, 7))
    for x, t in zip(q, arm.fk(q)):
        assert np.abs(t - ref.fkine(x).A).max() <= 1e-9
    assert np.abs(arm.fk(q[0]) - robot.fkine(q[0]).A).max() > 1e-3


def test_jacobian_matches_robotics_toolbox(arm, robot, joints_1000):
    J = arm.jacobian(joints_1000)
    assert J.shape == (1000, 6, 7)
    # redres: rows (angular; linear), the toolbox: (linear; angular).
    ref = np.array([robot.jacob0(q) for q in joints_1000])
    ref = np.concatenate([ref[:, 3:], ref[:, :3]], axis=1)
    worst_lin = np.abs(J[:, 3:] - ref[:, 3:]).max()
    worst_ang = np.abs(J[:, :3] - ref[:, :3]).max()
    assert worst_lin <= 1e-9, worst_lin  # mm/rad
    assert worst_ang <= 1e-12, worst_ang


def test_manipulability_matches_robotics_toolbox(arm, robot, joints_1000):
    w = arm.manipulability(joints_1000)
    assert w.shape == (1000,)
    ref = np.array([robot.manipulability(q) for q in joints_1000])
    # Closed form (redres) vs sqrt(det(J J^T)) of the toolbox: round-off of the determinant.
    assert np.abs(w - ref).max() <= 1e-7 * max(1.0, ref.max()), np.abs(w - ref).max()
    assert isinstance(arm.manipulability(joints_1000[0]), float)
    assert arm.manipulability(joints_1000[0]) == w[0]


def test_batch_equals_single(arm, joints_1000):
    T = arm.fk(joints_1000)
    J = arm.jacobian(joints_1000)
    for i in range(0, 1000, 37):
        assert np.array_equal(arm.fk(joints_1000[i]), T[i])
        assert np.array_equal(arm.jacobian(joints_1000[i]), J[i])


def test_pose_from_xyzrpy_matches_fk_convention(arm):
    T = arm.pose([30.0, 0.0, 10.0, 0.2, 0.3, 0.5])
    cr, sr, cp, sp, cy, sy = np.cos(0.2), np.sin(0.2), np.cos(0.3), np.sin(0.3), np.cos(0.5), np.sin(0.5)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    assert np.abs(T[:3, :3] - rz @ ry @ rx).max() < 1e-15
    assert T[:3, 3].tolist() == [30.0, 0.0, 10.0]


def test_urdf_is_the_cli_export(arm):
    text = arm.urdf()
    assert text.startswith("<?xml") and '<link name="tip"' in text
    assert 'name="joint7"' in text


def test_limits_and_repr(arm):
    assert np.array_equal(arm.limits, np.tile([-np.inf, np.inf], (7, 1)))  # continuous
    lim = np.tile([-1.0, 1.0], (7, 1))
    a = redres.Arm([10, 20, 30, 20], limits=lim)
    assert np.array_equal(a.limits, lim)
    assert a != arm and redres.Arm() == arm
    assert "geometry=[10, 20, 30, 20]" in repr(arm)
