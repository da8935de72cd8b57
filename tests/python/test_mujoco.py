"""MuJoCo (PyPI `mujoco`) against usde: MuJoCo's own URDF importer reads the shipped arms, and its
inertia matrix (`mj_fullM`) and bias forces (`qfrc_bias` = C q' + G) equal usde's on random
states. Where MuJoCo's compiler would alter an inertia, `load` refuses unless asked."""

import pathlib

import numpy as np
import pytest

import usde
import usde.mujoco as umj

ROOT = pathlib.Path(__file__).resolve().parents[2]
ARMS = ["vertical-2r", "panda-like", "scara"]


def worst_differences(path, model, data):
    """The largest relative differences of M and C q' + G between MuJoCo and usde."""
    import mujoco
    arm = usde.Arm.from_urdf(path, gravity=tuple(model.opt.gravity))
    assert model.nv == arm.dof
    assert [model.joint(i).name for i in range(model.njnt)] == arm.joint_names
    rng = np.random.default_rng(11)
    worst_m = worst_b = 0.0
    for _ in range(50):
        q, qd = rng.uniform(-2, 2, arm.dof), rng.uniform(-2, 2, arm.dof)
        data.qpos[:], data.qvel[:] = q, qd
        mujoco.mj_forward(model, data)
        m = arm.mass_matrix(q)
        bias = arm.rnea(q, qd, np.zeros(arm.dof))
        worst_m = max(worst_m, np.abs(umj.mass_matrix(model, data) - m).max() / np.abs(m).max())
        worst_b = max(worst_b, np.abs(data.qfrc_bias - bias).max() / max(np.abs(bias).max(), 1.0))
    return worst_m, worst_b


@pytest.mark.parametrize("name", ARMS)
def test_mujoco_and_usde_have_the_same_dynamics(name):
    path = ROOT / "models" / f"{name}.urdf"
    worst_m, worst_b = worst_differences(path, *umj.load(path))
    assert np.isfinite(worst_m) and worst_m < 1e-12, worst_m
    assert np.isfinite(worst_b) and worst_b < 1e-12, worst_b


def test_the_puma_in_mujoco_needs_link_3_balanced(tmp_path):
    # The published Puma 560 link 3 moments (0.066, 0.086, 0.0125 kg m^2) violate the triangle
    # inequality, which MuJoCo's compiler enforces: it refuses the file, or with balanceinertia
    # sets the three moments to their mean. With that mean in the URDF, MuJoCo and usde agree.
    path = ROOT / "models" / "puma560.urdf"
    with pytest.raises(ValueError, match="link_3"):
        umj.load(path)
    text = path.read_text()
    published = 'ixx="0.066" ixy="0" ixz="0" iyy="0.086" iyz="0" izz="0.0125"'
    assert text.count(published) == 1
    mean = (0.066 + 0.086 + 0.0125) / 3
    balanced = tmp_path / "puma560-balanced.urdf"
    balanced.write_text(text.replace(
        published, f'ixx="{mean!r}" ixy="0" ixz="0" iyy="{mean!r}" iyz="0" izz="{mean!r}"'))
    with pytest.warns(UserWarning):
        model, data = umj.load(path, balance_inertia=True)
    assert np.allclose(model.body("link_3").inertia, mean, rtol=1e-15)
    worst_m, worst_b = worst_differences(balanced, model, data)
    assert np.isfinite(worst_m) and worst_m < 1e-12, worst_m
    assert np.isfinite(worst_b) and worst_b < 1e-12, worst_b
    # ... and the balancing does change the published arm's dynamics.
    changed_m, _ = worst_differences(path, model, data)
    assert changed_m > 1e-4, changed_m


def test_an_unrealizable_inertia_is_refused_unless_balanced(tmp_path):
    text = (ROOT / "models" / "vertical-2r.urdf").read_text()
    bad = tmp_path / "bad.urdf"
    # Break the triangle inequality on the first link: ixx + iyy < izz.
    import re
    bad.write_text(re.sub(r'<inertia ixx="[^"]*" ([^/]*)iyy="[^"]*" ([^/]*)izz="[^"]*"',
                          r'<inertia ixx="0.001" \1iyy="0.001" \2izz="1.0"', text, count=1))
    with pytest.raises(ValueError, match="MuJoCo refused"):
        umj.load(bad)
    with pytest.warns(UserWarning, match="balanceinertia"):
        model, _ = umj.load(bad, balance_inertia=True)
    assert model.nv == 2


def load_example():
    import importlib.util
    spec = importlib.util.spec_from_file_location("vertical_2r", ROOT / "examples" / "mujoco" / "vertical_2r.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_mujocos_equation_of_motion_as_run_reads_it():
    # At recorded samples, with MuJoCo's own forces: (M + A) qacc + bias = tau + dist +
    # qfrc_passive + qfrc_constraint, i.e. M qacc + C qd + G = tau + d with run's d.
    import mujoco
    ex = load_example()
    r = ex.simulate("usde", 1.0)
    model, data = umj.load(ex.URDF)
    model.opt.timestep = 2.5e-4
    model.dof_damping[:] = ex.DAMPING
    model.dof_frictionloss[:] = ex.FRICTIONLOSS
    model.dof_armature[:] = ex.ARMATURE
    arm = usde.Arm.from_urdf(ex.URDF)
    for i in [10, 333, 700, 1000]:
        data.qpos[:], data.qvel[:] = r["q"][i], r["dq"][i]
        data.qfrc_applied[:] = r["tau"][i] + ex.disturbance(r["t"][i])
        mujoco.mj_forward(model, data)
        lhs = arm.mass_matrix(r["q"][i]) @ data.qacc + data.qfrc_bias
        assert np.allclose(lhs, r["tau"][i] + r["d"][i], rtol=1e-9, atol=1e-9), i
    # Damping, dry friction and the disturbance are all in d: it is far from zero.
    assert np.all(np.sqrt(np.mean(r["d"] ** 2, axis=0)) > 0.2)


def test_the_estimators_close_the_loop_in_mujoco():
    ex = load_example()
    runs = {kind: ex.simulate(kind, 4.0) for kind in ["pd", "ndo", "usde", "mude"]}
    rows = ex.summary(runs)
    for kind in ["ndo", "usde", "mude"]:
        rmse, est = rows[kind]
        assert np.all(np.isfinite(rmse)) and np.all(rmse < 0.5 * rows["pd"][0]), (kind, rmse)
        assert np.all(est < 0.10), (kind, est)
    # The USDE, which knows only M, follows MuJoCo's lumped term within 5 %.
    assert np.all(rows["usde"][1] < 0.05), rows["usde"][1]


def test_the_example_writes_its_figure_under_out_not_over_the_docs(tmp_path, monkeypatch):
    docs = ROOT / "docs" / "figures" / "mujoco-vertical-2r.png"
    before = docs.read_bytes()
    ex = load_example()
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sys.argv", ["vertical_2r.py", "--duration", "1.5"])
    ex.main()
    assert (tmp_path / "out" / "mujoco-vertical-2r.png").stat().st_size > 10_000
    assert docs.read_bytes() == before
