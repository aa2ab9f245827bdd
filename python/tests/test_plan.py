"""redres.plan on Cases 1 and 3 against the CLI (`redres plan`): the same trajectory.csv and
summary.json byte for byte, the same figures, and arrays equal to the CSV's numbers."""

import csv
import io
import json
import subprocess
import threading
import time

import numpy as np
import pytest

import redres
from conftest import REPO


def cli_plan(config, out, figures):
    """Run the CLI of this checkout (cargo builds it if needed: no skipping)."""
    cmd = ["cargo", "run", "--release", "--quiet", "--bin", "redres", "--",
           "plan", str(config), "--out", str(out)]
    if not figures:
        cmd.append("--no-figures")
    subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL)


@pytest.fixture(scope="module", params=["case1", "case3"])
def case(request, tmp_path_factory):
    name = request.param
    cfg = REPO / "configs" / f"{name}.toml"
    out = tmp_path_factory.mktemp(f"cli_{name}")
    cli_plan(cfg, out, figures=False)
    return name, cfg, out, redres.plan(cfg)


def test_plan_csv_and_summary_equal_the_cli(case, tmp_path):
    name, cfg, cli_out, plan = case
    written = plan.save(tmp_path, figures=False)
    files = ["joint_trajectory.json", "summary.json", "trajectory.csv"]
    assert sorted(p.rsplit("/", 1)[-1] for p in written) == files
    for f in files:
        assert (tmp_path / f).read_bytes() == (cli_out / f).read_bytes(), f
    assert plan.csv() == (cli_out / "trajectory.csv").read_text()
    assert plan.summary == json.loads((cli_out / "summary.json").read_text())


def test_plan_arrays_are_the_csv_numbers(case):
    name, cfg, cli_out, plan = case
    rows = list(csv.DictReader(io.StringIO((cli_out / "trajectory.csv").read_text())))
    col = lambda k: np.array([float(r[k]) for r in rows])
    n = len(rows)
    assert len(plan) == n == plan.summary["samples"]
    assert np.array_equal(plan.t, col("t"))
    assert np.array_equal(plan.phi, col("phi"))
    assert plan.q.shape == (n, 7)
    assert np.array_equal(plan.q, np.stack([col(f"q{j}") for j in range(1, 8)], axis=1))
    assert np.array_equal(plan.manipulability, col("manipulability"))
    assert np.array_equal(plan.singular_index, col("singular_index"))
    assert np.array_equal(plan.pos_err, col("pos_err"))
    assert np.array_equal(plan.rot_err, col("rot_err"))
    assert plan.branch == tuple(plan.summary["branch"])
    # The joints are the arm's IK at the planned phi (exact to the library's tolerance).
    assert plan.pos_err.max() < 1e-8
    # The resolver evaluates omega from IK intermediates, Arm.manipulability from the joints:
    # the same closed form, equal to round-off.
    w = plan.arm.manipulability(plan.q)
    assert np.abs(plan.manipulability - w).max() <= 1e-9 * w.max()


def test_plan_toml_text_entry_point():
    cfg = REPO / "configs" / "case1.toml"
    a = redres.plan(cfg)
    b = redres.plan_toml(cfg.read_text())
    assert a.csv() == b.csv() and a.summary == b.summary


def test_save_writes_the_cli_figures(tmp_path):
    cfg = REPO / "configs" / "case1.toml"
    cli_out = tmp_path / "cli"
    cli_plan(cfg, cli_out, figures=True)
    py_out = tmp_path / "py"
    written = redres.plan(cfg).save(py_out)
    names = sorted(p.name for p in cli_out.iterdir())
    assert any(n.endswith(".png") for n in names)
    assert sorted(p.rsplit("/", 1)[-1] for p in written) == names
    for n in names:
        assert (py_out / n).read_bytes() == (cli_out / n).read_bytes(), n


def test_plan_releases_the_gil():
    cfg = REPO / "configs" / "case3.toml"
    ticks, stop = [], threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    time.sleep(0.01)
    t0 = time.perf_counter()
    p = redres.plan(cfg)
    t1 = time.perf_counter()
    stop.set()
    th.join()
    assert len(p) == 1000
    assert len([t for t in ticks if t0 < t < t1]) >= 3
