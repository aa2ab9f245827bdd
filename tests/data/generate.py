#!/usr/bin/env python3
"""Writes the test URDFs of tests/urdf_import.rs (run from this folder: python3 generate.py).

paper_odd_frames.urdf: the paper's arm (d1..d4 = 10, 20, 30, 20 mm) with link frames
unlike the D-H ones: link i = D-H frame i (at the model angles THETA0 when the URDF's
joints are at zero) rotated by BETA[i] about and shifted by SHIFT[i] along its joint axis,
links 4 and 7 also turned so that their axes are written as general vectors, joints 3 and
6 reversed (axis 0 0 -1), a fixed link inside the chain, a side branch (a sensor on link 2,
so the tip must be named), a base offset and a tool link.

broken_*.urdf: the plain paper arm (link i = D-H frame i) with one change each that breaks
the topology; the test checks the pair named in the error.
"""
import numpy as np

D = [0.010, 0.020, 0.030, 0.020]  # m
THETA0 = [0.3, -0.5, 0.7, 0.2, -0.4, 0.9, 0.25]
BETA = [0.0, 0.4, -1.1, 2.0, 0.6, -0.3, 1.3, 2.2]
SHIFT = [0.0, 0.004, -0.003, 0.002, 0.005, -0.001, 0.003, 0.002]
REVERSED = {3, 6}
BASE = ([0.1, -0.05, 0.2], [0.1, -0.2, 0.3])
TOOL = ([0.01, 0.0, 0.03], [0.0, np.pi / 2, 0.4])
LIMITS = {1: (-2 * np.pi, 2 * np.pi), 2: (-2.0, 2.0), 4: (-3.2, 3.2),
          5: (-np.radians(170), np.radians(170)), 7: (-6.0, 6.0)}  # 3, 6 continuous


def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def T(r=np.eye(3), p=(0, 0, 0)):
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = p
    return m


def rpy_matrix(rpy):
    return rz(rpy[2]) @ ry(rpy[1]) @ rx(rpy[0])


def rpy_of(r):
    yaw = np.arctan2(r[1, 0], r[0, 0])
    cy, sy = np.cos(yaw), np.sin(yaw)
    m00 = cy * r[0, 0] + sy * r[1, 0]
    m11 = -sy * r[0, 1] + cy * r[1, 1]
    m12 = -sy * r[0, 2] + cy * r[1, 2]
    return [np.arctan2(m11 * 0 - m12, m11), np.arctan2(-r[2, 0], m00), yaw]


def dh(i, theta):
    """Modified D-H row i (1-based): RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    alpha, a, d = [(0, 0, D[0]), (np.pi / 2, 0, 0), (0, D[1], 0), (0, D[2], 0),
                   (np.pi / 2, 0, D[3]), (np.pi / 2, 0, 0), (np.pi / 2, 0, 0)][i - 1]
    return T(rx(alpha)) @ T(p=(a, 0, 0)) @ T(rz(theta)) @ T(p=(0, 0, d))


def f(x):
    return repr(float(x))


def origin(m):
    r = rpy_of(m[:3, :3])
    assert np.allclose(rpy_matrix(r), m[:3, :3], atol=1e-15)
    p = m[:3, 3]
    return f'<origin xyz="{f(p[0])} {f(p[1])} {f(p[2])}" rpy="{f(r[0])} {f(r[1])} {f(r[2])}"/>'


def joint(name, kind, parent, child, m, axis=None, limit=None):
    s = f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n'
    s += f'    <child link="{child}"/>\n    {origin(m)}\n'
    if axis is not None:
        s += f'    <axis xyz="{f(axis[0])} {f(axis[1])} {f(axis[2])}"/>\n'
    if kind == "revolute":
        s += f'    <limit lower="{f(limit[0])}" upper="{f(limit[1])}" effort="1" velocity="1"/>\n'
    elif kind == "continuous":
        s += '    <limit effort="1" velocity="1"/>\n'
    return s + "  </joint>\n"


def odd_frames():
    base = T(rpy_matrix(BASE[1]), BASE[0])
    tool = T(rpy_matrix(TOOL[1]), TOOL[0])
    F = [base]
    for i in range(1, 8):
        F.append(F[-1] @ dh(i, THETA0[i - 1]))
    extra = {4: rx(0.7) @ ry(-0.4), 7: ry(1.1)}
    L = [np.eye(4)]
    for i in range(1, 8):
        L.append(F[i] @ T(rz(BETA[i])) @ T(p=(0, 0, SHIFT[i])) @ T(extra.get(i, np.eye(3))))
    links = ["base_link"] + [f"l{i}" for i in range(1, 8)]
    out = '<?xml version="1.0"?>\n<!-- written by tests/data/generate.py -->\n<robot name="paper_odd_frames">\n'
    for n in links + ["l5_cover", "sensor", "flange_tool"]:
        out += f'  <link name="{n}"/>\n'
    cover = L[5] @ T(rx(0.3), (0.001, 0.002, 0.0))
    for i in range(1, 8):
        parent = links[i - 1]
        prev = L[i - 1]
        if i == 6:
            parent, prev = "l5_cover", cover
        sign = -1.0 if i in REVERSED else 1.0
        axis = extra.get(i, np.eye(3)).T @ np.array([0, 0, sign])
        kind = "revolute" if i in LIMITS else "continuous"
        out += joint(f"j{i}", kind, parent, links[i], np.linalg.inv(prev) @ L[i], axis,
                     LIMITS.get(i))
        if i == 5:
            out += joint("cover_joint", "fixed", "l5", "l5_cover", np.linalg.inv(L[5]) @ cover)
    out += joint("sensor_joint", "fixed", "l2", "sensor", T(rz(0.5), (0.01, 0.0, 0.0)))
    out += joint("tool_joint", "fixed", "l7", "flange_tool", np.linalg.inv(L[7]) @ F[7] @ tool)
    return out + "</robot>\n"


def plain(change):
    """The plain paper arm, link i = D-H frame i, with one joint origin changed."""
    out = f'<?xml version="1.0"?>\n<!-- written by tests/data/generate.py: {change[2]} -->\n<robot name="broken">\n'
    for n in ["base_link"] + [f"link{i}" for i in range(1, 8)]:
        out += f'  <link name="{n}"/>\n'
    for i in range(1, 8):
        m = dh(i, 0.0)
        if i == change[0]:
            # change[1] acts in the joint's own frame; change[3], if given, in its parent's.
            m = (change[3] if len(change) > 3 else np.eye(4)) @ m @ change[1]
        out += joint(f"joint{i}", "continuous", "base_link" if i == 1 else f"link{i - 1}",
                     f"link{i}", m, [0, 0, 1])
    return out + "</robot>\n"


if __name__ == "__main__":
    open("paper_odd_frames.urdf", "w").write(odd_frames())
    broken = {
        "broken_axes_3_4.urdf": (4, T(rx(0.12)), "axis 4 tilted by 0.12 rad"),
        "broken_axes_1_2.urdf": (2, T(p=(0.005, 0, 0)), "axis 2 moved 5 mm off axis 1"),
        "broken_axes_2_4.urdf": (4, T(p=(0, 0, 0.003)), "axis 4 shifted 3 mm along itself with axis 5"),
        "broken_axes_5_7.urdf": (7, np.eye(4), "axis 7 meets axis 6 2 mm from W",
                                 T(p=(0, 0, 0.002))),
    }
    for name, change in broken.items():
        open(name, "w").write(plain(change))
