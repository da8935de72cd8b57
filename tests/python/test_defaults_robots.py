"""The runtime controller's defaults track on the example-robot-data arms the other tests load
(PyPI `example-robot-data`): every tick used, and the step tracked, on a rigid-body plant of the
arm's own dynamics, with the default gains (a bandwidth scaled by the arm's inertia)."""

import importlib.metadata
import warnings

import numpy as np
import pytest

import usde
from test_binding import closed_loop

ROBOTS = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")

ARMS = [
    ("ur_description/urdf/ur5_robot.urdf", None),
    ("kinova_description/robots/kinova.urdf", None),
    ("z1_description/urdf/z1.urdf", None),
    ("xarm_description/urdf/xarm7.urdf", None),
    ("talos_data/robots/talos_left_arm.urdf", None),
    ("panda_description/urdf/panda.urdf", "panda_hand"),
]


@pytest.mark.parametrize("path,tip", ARMS, ids=[a[0].split("/")[-1] for a in ARMS])
def test_the_defaults_track_an_example_robot_data_arm(path, tip):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = usde.Arm.from_urdf(ROBOTS / path, tip=tip)
    target = np.array([0.2 * (-1) ** j for j in range(arm.dof)])
    for kind in ["usde", "mude"]:
        late, used = closed_loop(arm, usde.Controller(arm, kind), target)
        assert used and late < 1e-2, (path, kind, late, used)
