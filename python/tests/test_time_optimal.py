"""Time-optimal timing from Python (issue 23): `Plan.retime(...)` and plans with
`timing = "time_optimal"`, against the CLI (the same bytes), against each other (a retimed
plan is the plan its config would give), within the limits, exact at every row, and with
the config's one-line errors naming the key."""

import subprocess

import numpy as np
import pytest

import redres
from conftest import REPO

FILES = ["joint_trajectory.json", "summary.json", "trajectory.csv"]

# Case 3, reduced: 201 samples, 360 candidates (the time law is what is tested here).
V5 = [1, 1, 1, 1, 0.03, 1, 1]  # joint 5 at 0.03 rad/s (issue 23's case)
A = 1.0


def case3_text(timed, speed=None, acc=None, extra=()):
    """configs/case3.toml reduced, timed time-optimally (with `speed`, `acc` as TOML
    values) or in its own time; `extra`: (from, to) replacements."""
    text = (REPO / "configs" / "case3.toml").read_text()
    text = text.replace("samples = 1000 ", "samples = 201 ").replace("count = 1440 ", "count = 360 ")
    if timed:
        text = text.replace("[trajectory]\n", '[trajectory]\ntiming = "time_optimal"\n')
    if speed is not None:
        text = text.replace("# max_joint_speed = 0.5 ", f"max_joint_speed = {speed} #")
    if acc is not None:
        text = text.replace("# max_joint_acceleration = 0.01 ", f"max_joint_acceleration = {acc} #")
    for a, b in extra:
        assert a in text, a
        text = text.replace(a, b)
    return text


def cli_plan(config, out):
    """The CLI of this checkout (cargo builds it if needed, as in test_plan.py)."""
    cmd = ["cargo", "run", "--release", "--quiet", "--bin", "redres", "--",
           "plan", str(config), "--out", str(out), "--no-figures"]
    subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def plain():
    """Case 3 reduced, in its own time, no joint limits."""
    return redres.plan_toml(case3_text(timed=False))


@pytest.fixture(scope="module")
def timed():
    """The same config with timing = "time_optimal" under V5, A."""
    return redres.plan_toml(case3_text(timed=True, speed=V5, acc=A))


@pytest.mark.parametrize("rate", [None, 20.0])
def test_the_cli_and_python_write_the_same_bytes(tmp_path, rate):
    extra = [] if rate is None else [("animation = false", f"animation = false\nrate_hz = {rate}")]
    cfg = tmp_path / "case3_to.toml"
    cfg.write_text(case3_text(timed=True, speed=V5, acc=A, extra=extra))
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    cli_plan(cfg, cli_out)
    p = redres.plan(cfg)
    written = p.save(py_out, figures=False)
    assert sorted(w.rsplit("/", 1)[-1] for w in written) == FILES
    for f in FILES:
        assert (py_out / f).read_bytes() == (cli_out / f).read_bytes(), f
    assert p.csv() == (cli_out / "trajectory.csv").read_text()
    s = p.summary
    assert s["trajectory"]["timing"] == "time_optimal"
    assert s["time_optimal"]["rate_hz"] == rate
    assert len(p) == s["time_optimal"]["rows"]
    # The arrays are the CSV's numbers (a row per row of the time law).
    rows = np.loadtxt(cli_out / "trajectory.csv", delimiter=",", skiprows=1)
    header = (cli_out / "trajectory.csv").read_text().split("\n", 1)[0].split(",")
    col = {h: rows[:, k] for k, h in enumerate(header)}
    assert np.array_equal(p.t, col["t"]) and np.array_equal(p.phi, col["phi"])
    assert np.array_equal(p.q, np.stack([col[f"q{j}"] for j in range(1, 8)], axis=1))
    assert np.array_equal(p.dq, np.stack([col[f"dq{j}"] for j in range(1, 8)], axis=1))
    assert np.array_equal(p.ddq, np.stack([col[f"ddq{j}"] for j in range(1, 8)], axis=1))
    for k in ["s", "sdot", "sddot", "manipulability", "singular_index", "pos_err", "rot_err"]:
        assert np.array_equal(getattr(p, k), col[k]), k
    if rate is None:
        assert len(p) == 201
    else:
        assert np.allclose(np.diff(p.t)[:-1], 1.0 / rate, rtol=0, atol=1e-9)
        with pytest.raises(redres.RedresError, match="sigma_min: .*output.rate_hz = 20"):
            p.sigma_min


