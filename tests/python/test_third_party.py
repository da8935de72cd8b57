"""Safe on a robot it has never seen (issue 31): the README's Python quick start, changed only in
the file name and the kind, on third-party URDFs as users bring them (example-robot-data's arms
from PyPI, and an iiwa_stack-like file with a `world` link, `<dynamics damping="0.5"/>` on every
joint and a 1e-3 kg m^2 wrist), with the defaults for every kind, on each file's own rigid-body
dynamics (the plant has no friction: a published URDF's damping is a simulator hint).

And what a runaway does: the torque after it does no positive work."""

import importlib.metadata
import warnings
from pathlib import Path

import numpy as np
import pytest

import usde

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")

# (file, tip): eight third-party files.
CORPUS = [
    (ROOT / "tests/data/iiwa14-like.urdf", None),
    (ROBOTS / "ur_description/urdf/ur5_robot.urdf", None),
    (ROBOTS / "ur_description/urdf/ur10_robot.urdf", None),
    (ROBOTS / "kinova_description/robots/kinova.urdf", None),
    (ROBOTS / "z1_description/urdf/z1.urdf", None),
    (ROBOTS / "xarm_description/urdf/xarm7.urdf", None),
    (ROBOTS / "talos_data/robots/talos_left_arm.urdf", None),
    (ROBOTS / "panda_description/urdf/panda.urdf", "panda_hand"),
    (ROBOTS / "so_arm_description/urdf/so101.urdf", None),
]
KINDS = ["pd", "ndo", "usde", "mude", "gmo"]


def quick_start(arm, ctl, seconds=3.0, dt=1e-3):
    """The README's quick start: from rest, q_d = 0.2 (1 - cos t) on every joint, the plant the
    arm's own M q'' + C q' + g = tau. Returns every tick's status code, the largest tracking error
    over the last second, and the torques and velocities per tick."""
    n = arm.dof
    q, qd = np.zeros(n), np.zeros(n)
    codes, late, taus, qds = set(), 0.0, [], []
    for i in range(int(seconds / dt)):
        t = i * dt
        q_d, qd_d, qdd_d = np.full((3, n), 0.2) * [[1 - np.cos(t)], [np.sin(t)], [np.cos(t)]]
        tau = ctl.step(q, qd, q_d, qd_d, qdd_d, dt=dt)
        codes.add(ctl.status_code)
        taus.append(tau.copy())
        qds.append(qd.copy())
        if t >= seconds - 1.0:
            late = max(late, float(np.max(np.abs(q - q_d))))
        qdd = np.linalg.solve(arm.mass_matrix(q), tau - arm.coriolis(q, qd) @ qd - arm.gravity(q))
        qd = qd + qdd * dt
        q = q + qd * dt
        if not np.all(np.isfinite(q)):
            return codes | {"diverged"}, float("inf"), taus, qds
    return codes, late, taus, qds


@pytest.mark.parametrize("path,tip", CORPUS, ids=[p.name for p, _ in CORPUS])
def test_the_quick_start_tracks_on_a_third_party_urdf_with_every_kind(path, tip):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an implausible inertia, the friction left out
        arm = usde.Arm.from_urdf(path, tip=tip)
    # The default leaves a file's friction out unless `usde identify` wrote it.
    assert not np.any(arm.friction(np.ones(arm.dof)))
    for kind in KINDS:
        ctl = usde.Controller(arm, kind)
        codes, late, _, _ = quick_start(arm, ctl)
        # The USDE estimates gravity through its filter (k = 0.02 s): its error is about the
        # estimate's lag over K. At the former 10 rad/s bandwidth three light arms with heavy
        # gravity missed 0.05 rad (Z1 0.065, Talos arm 0.109, SO-101 0.075); at 40 rad/s the
        # worst is the Talos arm's 0.034 (measured 2026-12-24). The model-based kinds are exact.
        assert codes == {"ok"} and late < 0.05, (path.name, kind, codes, late, ctl.status)


