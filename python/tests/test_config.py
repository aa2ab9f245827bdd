"""redres.Config / redres.plan from Python values (numpy poses, dicts, keys by name) against
the TOML route with the same numbers (a CSV file, TOML waypoints): the same arrays and the
same saved files, to the bit; the same errors; and redres.OnlineResolver against
plan(method="online")."""

import json
import subprocess

import numpy as np
import pytest

import redres
from conftest import REPO

N = 41
SMALL = "[candidates]\ncount = 360\n\n[output]\nfigures = false\n"


def poses6(n=N):
    """A path in reach: (n, 6) [x, y, z, roll, pitch, yaw]."""
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack([30 + 0 * s, 20 - 10 * s, 10 + 2 * s, 0.6 * s, 0.6 - 0.2 * s,
                            0.4 + 0.8 * s])


def times(n=N):
    return np.linspace(0.0, 8.0, n) ** 1.1  # uneven


def csv_text(t, rows, header):
    lines = [header] + [",".join(repr(float(v)) for v in [ti, *row]) for ti, row in zip(t, rows)]
    return "\n".join(lines) + "\n"


def saved(plan, d):
    plan.save(d)
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


def assert_same_plan(a, b):
    for k in ["t", "phi", "q", "dq", "ddq", "manipulability", "pos_err", "rot_err"]:
        assert np.array_equal(getattr(a, k), getattr(b, k)), k


def test_numpy_rpy_path_equals_the_csv_route(tmp_path):
    t, p = times(), poses6()
    (tmp_path / "path.csv").write_text(csv_text(t, p, "t,x,y,z,roll,pitch,yaw"))
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[trajectory]\nkind = "csv"\nfile = "path.csv"\n\n{SMALL}')
    a = redres.plan(cfg)
    b = redres.plan(None, p, times=t, count=360, figures=False)
    assert_same_plan(a, b)
    fa, fb = saved(a, tmp_path / "a"), saved(b, tmp_path / "b")
    assert sorted(fa) == sorted(fb) == ["joint_trajectory.json", "summary.json", "trajectory.csv"]
    assert fa["trajectory.csv"] == fb["trajectory.csv"]
    assert fa["joint_trajectory.json"] == fb["joint_trajectory.json"]
    # summary.json names the CSV file on the file route; poses from code have none.
    file = json.dumps(str(tmp_path / "path.csv"))
    assert fa["summary.json"].replace(f'"file": {file}'.encode(), b'"file": null') \
        == fb["summary.json"]


def test_numpy_matrix_path_with_an_arm_equals_the_csv_route(tmp_path):
    robot = ('[robot]\ntool = [0.0, 0.0, 4.0, 0.0, 0.0, 0.0]\nbase = [1.0, -2.0, 0.5, 0.0, 0.0, 0.1]\n'
             'limits = [[-3.5, 3.5], "continuous", [-3.0, 3.0], "continuous", "continuous", '
             '"continuous", "continuous"]\n\n')
    (tmp_path / "robot.toml").write_text(robot)
    arm = redres.Arm.from_toml(tmp_path / "robot.toml")
    t = times()
    T = np.array([arm.pose(p) for p in poses6()]) + 0.0  # (N, 4, 4)
    rows = [[*m[:3, :3].ravel(), *m[:3, 3]] for m in T]
    header = "t,r11,r12,r13,r21,r22,r23,r31,r32,r33,x,y,z"
    (tmp_path / "path.csv").write_text(csv_text(t, rows, header))
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'{robot}[trajectory]\nkind = "csv"\nfile = "path.csv"\nsamples = 57\n\n{SMALL}')
    a = redres.plan(cfg)
    b = redres.plan(arm, T, times=t, samples=57, candidates={"count": 360}, output={"figures": False})
    # The [robot] keys as a dict: the same robot, through the same validation.
    c = redres.Config({"tool": [0, 0, 4, 0, 0, 0], "base": [1, -2, 0.5, 0, 0, 0.1],
                       "limits": [[-3.5, 3.5], "continuous", [-3, 3]] + ["continuous"] * 4},
                      T, times=t, samples=57, count=360, figures=False).plan()
    assert len(a) == 57
    assert_same_plan(a, b)
    assert_same_plan(a, c)
    fa, fb = saved(a, tmp_path / "a"), saved(b, tmp_path / "b")
    assert fa["trajectory.csv"] == fb["trajectory.csv"]
    assert fa["joint_trajectory.json"] == fb["joint_trajectory.json"]


