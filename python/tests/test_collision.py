"""Arm(link_radii=...), Arm.clearance and plans with obstacles, checked against this file's
own geometry: a modified-D-H FK of the arm and segment–segment distances written here (not
parry, not the library's skeleton), and against the CLI on the equivalent TOML config."""

import json
import subprocess

import numpy as np
import pytest

import redres
from conftest import REPO

H = np.pi / 2
NAMES = ["O-S", "S-A", "A-E", "E-W", "W-TCP"]


def mdh(a, alpha, d, theta):
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array([[ct, -st, 0, a],
                     [st * ca, ct * ca, -sa, -sa * d],
                     [st * sa, ct * sa, ca, ca * d],
                     [0, 0, 0, 1.0]])


def points(q, geometry=(10, 20, 30, 20), tool_z=0.0):
    """O, S, A, E, W, TCP (identity base, tool a translation tool_z along z7), mm."""
    d1, d2, d3, d4 = geometry
    rows = [(0, 0, d1), (0, H, 0), (d2, 0, 0), (d3, 0, 0), (0, H, d4), (0, H, 0), (0, H, 0)]
    T, origins = np.eye(4), []
    for (a, al, d), th in zip(rows, q):
        T = T @ mdh(a, al, d, th)
        origins.append(T[:3, 3].copy())
    tcp = (T @ np.array([0, 0, tool_z, 1.0]))[:3]
    return [np.zeros(3), origins[1], origins[2], origins[3], origins[4], tcp]


def closest_on_segment(p, a, b):
    ab = b - a
    L = ab @ ab
    t = 0.0 if L == 0 else float(np.clip((p - a) @ ab / L, 0, 1))
    return a + t * ab


