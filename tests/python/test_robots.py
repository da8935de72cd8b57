"""Real robot descriptions: the URDFs of PyPI `example-robot-data` (a third-party collection,
installed in the test venv; the files are read where the package puts them, never copied here)
against Pinocchio.

For a tree, the arm is the path to a tip link and every other joint is held. On the Pinocchio
side that is `buildReducedModel`, built here independently of usde: the joints kept are those
that support the tip's body frame, every other joint is locked at its neutral value (mimic joints
at `multiplier * master + offset`, read from the XML here) or at the test's lock. M, C, g, M' and
the inverse-dynamics tau must agree to 1e-9 (relative, as in test_dynamics.py), and the joint
names and their order must be Pinocchio's.
"""

import importlib.metadata
import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from oracle import compare_with, usde_dynamics

ROBOTS = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")

# (file under ROBOTS, tip or None for a serial arm, number of arm joints).
ARMS = [
    ("ur_description/urdf/ur3_robot.urdf", None, 6),
    ("ur_description/urdf/ur5_robot.urdf", None, 6),
    ("ur_description/urdf/ur10_robot.urdf", None, 6),
    ("ur_description/urdf/ur3_joint_limited_robot.urdf", None, 6),
    ("ur_description/urdf/ur5_joint_limited_robot.urdf", None, 6),
    ("ur_description/urdf/ur10_joint_limited_robot.urdf", None, 6),
    ("ur_description/urdf/ur3_gripper.urdf", None, 6),
    ("ur_description/urdf/ur5_gripper.urdf", None, 6),
    ("kinova_description/robots/kinova.urdf", None, 6),
    ("z1_description/urdf/z1.urdf", None, 7),
    ("so_arm_description/urdf/so100.urdf", None, 6),
    ("so_arm_description/urdf/so101.urdf", None, 6),
    ("xarm_description/urdf/xarm7.urdf", None, 7),
    ("talos_data/robots/talos_left_arm.urdf", None, 7),
    ("double_pendulum_description/urdf/double_pendulum.urdf", None, 2),
    ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", None, 2),
    ("double_pendulum_description/urdf/double_pendulum_simple.urdf", None, 2),
    ("asr_twodof_description/urdf/TwoDofs.urdf", None, 2),
    ("finger_edu_description/robots/finger_edu.urdf", None, 3),
    ("borinot_description/urdf/borinot_flying_arm_2.urdf", None, 2),
    ("hextilt_description/urdf/hextilt_flying_arm_5.urdf", None, 5),
    # Trees: an arm with a hand and fingers, arms on torsos, legs and wheels.
    ("panda_description/urdf/panda.urdf", "panda_hand", 7),
    ("panda_description/urdf/panda_collision.urdf", "panda_hand", 7),
    ("baxter_description/urdf/baxter.urdf", "left_wrist", 7),
    ("tiago_description/robots/tiago_no_hand.urdf", "arm_7_link", 8),
    ("tiago_description/robots/tiago.urdf", "arm_7_link", 8),
    ("pr2_description/urdf/pr2.urdf", "r_wrist_roll_link", 8),
    ("anymal_b_simple_description/robots/anymal-kinova.urdf", "j2s6s200_link_6", 6),
    ("b1_description/urdf/b1-z1.urdf", "link06", 6),
    ("talos_data/robots/talos_reduced.urdf", "arm_right_7_link", 9),
    ("romeo_description/urdf/romeo_small.urdf", "l_wrist", 8),
]


def mimics(path):
    """{joint: (master, multiplier, offset)} from the URDF's XML."""
    out = {}
    for j in ET.parse(path).getroot().iter("joint"):
        m = j.find("mimic")
        if m is not None:
            out[j.get("name")] = (m.get("joint"), float(m.get("multiplier", 1)),
                                  float(m.get("offset", 0)))
    return out


def supports(model, link):
    """The joints from the world to the body frame of `link`."""
    frame = model.frames[model.getFrameId(link, pin.FrameType.BODY)]
    return set(model.supports[frame.parentJoint]) - {0}


def reduced(path, tip, lock=None, root=None):
    """Pinocchio's model of the arm from `root` to `tip`: every joint not on that path locked."""
    lock = lock or {}
    model = pin.buildModelFromUrdf(str(path))
    keep = set(range(1, model.njoints)) if tip is None else supports(model, tip)
    if root is not None:
        keep -= supports(model, root)
    keep -= {model.getJointId(n) for n in lock}
    value = {}
    for name in list(model.names)[1:]:
        value[name] = lock.get(name, 0.0)
    for name, (master, a, b) in mimics(path).items():
        if name in value and master in value:  # (a mimic of a missing joint is independent)
            value[name] = a * value.get(master, 0.0) + b
    q_ref = pin.neutral(model)
    for jid in range(1, model.njoints):
        j, x = model.joints[jid], value[model.names[jid]]
        if j.nq == 2:
            q_ref[j.idx_q:j.idx_q + 2] = [math.cos(x), math.sin(x)]
        elif j.nq == 1:
            q_ref[j.idx_q] = x
    locked = [jid for jid in range(1, model.njoints) if jid not in keep]
    names = [model.names[jid] for jid in sorted(keep)]
    if not locked:  # (buildReducedModel trips on files with duplicate frame names, like z1's)
        return model, names
    return pin.buildReducedModel(model, locked, q_ref), names


def flags(tip, lock=None, root=None):
    out = ["--tip", tip] if tip else []
    out += ["--root", root] if root else []
    for name, v in (lock or {}).items():
        out += ["--lock", f"{name}={v!r}"]
    return out


