"""Shared fixtures: the paper's arm, seeded random joints, and the Robotics Toolbox model
of the same arm (an independent implementation of modified D-H kinematics)."""

import pathlib

import numpy as np
import pytest

import redres

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def arm():
    return redres.Arm()


@pytest.fixture(scope="session")
def joints_1000():
    return np.random.default_rng(20211).uniform(-np.pi, np.pi, (1000, 7))


def rtb_robot(geometry):
    """The arm as a roboticstoolbox DHRobot: one RevoluteMDH row per line of the D-H table
    (a_{i-1}, alpha_{i-1}, d_i), in mm."""
    from roboticstoolbox import DHRobot, RevoluteMDH

    d1, d2, d3, d4 = geometry
    h = np.pi / 2
    rows = [(0, 0, d1), (0, h, 0), (d2, 0, 0), (d3, 0, 0), (0, h, d4), (0, h, 0), (0, h, 0)]
    return DHRobot([RevoluteMDH(a=a, alpha=al, d=d) for a, al, d in rows], name="shi7")