def test_save_writes_the_cli_figures_of_a_time_optimal_plan(tmp_path):
    """With figures: the same set as the CLI (the MVC figure among them), byte for byte."""
    cfg = tmp_path / "case3_to.toml"
    cfg.write_text(case3_text(timed=True, speed=V5, acc=A))
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    subprocess.run(["cargo", "run", "--release", "--quiet", "--bin", "redres", "--",
                    "plan", str(cfg), "--out", str(cli_out)],
                   cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    written = redres.plan(cfg).save(py_out)
    names = sorted(p.name for p in cli_out.iterdir())
    assert "case3_mvc.png" in names and "case3_mvc.svg" in names
    assert sorted(w.rsplit("/", 1)[-1] for w in written) == names
    for n in names:
        assert (py_out / n).read_bytes() == (cli_out / n).read_bytes(), n


def test_retime_is_the_plan_of_the_time_optimal_config(plain, timed, tmp_path):
    """A time-optimal config resolves its path without the joint limits and in its own
    time, as the plain config does, then retimes it: the same path and settings give the
    same numbers and the same files, to the byte."""
    r = plain.retime(max_joint_speed=V5, max_joint_acceleration=A)
    assert r.summary == timed.summary
    for k in ["t", "q", "dq", "ddq", "phi", "s", "sdot", "sddot", "poses", "pos_err"]:
        assert np.array_equal(getattr(r, k), getattr(timed, k)), k
    r.save(tmp_path / "r", figures=False)
    timed.save(tmp_path / "t", figures=False)
    for f in FILES:
        assert (tmp_path / "r" / f).read_bytes() == (tmp_path / "t" / f).read_bytes(), f
    assert repr(r).endswith(f", time-optimal: {r.t[-1]:.3f} s in 201 rows)"), repr(r)
    # The plain plan is unchanged; the same limits as a numpy array or 7 numbers.
    assert plain.summary["trajectory"]["timing"] == "as_given" and "time_optimal" not in plain.summary
    again = plain.retime(max_joint_speed=np.array(V5, dtype=float),
                         max_joint_acceleration=[A] * 7)
    assert again.csv() == r.csv()
    # Resampled at a rate: as the config with output.rate_hz.
    text = case3_text(timed=True, speed=V5, acc=A,
                      extra=[("animation = false", "animation = false\nrate_hz = 25")])
    assert plain.retime(max_joint_speed=V5, max_joint_acceleration=A, rate_hz=25).csv() == \
        redres.plan_toml(text).csv()
    # Retiming a retimed plan starts again from the resolved path.
    assert timed.retime(max_joint_speed=V5, max_joint_acceleration=A).csv() == timed.csv()


def within_limits(p, v, a, tag):
    """|dq| ≤ v, |ddq| ≤ a (1e-6 relative), dq = 0 at both ends, FK of every row on the
    plan's pose ≤ 1e-9 mm; returns the largest speed and acceleration usage."""
    v, a = np.broadcast_to(v, 7), np.broadcast_to(a, 7)
    us, ua = np.abs(p.dq / v).max(), np.abs(p.ddq / a).max()
    assert us <= 1 + 1e-6 and ua <= 1 + 1e-6, (tag, us, ua)
    assert np.array_equal(p.dq[0], np.zeros(7)) and np.array_equal(p.dq[-1], np.zeros(7)), tag
    fk = p.arm.fk(p.q)
    err = np.linalg.norm(fk[:, :3, 3] - p.poses[:, :3, 3], axis=1).max()
    assert err <= 1e-9, (tag, err)
    assert p.pos_err.max() <= 1e-9, tag
    return us, ua


@pytest.mark.parametrize("limits", [
    (V5, A),
    ([0.007, 0.009, 0.009, 0.009, 0.08, 0.023, 0.028], [5e-4, 5e-4, 5e-4, 5e-4, 2e-3, 1e-3, 1e-3]),
], ids=["joint5", "all"])
def test_a_retimed_plan_keeps_its_limits_and_is_exact(plain, limits):
    v, a = limits
    r = plain.retime(max_joint_speed=v, max_joint_acceleration=a)
    us, ua = within_limits(r, v, a, "samples")
    # Time-optimal, not merely admissible: a limit binds (some usage reaches 1).
    assert max(us, ua) >= 1 - 1e-6, (us, ua)
    to = r.summary["time_optimal"]
    assert to["duration"] == r.t[-1] - r.t[0] and to["duration"] < to["uniform_duration"]
    assert to["active_fraction"] >= 0.95, to["active_fraction"]
    # 10× finer in time (every row the exact IK at the interpolated phi): its columns and
    # the central differences of its q keep the limits too.
    rate = 10 * (len(r) - 1) / to["duration"]
    fine = plain.retime(max_joint_speed=v, max_joint_acceleration=a, rate_hz=rate)
    assert len(fine) >= 10 * (len(r) - 1)
    within_limits(fine, v, a, "fine")
    t, q = fine.t, fine.q
    dt = t[1] - t[0]
    assert np.allclose(np.diff(t)[:-1], dt, rtol=0, atol=1e-9)
    # Rows 1 .. m-3 (the last step is shorter: its neighbours are left out).
    d1 = (q[2:-1] - q[:-3]) / (2 * dt)
    d2 = (q[2:-1] - 2 * q[1:-2] + q[:-3]) / dt**2
    assert np.abs(d1 / np.broadcast_to(v, 7)).max() <= 1 + 1e-6
    assert np.abs(d2 / np.broadcast_to(a, 7)).max() <= 1 + 1e-6


def test_tcp_limits_and_end_speeds_are_keys_of_retime(plain):
    r = plain.retime(max_joint_speed=1.0, max_joint_acceleration=1.0, max_tcp_speed=0.05,
                     max_tcp_angular_speed=0.004)
    bt = r.summary["time_optimal"]["binding_time"]
    assert bt["tcp speed"] > 0 and bt["tcp angular speed"] > 0, bt
    lim = r.summary["time_optimal"]["limits"]
    assert (lim["max_tcp_speed"], lim["max_tcp_angular_speed"]) == (0.05, 0.004)
    e = plain.retime(max_joint_speed=1.0, max_joint_acceleration=1.0, end_path_speed=0.01)
    assert e.summary["time_optimal"]["limits"]["end_path_speed"] == 0.01
    assert e.sdot[-1] == pytest.approx(0.01, rel=1e-9) and e.sdot[0] == 0.0


def test_time_optimal_plans_from_python_values_are_the_toml_plan(tmp_path):
    """timing = "time_optimal" by key or by table through redres.plan / redres.Config, and
    from TOML text: the same plan."""
    wps = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]
    text = ('[trajectory]\nkind = "linear"\ntiming = "time_optimal"\n'
            'waypoints = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]\n'
            'samples = 41\nend_path_speed = 0.0\n[candidates]\ncount = 360\n'
            '[constraints]\nmax_joint_speed = [0.5, 0.5, 0.5, 0.5, 0.2, 0.5, 0.5]\n'
            'max_joint_acceleration = 1.0\n[output]\nrate_hz = 50.0\n')
    ref = redres.plan_toml(text)
    by_key = redres.plan(kind="linear", timing="time_optimal", waypoints=wps, samples=41,
                         end_path_speed=0.0, count=360,
                         max_joint_speed=np.array([0.5, 0.5, 0.5, 0.5, 0.2, 0.5, 0.5]),
                         max_joint_acceleration=1.0, rate_hz=50.0)
    by_table = redres.Config(
        trajectory={"kind": "linear", "timing": "time_optimal", "waypoints": wps, "samples": 41,
                    "end_path_speed": 0.0},
        candidates={"count": 360},
        constraints={"max_joint_speed": [0.5, 0.5, 0.5, 0.5, 0.2, 0.5, 0.5],
                     "max_joint_acceleration": 1.0},
        output={"rate_hz": 50.0}).plan()
    for p in [by_key, by_table]:
        assert p.csv() == ref.csv()
        assert p.summary == ref.summary
    assert ref.summary["time_optimal"]["rate_hz"] == 50.0
    within_limits(ref, [0.5, 0.5, 0.5, 0.5, 0.2, 0.5, 0.5], 1.0, "linear")
    # Without both joint limits, the config's error.
    with pytest.raises(redres.RedresError,
                       match=r"constraints\.max_joint_acceleration: missing: trajectory\.timing"):
        redres.plan(kind="linear", timing="time_optimal", waypoints=wps, samples=41, count=360,
                    max_joint_speed=0.5)
    # A key of this timing with another timing.
    with pytest.raises(redres.RedresError, match=r"output\.rate_hz: read only with"):
        redres.plan(kind="linear", waypoints=wps, samples=41, count=360, rate_hz=50.0)


