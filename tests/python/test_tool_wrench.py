"""The tool wrench in closed loop against MuJoCo (examples/mujoco/tool_wrench.py): the truth is
MuJoCo's (its contact forces at their points, summed about the tool, map through MuJoCo's own
tool Jacobian onto the joint torque its constraint solver applies), a static push is recovered
to the solver's precision with the exact model, and the short study's figures come out within
the issue's goals with the identified model.
"""

import json
import math
import pathlib
import sys

import mujoco
import numpy as np
import pytest

import usde

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "mujoco"))
import tool_wrench as tw  # noqa: E402


def test_the_contact_truth_is_what_mujoco_applies_on_the_joints():
    """`contact_wrench` summed about the tool point, through MuJoCo's tool Jacobian (mj_jac),
    is the joint torque of MuJoCo's contact constraints (efc_J^T efc_force)."""
    robot = tw.robots()["panda"]
    model = tw.scene(robot)
    arm = usde.Arm.from_urdf(robot.urdf)
    plan, duration = tw.presses_of(np.random.default_rng(3), 0.3, 2)
    r = tw.run(model, robot, arm, tw.CONDITIONS["exact"], tw.still(robot), duration, 1, presses=plan,
               keep_contact_torque=True)
    peak = np.max(np.linalg.norm(r["F"][:, :3], axis=1))
    assert peak > 2.0, "the presses did not touch the tool"
    through_jacobian = np.einsum("irc,ir->ic", r["jacobian"], r["F"])
    scale = np.max(np.abs(r["contact_torque"]))
    # The Jacobian is taken at the period's end, the forces averaged over its two plant steps.
    assert np.nanmax(np.abs(through_jacobian - r["contact_torque"])) <= 1e-3 * scale


def test_a_static_push_is_recovered_with_the_exact_model():
    """The arm holds still; a constant force and moment on the tool (xfrc_applied): once the GMO
    has settled (50 filter constants), the controller's wrench is the push."""
    robot = tw.robots()["panda"]
    model = tw.scene(robot)
    arm = usde.Arm.from_urdf(robot.urdf)
    push = tw.Push(0.0, 1e-9, 10.0, np.array([12.0, -7.0, 20.0]), np.array([0.5, 0.3, -0.8]))
    r = tw.run(model, robot, arm, tw.CONDITIONS["exact"], tw.still(robot), 2.0, 1, pushes=[push])
    error = r["F_hat"][-1] - r["F"][-1]
    assert np.all(np.isfinite(error))
    assert np.max(np.abs(error[:3])) < 1e-3, error
    assert np.max(np.abs(error[3:])) < 1e-4, error


def test_a_wrong_estimate_is_seen_by_the_study():
    """The errors a study reports are the estimate's: a wrench halved is 50 % off."""
    robot = tw.robots()["panda"]
    model = tw.scene(robot)
    arm = usde.Arm.from_urdf(robot.urdf)
    push = tw.Push(0.0, 1e-9, 10.0, np.array([0.0, 0.0, 20.0]), np.zeros(3))
    r = tw.run(model, robot, arm, tw.CONDITIONS["exact"], tw.still(robot), 1.5, 1, pushes=[push])
    r["F_hat"] = r["F_hat"] / 2
    e = tw.errors(r, [(1.0, 1.5)])
    assert e["force_rms_N"] == pytest.approx(10.0, rel=1e-3)
    r["F_hat"][-1, 0] = math.nan
    assert math.isnan(tw.errors(r, [(1.0, 1.5)])["force_rms_N"])


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("tool-wrench")
    return tw.main(["--out", str(out), "--robots", "panda"]), out


def test_the_short_study_meets_the_goals_with_the_identified_model(study):
    results, out = study
    panda = results["accuracy"]["panda"]
    identified = panda["identified, drive"]["pushes"]
    assert identified["force_rms_N"] <= tw.GOAL["force_rms_N"]
    assert identified["torque_rms_Nm"] <= tw.GOAL["torque_rms_Nm"]
    # The exact model's error is the filter's lag alone; 10 % of mass costs newtons, which the
    # identified model gives back.
    assert panda["exact"]["pushes"]["force_rms_N"] < 0.5
    assert panda["10% off, drive"]["pushes"]["force_rms_N"] > 2 * identified["force_rms_N"]
    assert panda["exact"]["contacts"]["force_rms_N"] < 1.0
    s = results["sensitivity"]
    assert s["false_alarms"] == 0
    assert 0 < s["threshold_N"] < tw.GOAL["smallest_N"]
    fast_10 = next(c for c in s["cells"] if c["force_N"] == 10.0 and c["ramp_s"] == 0.05)
    assert fast_10["detected"] == 1.0 and fast_10["delay_ms_median"] <= tw.GOAL["delay_10N_ms"]
    saved = json.loads((out / "wrench.json").read_text())
    assert saved["accuracy"]["panda"]["exact"] == panda["exact"]
    text = (out / "wrench.md").read_text()
    assert "| panda | identified, drive |" in text and "## Sensitivity" in text
    assert "## Hand guiding" in text
    assert results["guiding"]["law_error_linear"] <= 0.10
    assert (out / "hand-guiding" / "guiding.json").exists()
    for png in ("wrench.png", "sensitivity.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_payload_in_the_model_is_not_a_push(tmp_path):
    """A 1.5 kg payload at the tool centre point (in MuJoCo's plant): with the payload in the
    model the wrench is nothing; without it, the payload's weight, pulling down at the point."""
    text = tw.ip.URDF.read_text()
    payload = ('<link name="flange"><inertial><origin xyz="0 0 0.1"/><mass value="1.5"/>'
               '<inertia ixx="0.002" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>')
    assert '<link name="flange"/>' in text
    path = tmp_path / "panda-payload.urdf"
    path.write_text(text.replace('<link name="flange"/>', payload))
    import dataclasses
    robot = dataclasses.replace(tw.robots()["panda"], urdf=path)
    model = tw.scene(robot)
    for arm, expected in [(usde.Arm.from_urdf(path), np.zeros(6)),
                          (usde.Arm.from_urdf(tw.ip.URDF), np.array([0, 0, -1.5 * 9.81, 0, 0, 0]))]:
        r = tw.run(model, robot, arm, tw.CONDITIONS["exact"], tw.still(robot), 1.5, 1)
        error = r["F_hat"][-1] - expected
        assert np.all(np.isfinite(error)) and np.max(np.abs(error)) < 1e-3, r["F_hat"][-1]