@pytest.mark.parametrize("shape", ["rpy", "matrix"])
def test_numpy_waypoints_equal_toml_waypoints(tmp_path, shape):
    arm = redres.Arm()
    p = poses6(4)
    knots = [0.0, 2.5, 6.0, 10.0]
    if shape == "rpy":
        wps, path = [list(map(float, r)) for r in p], p
    else:
        T = np.array([arm.pose(r) for r in p])
        wps = [[*m[:3, :3].ravel(), *m[:3, 3]] for m in T]
        path = T
    toml_wps = ",\n  ".join("[" + ", ".join(repr(float(v)) for v in w) + "]" for w in wps)
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[trajectory]\nkind = "cubic_spline"\nwaypoints = [\n  {toml_wps}\n]\n'
                   f'times = {knots}\nsamples = 101\n\n{SMALL}')
    a = redres.plan(cfg)
    b = redres.plan(arm, path, kind="cubic_spline", times=knots, samples=101, count=360,
                    figures=False)
    assert_same_plan(a, b)
    assert saved(a, tmp_path / "a") == saved(b, tmp_path / "b")  # every file, summary too


def test_plan_dq_ddq_are_the_csv_columns():
    p = redres.plan(path=poses6(), times=times(), count=360)
    rows = np.array([[float(x) for x in line.split(",")] for line in p.csv().splitlines()[1:]])
    assert p.dq.shape == p.ddq.shape == (N, 7)
    assert np.array_equal(p.dq, rows[:, 13:20])
    assert np.array_equal(p.ddq, rows[:, 20:27])
    assert np.array_equal(p.q, rows[:, 2:9])
    assert p.poses.shape == (N, 4, 4)


def test_the_minimal_config_defaults_match_the_toml_defaults(tmp_path):
    wps = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]
    a = redres.plan_toml(f'[trajectory]\nkind = "linear"\nwaypoints = {wps}\n\n[candidates]\ncount = 360\n')
    b = redres.plan(kind="linear", waypoints=wps, count=360)
    assert len(b) == 1001
    assert_same_plan(a, b)
    assert a.summary == b.summary


def toml_error(text):
    with pytest.raises(redres.RedresError) as e:
        redres.plan_toml(text)
    return str(e.value)


def py_error(**kw):
    with pytest.raises(redres.RedresError) as e:
        redres.Config(**kw)
    return str(e.value)


WPS = "waypoints = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]"


@pytest.mark.parametrize("toml_tail, kw, key", [
    ("[candidates]\ncount = 0\n", {"count": 0}, "candidates.count = 0"),
    ("[candidates]\ncount = 0\n", {"candidates": {"count": 0}}, "candidates.count = 0"),
    ("[weights]\ntravel = -1.0\n", {"travel": -1.0}, "weights.travel = -1"),
    ("[weights]\ntrvel = 1.0\n", {"weights": {"trvel": 1.0}}, "weights.trvel: unknown field `trvel`"),
    ("[resolver]\nmethod = \"fast\"\n", {"method": "fast"}, "resolver.method: unknown variant `fast`"),
    ("[online]\nhorizon = 1\n", {"horizon": 1}, "online.horizon = 1"),
    ("[weights]\njoint_weights = [1.0]\n", {"joint_weights": [1.0]}, "weights.joint_weights: invalid length 1"),
    ("[constraints]\nmax_joint_speed = \"fast\"\n", {"max_joint_speed": "fast"}, "constraints.max_joint_speed: expected a number"),
])
def test_errors_are_the_toml_route_s(toml_tail, kw, key):
    """The same message as the file's, without the line (there is no file)."""
    import re

    t = toml_error(f'[trajectory]\nkind = "linear"\n{WPS}\n\n{toml_tail}')
    p = py_error(kind="linear", waypoints=[[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]], **kw)
    assert key in p, p
    assert re.sub(r"^config line \d+: ", "config ", t) == p