def seg_seg(p1, q1, p2, q2):
    """Distance between segments p1q1 and p2q2 (Ericson, Real-Time Collision Detection 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    eps = 1e-300
    if a <= eps and e <= eps:
        return np.linalg.norm(r)
    if a <= eps:
        s, t = 0.0, np.clip(f / e, 0, 1)
    else:
        c = d1 @ r
        if e <= eps:
            t, s = 0.0, np.clip(-c / a, 0, 1)
        else:
            b = d1 @ d2
            den = a * e - b * b
            s = np.clip((b * f - c * e) / den, 0, 1) if den > 0 else 0.0
            t = (b * s + f) / e
            if t < 0:
                t, s = 0.0, np.clip(-c / a, 0, 1)
            elif t > 1:
                t, s = 1.0, np.clip((b - c) / a, 0, 1)
    return np.linalg.norm((p1 + s * d1) - (p2 + t * d2))


SELF = [(i, j) for i in range(5) for j in range(i + 2, 5)]


def own_clearance(pts, radii, spheres=(), capsules=(), self_collision=True):
    """Every pair's signed distance, by name: links vs spheres (center, r), capsules
    (a, b, r), and non-adjacent links."""
    segs = [(pts[k], pts[k + 1]) for k in range(5)]
    out = {}
    for k, (a, b) in enumerate(segs):
        for i, (c, r) in enumerate(spheres):
            out[(NAMES[k], f"obstacles[{i}]")] = \
                np.linalg.norm(closest_on_segment(np.asarray(c, float), a, b) - c) - radii[k] - r
        for i, (ca, cb, r) in enumerate(capsules):
            out[(NAMES[k], f"obstacles[{len(spheres) + i}]")] = \
                seg_seg(a, b, np.asarray(ca, float), np.asarray(cb, float)) - radii[k] - r
    if self_collision:
        for i, j in SELF:
            out[(NAMES[i], NAMES[j])] = seg_seg(*segs[i], *segs[j]) - radii[i] - radii[j]
    return out


def test_clearance_equals_own_segment_distances():
    radii = [3.0, 2.5, 2.0, 1.5, 1.0]
    arm = redres.Arm(tool=[0, 0, 6, 0, 0, 0], link_radii=radii)
    assert arm.link_radii == tuple(radii)
    rng = np.random.default_rng(22)
    worst, pairs_seen, n, checked = 0.0, set(), 300, 0
    for _ in range(n):
        q = rng.uniform(-np.pi, np.pi, 7)
        c_s = rng.uniform(-40, 40, 3)
        c_a, c_b = rng.uniform(-40, 40, 3), rng.uniform(-40, 40, 3)
        obstacles = [{"shape": "sphere", "center": list(c_s), "radius": 4.0},
                     {"shape": "capsule", "a": list(c_a), "b": list(c_b), "radius": 2.0}]
        d, pair, (p, o) = arm.clearance(q, obstacles)
        own = own_clearance(points(q, tool_z=6.0), radii, [(c_s, 4.0)], [(c_a, c_b, 2.0)])
        best = min(own, key=own.get)
        worst = max(worst, abs(d - own[best]))
        assert pair == best, (pair, best, d, own)
        pairs_seen.add(pair)
        # Witness points, while the two cores (segments, centre) are apart: |p - o| = |d|,
        # p on the link's surface, o on the other shape's. (Crossing cores go to parry's
        # contact query, whose witness points are not checked here: seen coinciding.)
        assert p.shape == o.shape == (3,)
        pts = points(q, tool_z=6.0)
        k = NAMES.index(pair[0])
        if pair[1] in NAMES:
            j = NAMES.index(pair[1])
            other = (pts[j], pts[j + 1], radii[j])
        elif pair[1] == "obstacles[0]":
            other = (c_s, c_s, 4.0)
        else:
            other = (c_a, c_b, 2.0)
        if d > -(radii[k] + other[2]) + 1e-6:
            assert abs(np.linalg.norm(p - o) - abs(d)) <= 1e-9
            on = np.linalg.norm(p - closest_on_segment(p, pts[k], pts[k + 1]))
            assert abs(on - radii[k]) <= 1e-9, (on, pair)
            on = np.linalg.norm(o - closest_on_segment(o, other[0], other[1]))
            assert abs(on - other[2]) <= 1e-9, (on, pair)
            checked += 1
    assert worst <= 1e-9, worst
    assert checked >= n // 2, checked
    # Obstacle pairs and self-collision pairs were both exercised.
    assert any(b.startswith("obstacles") for _, b in pairs_seen)
    assert any(b in NAMES for _, b in pairs_seen)
    # Without self-collision and with an ignore list, the same comparison.
    q = rng.uniform(-np.pi, np.pi, 7)
    obs = [{"shape": "sphere", "center": [20.0, 5.0, 30.0], "radius": 4.0}]
    d, pair, _ = arm.clearance(q, obs, self_collision=False)
    own = own_clearance(points(q, tool_z=6.0), radii, [([20, 5, 30], 4.0)], self_collision=False)
    assert pair == min(own, key=own.get) and abs(d - min(own.values())) <= 1e-9
    ign = [["O-S", "A-E"], ["O-S", "E-W"], ["O-S", "W-TCP"]]
    d, pair, _ = arm.clearance(q, ignore_pairs=ign)
    own = own_clearance(points(q, tool_z=6.0), radii)
    for a, b in ign:
        del own[(a, b)]
    assert pair == min(own, key=own.get) and abs(d - min(own.values())) <= 1e-9


def test_default_radii_and_the_robot_dict():
    q = np.array([0.3, -0.5, 0.2, 1.1, -0.4, 0.7, 0.1])
    d, pair, _ = redres.Arm().clearance(q)
    own = own_clearance(points(q), [2.0] * 5)
    assert pair == min(own, key=own.get) and abs(d - min(own.values())) <= 1e-9


@pytest.mark.parametrize("kwargs, msg", [
    (dict(link_radii=[1, 2, 3]), "robot.link_radii: expected 5 numbers"),
    (dict(link_radii=[1, -2, 3, 4, 5]), "robot.link_radii[1]"),
    (dict(link_radii=[1, float("nan"), 3, 4, 5]), "robot.link_radii[1]"),
])
def test_bad_link_radii_raise_naming_the_key(kwargs, msg):
    with pytest.raises(redres.RedresError) as e:
        redres.Arm(**kwargs)
    assert msg in str(e.value), str(e.value)


@pytest.mark.parametrize("obstacles, kw, msg", [
    ([{"shape": "sphere", "center": [0, 0, 0], "radius": -1}], {}, "obstacles[0].radius"),
    ([{"shape": "sphere", "center": [0, 0], "radius": 1}], {}, "obstacles[0].center"),
    ([{"shape": "cone", "center": [0, 0, 0]}], {}, "obstacles[0].shape"),
    ([{"shape": "half_space", "point": [0, 0, 0], "normal": [0, 0, 0]}], {}, "obstacles[0].normal"),
    ([{"shape": "sphere", "center": [0, 0, 0], "radius": 1},
      {"shape": "box", "center": [0, 0, 0], "half_extents": [1, -1, 1]}], {},
     "obstacles[1].half_extents[1]"),
    ([{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "normal": [0, 0, 1]}], {},
     "obstacles[0].normal"),
    ({"shape": "sphere"}, {}, "obstacles: expected a list"),
    (None, {"ignore_pairs": [["O-S", "S-A"]]}, "collision.ignore_pairs[0]"),
    (None, {"ignore_pairs": [["O-S", "elbow"]]}, "collision.ignore_pairs[0]"),
])
def test_bad_obstacles_raise_naming_the_key(obstacles, kw, msg):
    with pytest.raises(redres.RedresError) as e:
        redres.Arm().clearance(np.zeros(7), obstacles, **kw)
    assert msg in str(e.value), str(e.value)


def test_nothing_to_check_and_bad_q_raise():
    with pytest.raises(redres.RedresError, match="nothing to check"):
        redres.Arm().clearance(np.zeros(7), [], self_collision=False)
    with pytest.raises(redres.RedresError, match="q"):
        redres.Arm().clearance(np.zeros(6), [])
    with pytest.raises(redres.RedresError, match="q"):
        redres.Arm().clearance(np.zeros((2, 7)), [])


WPS = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]
SMALL = dict(kind="linear", waypoints=WPS, samples=41, count=360, figures=False)


def test_plan_around_an_obstacle_at_the_free_plans_elbow(tmp_path):
    free = redres.plan(**SMALL)
    with pytest.raises(redres.RedresError, match="no collision check"):
        free.clearance
    with pytest.raises(redres.RedresError, match="no collision check"):
        free.closest_pair
    mid = len(free) // 2
    elbow = points(free.q[mid])[3]
    center = [round(float(x), 6) for x in elbow]
    obstacle = {"shape": "sphere", "center": center, "radius": 3.0}
    # The obstacle-free plan goes through it.
    d, pair, _ = free.arm.clearance(free.q[mid], [obstacle])
    assert d < 0 and pair[1] == "obstacles[0]"
    min_c = 0.5
    radii = [2.0, 2.0, 2.0, 1.5, 1.0]
    arm = redres.Arm(link_radii=radii)
    p = redres.plan(arm, obstacles=[obstacle], constraints={"min_clearance": min_c}, **SMALL)
    assert p.arm.link_radii == tuple(radii)
    own = [min(own_clearance(points(q), radii, [(center, 3.0)]).values()) for q in p.q]
    assert min(own) >= min_c - 1e-9, min(own)
    assert np.max(np.abs(p.clearance - np.array(own))) <= 1e-9
    assert len(p.closest_pair) == len(p)
    assert not np.allclose(p.phi, free.phi)  # it had to move
    assert p.pos_err.max() <= 1e-9
    # The robot dict with link_radii: the same plan.
    b = redres.plan({"link_radii": radii}, obstacles=[obstacle],
                    constraints={"min_clearance": min_c}, **SMALL)
    assert np.array_equal(b.phi, p.phi)
    # Radii given twice: an error naming the key.
    with pytest.raises(redres.RedresError, match="robot.link_radii"):
        redres.plan(arm, link_radii=radii, obstacles=[obstacle], **SMALL)
    # The CLI on the equivalent TOML: the same bytes.
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        f'[robot]\nlink_radii = {radii}\n\n'
        f'[trajectory]\nkind = "linear"\nwaypoints = {WPS}\nsamples = 41\n\n'
        f'[candidates]\ncount = 360\n\n[constraints]\nmin_clearance = {min_c}\n\n'
        f'[output]\nfigures = false\n\n'
        f'[[obstacles]]\nshape = "sphere"\ncenter = {center}\nradius = 3.0\n')
    cli = tmp_path / "cli"
    subprocess.run(["cargo", "run", "--release", "--quiet", "--bin", "redres", "--",
                    "plan", str(cfg), "--out", str(cli), "--no-figures"],
                   cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    py = tmp_path / "py"
    p.save(py, figures=False)
    for f in ["trajectory.csv", "summary.json"]:
        assert (py / f).read_bytes() == (cli / f).read_bytes(), f
    s = json.loads((cli / "summary.json").read_text())
    assert s["clearance"]["min"] == min(p.clearance) >= min_c
    assert s["clearance"]["link_radii"] == radii


def test_from_toml_and_configs_carry_the_robots_link_radii(tmp_path):
    """``Arm.from_toml`` and ``Config.arm`` read ``[robot] link_radii`` (and a URDF's
    ``<collision>`` radii) with or without obstacles; they used to fall back to the default."""
    radii = [3.0, 2.5, 2.0, 1.5, 1.0]
    (tmp_path / "robot.toml").write_text(f"[robot]\nlink_radii = {radii}\n")
    assert redres.Arm.from_toml(tmp_path / "robot.toml").link_radii == tuple(radii)
    # A whole plan config without obstacles: the radii are the robot's all the same.
    case3 = (REPO / "configs" / "case3.toml").read_text()
    assert "link_radii" not in case3
    cfg = tmp_path / "plan.toml"
    cfg.write_text(case3.replace("[robot]\n", f"[robot]\nlink_radii = {radii}\n", 1))
    assert redres.Arm.from_toml(cfg).link_radii == tuple(radii)
    path = dict(kind="linear", waypoints=[[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]],
                samples=21, count=360)
    assert redres.Config({"link_radii": radii}, **path).arm.link_radii == tuple(radii)
    # A URDF robot: the radii of its <collision> geometry (the export's cylinders are
    # max(d)/15 = 4 mm here), the same with and without obstacles, and not the default.
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(redres.Arm((20, 40, 60, 40)).urdf())
    (tmp_path / "urdf.toml").write_text('[robot]\nurdf = "arm.urdf"\n')
    from_urdf = redres.Arm.from_toml(tmp_path / "urdf.toml").link_radii
    assert all(r >= 4.0 - 1e-9 for r in from_urdf), from_urdf
    ball = [{"shape": "sphere", "center": [500, 500, 500], "radius": 1}]
    assert redres.Config({"urdf": str(urdf)}, **path).arm.link_radii == from_urdf
    assert redres.Config({"urdf": str(urdf)}, obstacles=ball, **path).arm.link_radii == from_urdf
    # Bad radii in a robot file raise naming the file and the key.
    (tmp_path / "bad.toml").write_text("[robot]\nlink_radii = [1, -2, 3, 4, 5]\n")
    with pytest.raises(redres.RedresError) as e:
        redres.Arm.from_toml(tmp_path / "bad.toml")
    assert "bad.toml" in str(e.value) and "robot.link_radii[1]" in str(e.value), str(e.value)
