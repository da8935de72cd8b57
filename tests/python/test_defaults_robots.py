"""The runtime controller's defaults track on the example-robot-data arms the other tests load
(PyPI `example-robot-data`): every tick used, and the step tracked, on a rigid-body plant of the
arm's own dynamics (the files' placeholder friction set aside), with the default gains (a bandwidth scaled by the arm's inertia)."""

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
        # The plant is the arm's rigid bodies; several of these files carry placeholder
        # friction (1.0 on every Z1 and Talos joint, a damping of 10 on xArm7's light links),
        # set aside here as a user would.
        arm = usde.Arm.from_urdf(ROBOTS / path, tip=tip, friction=False)
    assert not np.any(arm.friction(np.ones(arm.dof)))
    target = np.array([0.2 * (-1) ** j for j in range(arm.dof)])
    for kind in ["usde", "mude"]:
        late, used = closed_loop(arm, usde.Controller(arm, kind), target)
        assert used and late < 1e-2, (path, kind, late, used)


def test_a_files_friction_is_the_models_known_friction_when_taken():
    # xArm7's <dynamics>: damping 10, 10, 5, 5, 5, 2, 2 and friction 1 on every joint. Not
    # written by `usde identify`, so left out by default; taken with friction="use" (or True).
    path = ROBOTS / "xarm_description/urdf/xarm7.urdf"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = usde.Arm.from_urdf(path, friction="use")
        assert np.array_equal(usde.Arm.from_urdf(path, friction=True).friction(np.ones(7)),
                              arm.friction(np.ones(7)))
        assert not np.any(usde.Arm.from_urdf(path).friction(np.ones(7)))
        bare = usde.Arm.from_urdf(path, friction=False)
    import re
    text = path.read_text()
    values = [(float(d), float(f)) for d, f in re.findall(r'<dynamics damping="([^"]+)" friction="([^"]+)"/>', text)]
    assert len(values) == arm.dof == 7
    qd = np.linspace(-0.5, 0.7, 7)
    want = np.array([d * v + f * np.tanh(v / 0.01) for (d, f), v in zip(values, qd)])
    assert np.allclose(arm.friction(qd), want, rtol=1e-14, atol=0), (arm.friction(qd), want)
    assert not np.any(bare.friction(qd))
    # It is in no rigid-body term.
    q = np.linspace(0.1, 0.9, 7)
    assert np.array_equal(arm.rnea(q, qd, qd), bare.rnea(q, qd, qd))
    assert np.array_equal(arm.mass_matrix(q), bare.mass_matrix(q))