def retime_error(plan, **kw):
    with pytest.raises(redres.RedresError) as e:
        plan.retime(**kw)
    msg = str(e.value)
    assert "\n" not in msg, msg
    return msg


def test_bad_retime_input_is_a_one_line_error_naming_the_key(plain):
    ok = dict(max_joint_speed=1.0, max_joint_acceleration=1.0)
    e = retime_error(plain, max_joint_speed=1.0)
    assert e.startswith("config constraints.max_joint_acceleration: missing"), e
    e = retime_error(plain, max_joint_acceleration=1.0)
    assert e.startswith("config constraints.max_joint_speed: missing"), e
    e = retime_error(plain)
    assert "missing" in e and "constraints.max_joint_speed" in e, e
    e = retime_error(plain, max_joint_speed=0.0, max_joint_acceleration=1.0)
    assert e.startswith("config constraints.max_joint_speed = 0: must be > 0"), e
    e = retime_error(plain, max_joint_speed=1.0, max_joint_acceleration=-2)
    assert e.startswith("config constraints.max_joint_acceleration = -2: must be > 0"), e
    e = retime_error(plain, max_joint_speed=[1, 1, 1, 1, -0.03, 1, 1], max_joint_acceleration=1.0)
    assert e.startswith("config constraints.max_joint_speed[4] = -0.03"), e
    e = retime_error(plain, max_joint_speed=np.ones(6), max_joint_acceleration=1.0)
    assert "constraints.max_joint_speed" in e, e
    e = retime_error(plain, max_joint_speed="fast", max_joint_acceleration=1.0)
    assert "constraints.max_joint_speed" in e, e
    e = retime_error(plain, **ok, max_tcp_speed=-1.0)
    assert e.startswith("config constraints.max_tcp_speed = -1"), e
    e = retime_error(plain, **ok, max_tcp_angular_speed=0)
    assert e.startswith("config constraints.max_tcp_angular_speed = 0"), e
    e = retime_error(plain, **ok, start_path_speed=-0.5)
    assert e.startswith("config trajectory.start_path_speed = -0.5"), e
    e = retime_error(plain, **ok, rate_hz=0)
    assert e.startswith("config output.rate_hz = 0"), e
    # A start the TCP limit cannot allow; an end no admissible speed reaches.
    e = retime_error(plain, **ok, start_path_speed=1.0, max_tcp_speed=1e-3)
    assert "trajectory.start_path_speed" in e and "over constraints.max_tcp_speed = 0.001 mm/s" in e, e
    e = retime_error(plain, **ok, end_path_speed=1000.0)
    assert "trajectory.end_path_speed" in e and "constraints.max_joint_speed" in e, e
    # A grid too coarse for the path's curvature (6 samples of Case 3): what to raise.
    coarse = redres.plan_toml(case3_text(timed=False, extra=[("samples = 201 ", "samples = 6 ")]))
    e = retime_error(coarse, **ok)
    assert e.startswith("config trajectory.samples: ") and "raise the sample count" in e, e
    # A path that is not exact (the velocity method drifts): the key that chose it.
    wps = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]
    drift = redres.plan(kind="linear", waypoints=wps, samples=41, count=360, method="velocity")
    e = retime_error(drift, **ok)
    assert e.startswith("config resolver.method: sample ") and "needs an exact path" in e, e
    # An unknown keyword (None or not) is named, with the keys there are.
    for bad in [1.0, None]:
        e = retime_error(plain, **ok, max_joint_jerk=bad)
        assert e.startswith("config max_joint_jerk: not a retiming setting (expected one of "
                            "max_joint_speed, max_joint_acceleration,"), e
    with pytest.raises(TypeError):
        plain.retime(1.0, 1.0)  # keywords only


def test_retime_is_the_same_bytes_at_1_and_2_threads(tmp_path):
    """Plan.retime from Python under RAYON_NUM_THREADS=1 and 2: the same files."""
    import hashlib
    import os
    import sys

    cfg = tmp_path / "case3.toml"
    cfg.write_text(case3_text(timed=False))
    code = (
        "import hashlib, sys, redres\n"
        f"p = redres.plan({str(cfg)!r})\n"
        f"r = p.retime(max_joint_speed={V5!r}, max_joint_acceleration={A!r}, rate_hz=20)\n"
        "r.save(sys.argv[1], figures=False)\n"
    )
    digests = []
    for threads in ["1", "2"]:
        out = tmp_path / f"out{threads}"
        env = dict(os.environ, RAYON_NUM_THREADS=threads)
        subprocess.run([sys.executable, "-c", code, str(out)], env=env, check=True)
        digests.append([hashlib.sha256((out / f).read_bytes()).hexdigest() for f in FILES])
    assert digests[0] == digests[1]
    assert (tmp_path / "out1" / "trajectory.csv").stat().st_size > 10_000