def test_a_published_damping_is_left_out_and_said_so():
    path = ROOT / "tests/data/iiwa14-like.urdf"
    with pytest.warns(UserWarning, match="left out of the controllers' model"):
        arm = usde.Arm.from_urdf(path)
    assert not np.any(arm.friction(np.ones(7)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "use" says nothing at load
        used = usde.Arm.from_urdf(path, friction="use")
    assert np.allclose(used.friction(np.ones(7)), 0.5)
    with pytest.raises(usde.Error, match="friction"):
        usde.Arm.from_urdf(path, friction="sometimes")


def test_a_too_steep_friction_is_clamped_with_a_warning_or_refused():
    # Taken anyway, the iiwa file's damping of 0.5 is far beyond the wrist's K (about 1e-2):
    # the default scales it down to K and names the joint; "refuse" refuses.
    path = ROOT / "tests/data/iiwa14-like.urdf"
    arm = usde.Arm.from_urdf(path, friction="use")
    with pytest.warns(UserWarning, match=r"friction of joint `iiwa_joint_7`.*largest stable one"):
        ctl = usde.Controller(arm, "mude")
    assert any("iiwa_joint_7" in w for w in ctl.warnings)
    with pytest.raises(usde.Error, match=r"friction of joint `iiwa_joint_\d`"):
        usde.Controller(arm, "mude", friction_check="refuse")
    # The USDE compensates no friction: nothing to check.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert usde.Controller(arm, "usde").warnings == []
    # Clamped, the loop holds on the frictionless arm (before: a runaway in 27 ms); the MUDE
    # takes the rest of the model error on.
    codes, late, _, _ = quick_start(arm, ctl)
    assert codes == {"ok"} and late < 0.05, (codes, late)


def test_the_derived_gains_are_readable():
    arm = usde.Arm.from_urdf(ROOT / "models/panda-like.urdf")
    ctl = usde.Controller(arm, "mude")
    m = np.diag(arm.mass_matrix(np.zeros(arm.dof)))
    assert np.allclose(ctl.K, 40.0 * m, rtol=1e-15)
    assert ctl.k == 0.02 and np.array_equal(ctl.eta, np.ones(arm.dof))
    assert np.array_equal(usde.Controller(arm, "mude", K=np.full(7, 3.0)).K, np.full(7, 3.0))


def test_a_runaway_stops_pushing():
    # A wrist that spins up: K far too high for a 20 ms period makes the loop unstable; once
    # caught, every tick brakes (tau . qd <= 0 at every sample, zero on a blocked arm).
    arm = usde.Arm.from_urdf(ROOT / "tests/data/iiwa14-like.urdf", friction="ignore")
    m = np.diag(arm.mass_matrix(np.zeros(7)))
    ctl = usde.Controller(arm, "mude", K=0.9 * m / 1e-3)
    n, h = 7, 2e-2
    q, qd = np.zeros(n), np.zeros(n)
    caught = None
    for i in range(400):
        tau = ctl.step(q, qd, np.full(n, 0.3), dt=h)
        if ctl.status_code == "runaway":
            if caught is None:
                caught = i
                assert "past its runaway limit" in ctl.status and "iiwa_joint_" in ctl.status
            assert float(tau @ qd) <= 0.0, (i, tau, qd)
        for _ in range(40):
            qdd = np.linalg.solve(arm.mass_matrix(q), tau - arm.coriolis(q, qd) @ qd - arm.gravity(q))
            qd = qd + qdd * (h / 40)
            q = q + qd * (h / 40)
    assert caught is not None, "never caught"
    assert ctl.status_code == "runaway", "latched until reset"
    # "zero" coasts; "damp" is the default; nothing else is accepted.
    with pytest.raises(usde.Error, match="on_runaway"):
        usde.Controller(arm, "mude", on_runaway="hold")
    # A blocked arm while its reference ramps: the error runs past pi/2, and then nothing pushes.
    ctl = usde.Controller(arm, "pd")
    zero = np.zeros(n)
    for i in range(3000):
        tau = ctl.step(zero, zero, np.full(n, 1e-3 * i))
        if ctl.status_code == "runaway":
            assert np.array_equal(tau, zero), tau
    assert ctl.status_code == "runaway" and "|e|" in ctl.status
    ctl.reset()
    ctl.step(zero, zero, zero)
    assert ctl.status == "ok"


@pytest.mark.parametrize("path,tip", CORPUS, ids=[p.name for p, _ in CORPUS])
def test_each_file_loads_in_mujoco_with_its_collision_meshes(path, tip):
    """`usde.mujoco.load` finds a description package's meshes where the 3-D view finds them
    (`package://example-robot-data/...` from the installed package's folders): every collision
    mesh MuJoCo can decode is in the model, the same bodies usde reads."""
    mujoco = pytest.importorskip("mujoco")
    import re

    import usde.mujoco as um

    text = path.read_text()
    collisions = re.findall(r"<collision\b.*?</collision\s*>", text, re.S)
    meshes = [re.search(r'filename="([^"]+)"', c) for c in collisions]
    names = [m.group(1) for m in meshes if m]
    readable = [n for n in names if n.lower().endswith((".stl", ".obj"))]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model, data = um.load(path)
    left_out = [str(w.message) for w in caught if "left out" in str(w.message)]
    assert len(left_out) == len(names) - len(readable), left_out
    # One MuJoCo mesh per distinct readable collision file, each read from a real file.
    assert model.nmesh == len(set(readable)), (model.nmesh, readable)
    for i in range(model.nmesh):
        assert model.mesh_vertnum[i] > 0
    mesh_geoms = int(np.sum(model.geom_type == mujoco.mjtGeom.mjGEOM_MESH))
    assert mesh_geoms == len(readable)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = usde.Arm.from_urdf(path, tip=tip)
    assert model.nv >= arm.dof


def test_a_collision_mesh_that_cannot_be_found_is_named(tmp_path):
    import usde.mujoco as um

    pytest.importorskip("mujoco")
    text = (ROOT / "models/vertical-2r.urdf").read_text()
    text = text.replace(
        "</link>",
        '<collision><geometry><mesh filename="package://nowhere/meshes/a.stl"/></geometry></collision></link>',
        1,
    )
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    with pytest.raises(ValueError, match=r"collision mesh 'package://nowhere/meshes/a.stl' not found"):
        um.load(path)
    # A relative mesh beside the file is found (and a visual one that is missing is dropped).
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "a.stl").write_bytes(
        (ROBOTS / "so_arm_description/meshes/so101/base_motor_holder_so101_v1.stl").read_bytes())
    text = text.replace("package://nowhere/meshes/a.stl", "meshes/a.stl").replace(
        "</link>", '<visual><geometry><mesh filename="gone.dae"/></geometry></visual></link>', 1)
    path.write_text(text)
    model, _ = um.load(path)
    assert model.nmesh == 1