def test_bad_input_names_the_key():
    p = poses6()
    assert py_error(kind="linear").startswith("config trajectory.waypoints: missing")
    assert py_error(waypoints=[[30, 20, 10, 0, 0, 0]] * 2).startswith("config trajectory.kind: missing")
    assert py_error().startswith("config trajectory: ")
    assert py_error(path=p, trvel=1).startswith("config trvel: unknown setting")
    assert py_error(path=p, times=[0, 1]) == "config trajectory.times: 2 times for the 41 poses of the path"
    assert py_error(path=p, times=[0.0] * N).startswith("config path[1]: time 0 s is not after")
    assert py_error(path=p[:, :5]).startswith("path: expected shape")
    assert py_error(path=p, file="x.csv").startswith("config trajectory.file: the path is given as poses")
    bad = np.array([redres.Arm.pose(r) for r in p])
    bad[3, 3, 3] = 2.0
    assert py_error(path=bad).startswith("config path[3]: bottom row must be [0, 0, 0, 1]")
    assert py_error(path=p, kind="linear", waypoints=[[0] * 6] * 2).startswith("config trajectory.waypoints: the path is given as poses")
    assert py_error(arm={"geometry": [10, -1, 30, 20]}, path=p).startswith("config robot.geometry")
    assert py_error(arm=redres.Arm(), robot={"geometry": [10, 20, 30, 20]}, path=p) \
        .startswith("config robot: the robot is given twice")
    with pytest.raises(TypeError, match="arm: expected a redres.Arm"):
        redres.Config(arm=3, path=p)
    assert py_error(arm={"geometry": [10, 20, 30, 20]}, robot={"tool": [0, 0, 1, 0, 0, 0]}, path=p) \
        == "config robot: given twice"
    assert py_error(path=p, weights={"travel": 1.0}, travel=2.0) == "config weights.travel: given twice"
    assert py_error(path=p, weights=3).startswith("config weights: a table is a table (dict) of its keys")
    with pytest.raises(TypeError, match=r"times\[0\]: .*no TOML form"):
        redres.Config(path=p, times=[object()] * N)


def streamed(r, poses, ts):
    """Push every pose; the joints emitted, then finish()'s."""
    out = [r.push(pose, ti) for pose, ti in zip(poses, ts)]
    return out, np.vstack([q for q in out if q is not None] + [r.finish()])


def test_online_resolver_streams_what_plan_online_gives():
    arm = redres.Arm(tool=[0, 0, 3, 0, 0, 0])
    t, p = times(), poses6()
    T = np.array([arm.pose(r) for r in p])
    settings = dict(count=360, horizon=8)
    offline = redres.plan(arm, T, times=t, method="online", **settings)
    assert offline.summary["method"] == "online"
    # The plan's samples (its poses and times) stream to its joints, to the bit.
    r = redres.OnlineResolver(arm, samples=N, **settings)
    out, q = streamed(r, offline.poses, offline.t)
    assert all(x is None for x in out[:7]) and all(x is not None for x in out[7:])
    assert q.shape == (N, 7) and r.received == N
    assert np.array_equal(q, offline.q)
    # The rows themselves: the plan samples its path at them, which gives them back only
    # to ~1e-13 mm (interpolation), and the SQP stops within its tolerance (qp.tolerance,
    # 1e-7 rad by default), so the joints agree to that and not to the bit.
    assert not np.array_equal(offline.poses, T) and np.abs(offline.poses - T).max() < 1e-11
    _, q_rows = streamed(redres.OnlineResolver(arm, samples=N, **settings), T, t)
    assert np.abs(q_rows - offline.q).max() < 1e-6


