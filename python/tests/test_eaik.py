"""EAIK (an independent analytic IK, C++ subproblem decomposition) on the same arm with
joint 4 locked: each of its solutions maps back to itself through redres ``recover`` ->
``ik``, and redres's FK of it is the pose EAIK solved for.

EAIK is installed by the test command (``.ci/python.sh``, ``pip install eaik==1.2.2``).
"""

import numpy as np
from eaik.IK_HP import HPRobot

import redres


def hp_of(arm):
    """EAIK's H (joint axes, (7, 3)) and P (offsets between points on them, (8, 3)) of
    the arm at q = 0, from redres's FK and Jacobian: column i of the Jacobian is the axis
    h_i and v_i = h_i × (p_end − p_i), so p_end + h_i × v_i is the foot of p_end on the
    axis; and the rotation of the end frame at q = 0 (EAIK's is the identity)."""
    z = np.zeros(7)
    F = arm.fk(z, wrist=True)
    J = arm.jacobian(z)  # at the TCP, which is W for an arm without a tool
    p_end = F[:3, 3]
    H = J[:3].T.copy()
    pts = np.array([p_end + np.cross(H[i], J[3:, i]) for i in range(7)])
    P = np.vstack([pts[0], np.diff(pts, axis=0), p_end - pts[-1]])
    return H, P, F[:3, :3]


def test_hp_model_has_the_same_fk():
    arm = redres.Arm()
    H, P, R0 = hp_of(arm)
    rng = np.random.default_rng(5)
    for q in rng.uniform(-np.pi, np.pi, (50, 7)):
        bot = HPRobot(H, P, fixed_axes=[(3, q[3])])
        T = arm.fk(q)
        E = np.asarray(bot.fwdKin(q))
        assert np.abs(E[:3, :3] @ R0 - T[:3, :3]).max() <= 1e-12
        assert np.abs(E[:3, 3] - T[:3, 3]).max() <= 1e-9


def test_each_eaik_solution_maps_back_through_recover_and_ik():
    arm = redres.Arm()
    H, P, R0 = hp_of(arm)
    rng = np.random.default_rng(24)
    worst_fk = worst_back = worst_mod = 0.0
    solutions = 0
    for q in rng.uniform(-np.pi, np.pi, (300, 7)):
        T = arm.fk(q)
        bot = HPRobot(H, P, fixed_axes=[(3, q[3])])
        Te = T.copy()
        Te[:3, :3] = T[:3, :3] @ R0.T
        sol = bot.IK(Te)
        Q = np.asarray(sol.Q)
        assert Q.shape == (8, 7) and not np.any(sol.is_LS)
        found = False
        for qe in Q:
            assert qe[3] == q[3]  # the locked joint
            worst_fk = max(worst_fk, np.abs(arm.fk(qe) - T).max())
            T2, phi, br = arm.recover(qe)
            # Exactly itself with its own seed, and itself mod 2π from the default seed.
            worst_back = max(worst_back, np.abs(arm.ik(T2, phi, br, seed=qe) - qe).max())
            d = (arm.ik(T2, phi, br) - qe + np.pi) % (2 * np.pi) - np.pi
            worst_mod = max(worst_mod, np.abs(d).max())
            found |= np.abs((qe - q + np.pi) % (2 * np.pi) - np.pi).max() <= 1e-9
            solutions += 1
        assert found, q  # the joints that made the pose are among EAIK's solutions
    assert solutions == 2400
    assert worst_fk <= 1e-9, worst_fk
    assert worst_back <= 1e-9, worst_back
    assert worst_mod <= 1e-9, worst_mod
