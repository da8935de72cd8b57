"""The tool wrench from the external joint torque (`Arm.jacobian`, `Arm.wrench`): the point
Jacobian against Pinocchio's frame Jacobian (LOCAL_WORLD_ALIGNED: the frame origin's linear
velocity and the body's angular velocity, in the world's axes) on our arms and on
example-robot-data's, at a link held to the last body by a fixed joint (the flange, UR's tool0
with its own rotation) and at a tool centre point offset in that link's frame; and any wrench
whose joint torque is Pinocchio's `J^T F` recovered to 1e-8 away from a singularity.
"""

import importlib.metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import usde

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = Path(importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots"))

# (URDF, link to ask at).
ARMS = [
    (ROOT / "models/panda-like.urdf", "flange"),
    (ROOT / "models/panda-like.urdf", "link_4"),
    (ROOT / "models/puma560.urdf", "flange"),
    (ROBOTS / "ur_description/urdf/ur5_robot.urdf", "tool0"),
    (ROBOTS / "ur_description/urdf/ur10_robot.urdf", "ee_link"),
    (ROBOTS / "xarm_description/urdf/xarm7.urdf", None),
    (ROBOTS / "kinova_description/robots/kinova.urdf", None),
]

OFFSET = np.array([0.03, -0.02, 0.1])


def configuration(model, q):
    """Pinocchio's configuration for joint values `q` (a continuous joint is (cos, sin))."""
    out = []
    for joint, value in zip(model.joints[1:], q, strict=True):
        out += [np.cos(value), np.sin(value)] if joint.nq == 2 else [value]
    return np.array(out)


def pinocchio_point_jacobian(path, link, q, offset):
    model = pin.buildModelFromUrdf(str(path))
    assert model.nv == len(q)
    q = configuration(model, q)
    data = model.createData()
    fid = model.getFrameId(link, pin.FrameType.BODY)
    assert fid < len(model.frames), link
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    j = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    # The point `offset` in the frame: v_p = v_o + w x (R offset).
    r = data.oMf[fid].rotation @ offset
    skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    out = j.copy()
    out[:3] -= skew @ j[3:]
    return out


@pytest.mark.parametrize("path,link", ARMS, ids=lambda a: getattr(a, "stem", str(a)))
def test_the_point_jacobian_is_pinocchios(path, link):
    arm = usde.Arm.from_urdf(path)
    link = link or arm.chain["tip"]
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, arm.dof)
        for offset in (np.zeros(3), OFFSET):
            ours = arm.jacobian(q, link=link, offset=offset)
            theirs = pinocchio_point_jacobian(path, link, q, offset)
            assert ours.shape == (6, arm.dof)
            assert np.isfinite(ours).all()
            assert np.abs(ours - theirs).max() < 1e-9, (link, offset, ours - theirs)


@pytest.mark.parametrize("path,link", [ARMS[0], ARMS[2], ARMS[3], ARMS[4]],
                         ids=lambda a: getattr(a, "stem", str(a)))
def test_a_wrench_is_recovered_from_its_joint_torque(path, link):
    arm = usde.Arm.from_urdf(path)
    rng = np.random.default_rng(3)
    truth = np.array([12.0, -7.5, 30.0, 0.8, -1.1, 0.4])
    checked = 0
    for _ in range(10):
        q = rng.uniform(-1.5, 1.5, arm.dof)
        j = pinocchio_point_jacobian(path, link, q, OFFSET)
        if arm.dof < 6 or np.linalg.svd(j, compute_uv=False).min() < 0.02:
            continue  # near a singularity (or fewer than six joints): not exact by design
        w = arm.wrench(q, j.T @ truth, link=link, offset=OFFSET)
        assert not w["damped"]
        got = np.concatenate([w["force"], w["torque"]])
        assert np.abs(got - truth).max() < 1e-8, got - truth
        np.testing.assert_allclose(np.sort(w["singular_values"])[::-1],
                                   np.linalg.svd(j, compute_uv=False), rtol=1e-9, atol=1e-12)
        # In the link's frame: the same wrench in its axes.
        model = pin.buildModelFromUrdf(str(path))
        data = model.createData()
        pin.framesForwardKinematics(model, data, configuration(model, q))
        rot = data.oMf[model.getFrameId(link, pin.FrameType.BODY)].rotation
        local = arm.wrench(q, j.T @ truth, link=link, offset=OFFSET, frame="link")
        assert np.abs(local["force"] - rot.T @ truth[:3]).max() < 1e-8
        assert np.abs(local["torque"] - rot.T @ truth[3:]).max() < 1e-8
        checked += 1
    assert checked >= 3


def test_bad_requests_are_named():
    arm = usde.Arm.from_urdf(ROOT / "models/panda-like.urdf")
    q = np.zeros(7)
    with pytest.raises(ValueError, match="`nope` is no link of the arm"):
        arm.jacobian(q, link="nope")
    with pytest.raises(ValueError, match='`frame` "tool": expected "world" or "link"'):
        arm.wrench(q, np.zeros(7), frame="tool")
    with pytest.raises(ValueError, match="tau_ext"):
        arm.wrench(q, np.full(7, np.nan))
    with pytest.raises(ValueError, match="no geometry"):
        usde.Arm.scara().jacobian(np.zeros(2))