def test_online_resolver_refuses_bad_input():
    with pytest.raises(redres.RedresError, match="config trajectory: an online resolver takes its poses one by one"):
        redres.OnlineResolver(kind="linear")
    with pytest.raises(redres.RedresError, match="config resolver.method: \"position\": an online resolver runs the online method"):
        redres.OnlineResolver(method="position")
    with pytest.raises(redres.RedresError, match="config candidates.count = 0"):
        redres.OnlineResolver(count=0)
    r = redres.OnlineResolver(count=360, horizon=3)
    r.push([30, 20, 10, 0, 0.6, 0.4], 1.0)
    with pytest.raises(redres.RedresError, match=r"push #1: Sample::t\[1\] = 1 after 1: times must increase strictly"):
        r.push([30, 20, 10, 0, 0.6, 0.4], 1.0)
    with pytest.raises(redres.RedresError, match="pose: expected shape"):
        r.push([30, 20, 10], 2.0)


def cli(*args):
    """The CLI of this checkout (cargo builds it if needed, as in test_plan.py)."""
    return subprocess.run(["cargo", "run", "--release", "--quiet", "--bin", "redres", "--", *args],
                          cwd=REPO, capture_output=True, text=True)


def cli_error(cfg, out):
    r = cli("plan", str(cfg), "--out", str(out), "--no-figures")
    assert r.returncode == 2, r
    assert r.stderr.startswith("error: ") and r.stderr.count("\n") == 1, r.stderr
    return r.stderr[len("error: "):-1]


def test_a_bad_setting_is_the_cli_s_message_on_every_route(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[trajectory]\nkind = "linear"\n{WPS}\n\n[weights]\ntravel = -1.0\n')
    msg = cli_error(cfg, tmp_path / "out")
    with pytest.raises(redres.RedresError) as e:
        redres.plan(cfg)
    assert str(e.value) == msg  # the file from Python: the CLI's line, to the byte
    assert msg.startswith(f"config {cfg}: line 6: weights.travel = -1")
    # From Python values: the same message without the file and line (there are none).
    wps = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]
    p = py_error(kind="linear", waypoints=wps, travel=-1.0)
    assert p == msg.replace(f"{cfg}: line 6: ", "")
    assert py_error(path=np.array(wps), kind="linear", weights={"travel": -1}) == p


def test_a_path_out_of_reach_fails_alike_on_every_route(tmp_path):
    """An error of the run (no file, no line) is the same message on every route."""
    far = [[30, 20, 10, 0, 0.6, 0.4], [300, 10, 10, 0.6, 0.4, 1.2]]
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[trajectory]\nkind = "linear"\nwaypoints = {far}\nsamples = 11\n\n{SMALL}')
    msg = cli_error(cfg, tmp_path / "out")
    assert "reach" in msg, msg
    routes = [lambda: redres.plan(cfg), lambda: redres.plan_toml(cfg.read_text()),
              lambda: redres.plan(kind="linear", waypoints=far, samples=11, count=360),
              lambda: redres.plan(None, np.array(far), kind="linear", samples=11, count=360)]
    for run in routes:
        with pytest.raises(redres.RedresError) as e:
            run()
        assert str(e.value) == msg


def test_a_bad_dense_row_is_the_csv_row_s_problem(tmp_path):
    t, p = times(), poses6()
    t[5] = t[4]
    (tmp_path / "path.csv").write_text(csv_text(t, p, "t,x,y,z,roll,pitch,yaw"))
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[trajectory]\nkind = "csv"\nfile = "path.csv"\n\n{SMALL}')
    msg = cli_error(cfg, tmp_path / "out")
    py = py_error(path=p, times=t)
    assert py.startswith("config path[5]: time ")
    problem = py[len("config path[5]: "):]
    assert msg.endswith(f": {problem}") and "line 7" in msg, (msg, py)


def test_online_resolver_with_a_robot_dict_and_identity_frames():
    t, p = times(), poses6()
    offline = redres.plan(path=p, times=t, method="online", count=360, horizon=6)
    r = redres.OnlineResolver({"geometry": [10, 20, 30, 20]}, samples=N, count=360, horizon=6)
    _, q = streamed(r, offline.poses, offline.t)
    assert r.received == N and r.branch == offline.branch
    assert np.array_equal(q, offline.q)
    with pytest.raises(redres.RedresError, match=r"OnlineResolver::n_ref = 1: must be ≥ 2"):
        redres.OnlineResolver(samples=1)
    with pytest.raises(redres.RedresError, match="config robot.geometry"):
        redres.OnlineResolver({"geometry": [10, -20, 30, 20]})