@pytest.mark.parametrize("file,tip,dof", ARMS, ids=[a[0].split("/")[-1][:-5] + (f"@{a[1]}" if a[1] else "") for a in ARMS])
def test_arm_matches_pinocchio(file, tip, dof):
    path = ROBOTS / file
    model, names = reduced(path, tip)
    assert model.nv == dof, (file, names)
    _, joints, chain = usde_dynamics(path, np.zeros(dof), np.zeros(dof), np.zeros(dof), *flags(tip))
    assert joints == names, (joints, names)
    if tip:
        assert chain["tip"] == tip
    compare_with(path, model, 7, *flags(tip))


def test_locks_and_a_root_move_what_they_should():
    # The Panda's fingers locked open (the mimic finger follows).
    panda = ROBOTS / "panda_description/urdf/panda.urdf"
    lock = {"panda_finger_joint1": 0.035}
    model, _ = reduced(panda, "panda_hand", lock)
    compare_with(panda, model, 3, *flags("panda_hand", lock))
    _, _, chain = usde_dynamics(panda, np.zeros(7), np.zeros(7), np.zeros(7), *flags("panda_hand", lock))
    assert chain["held"] == {"panda_finger_joint1": 0.035, "panda_finger_joint2": 0.035}

    # Tiago's shoulder joint, on the path, held at 0.7: a 7-joint arm (the lift and six joints).
    tiago = ROBOTS / "tiago_description/robots/tiago_no_hand.urdf"
    lock = {"arm_2_joint": 0.7}
    model, names = reduced(tiago, "arm_7_link", lock)
    assert model.nv == 7 and names[0] == "torso_lift_joint" and "arm_2_joint" not in names
    compare_with(tiago, model, 4, *flags("arm_7_link", lock))
    # Held at 0 instead, Pinocchio disagrees: the test can tell that the lock is applied.
    wrong, _ = reduced(tiago, "arm_7_link", {"arm_2_joint": 0.0})
    with pytest.raises(AssertionError):
        compare_with(tiago, wrong, 4, *flags("arm_7_link", lock))

    # Alex's left arm from its torso (the spine held, turned by a lock), carrying the Psyonic
    # hand (whose finger joints mimic joints the file does not have: independent, held at 0).
    alex = ROBOTS / "alex_description/urdf/alex_psyonic_hands.urdf"
    lock = {"SpineYaw": 0.4, "SpinePitch": -0.2}
    model, names = reduced(alex, "LeftGripperYawLink", lock, root="Torso")
    assert model.nv == 7 and names[0] == "LeftShoulderPitch"
    compare_with(alex, model, 5, *flags("LeftGripperYawLink", lock, "Torso"))
    _, _, chain = usde_dynamics(alex, np.zeros(7), np.zeros(7), np.zeros(7),
                                *flags("LeftGripperYawLink", lock, "Torso"))
    assert chain["root"] == "Torso"
    assert chain["held"]["SpineYaw"] == 0.4 and chain["held"]["Left_index_q2"] == 0.0


def test_every_tree_without_a_tip_names_its_candidates():
    import subprocess
    from oracle import BIN
    out = subprocess.run([BIN, "dynamics", "--urdf", str(ROBOTS / "panda_description/urdf/panda.urdf"),
                          "--q", "0"], capture_output=True, text=True)
    assert out.returncode != 0
    assert "choose the arm's tip among `panda_leftfinger`, `panda_rightfinger`" in out.stderr


@pytest.mark.parametrize("name", ["panda-hand", "ur5"])
def test_closed_loop_on_the_real_panda_and_ur5(name, tmp_path):
    """`usde run` on the shipped example scenarios, which name the package's files through
    ${EXAMPLE_ROBOT_DATA}: the USDE, knowing only M(q), tracks better than PD on every joint and
    settles within 5 mrad; the commands stay within the file's effort limits."""
    import json
    import os
    import subprocess

    import pandas as pd
    from oracle import BIN, ROOT

    env = dict(os.environ, EXAMPLE_ROBOT_DATA=str(ROBOTS))
    scenario = ROOT / "examples" / "robots" / f"{name}.toml"
    subprocess.run([BIN, "run", str(scenario), "--out", str(tmp_path)], env=env, check=True,
                   capture_output=True)
    m = json.loads((tmp_path / "metrics.json").read_text())["scenarios"][name]["controllers"]
    pd_e, usde_e = np.array(m["pd"]["rmse_e"]), np.array(m["usde"]["rmse_e"])
    assert np.all(usde_e < pd_e), (usde_e, pd_e)
    assert np.max(m["usde"]["max_abs_e_late"]) < 5e-3, m["usde"]["max_abs_e_late"]
    trace = pd.read_csv(tmp_path / name / "usde.csv")
    limits = [float(j.find("limit").get("effort")) for j in ET.parse(
        ROBOTS / ("panda_description/urdf/panda.urdf" if name == "panda-hand"
                  else "ur_description/urdf/ur5_robot.urdf")).getroot().iter("joint")
        if j.get("type") == "revolute" and j.find("mimic") is None]
    tau = trace[[f"tau{i + 1}" for i in range(len(limits))]].abs().max().to_numpy()
    assert np.all(tau <= np.array(limits)), (tau, limits)
    # Without the variable, the error names it.
    env.pop("EXAMPLE_ROBOT_DATA")
    out = subprocess.run([BIN, "run", str(scenario), "--out", str(tmp_path / "again")], env=env,
                         capture_output=True, text=True)
    assert out.returncode != 0 and "EXAMPLE_ROBOT_DATA is not set" in out.stderr
