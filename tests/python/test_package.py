"""The Python package `usde` (crates/python): simulate equals `usde run` bit for bit, a Python
loop of Controller.step equals the Rust sampled loop bit for bit, the arm's dynamics against
Pinocchio, and bad inputs raise with the CLI's messages. Needs `pip install .` (.ci/run does it)."""

import os
import pathlib
import subprocess
import tomllib
import warnings

import numpy as np
import pandas as pd
import pinocchio as pin
import pytest

import usde

ROOT = pathlib.Path(__file__).resolve().parents[2]
USDE_BIN = os.environ.get("USDE_BIN", str(ROOT / "target" / "release" / "usde"))
KINDS = ["pd", "ndo", "usde", "mude", "gmo"]


def test_simulate_equals_usde_run_to_the_last_bit(tmp_path):
    scenario = ROOT / "scenarios" / "paper-exp-step.toml"
    subprocess.run([USDE_BIN, "run", str(scenario), "--full-csv", "--out", str(tmp_path)], check=True,
                   capture_output=True)
    res = usde.simulate(str(scenario))
    assert sorted(res) == sorted(KINDS)
    import json
    metrics = json.loads((tmp_path / "metrics.json").read_text())["scenarios"]["paper-exp-step"]
    for kind in KINDS:
        cli = pd.read_csv(tmp_path / "paper-exp-step" / f"{kind}.csv")
        ours = res[kind].to_pandas()
        assert list(ours.columns) == list(cli.columns)
        # Bit for bit: the CSV prints each value's shortest round-trip form.
        assert np.array_equal(ours.to_numpy(), cli.to_numpy()), kind
        entry = metrics["controllers"][kind]
        assert res[kind].metrics == {k: entry[k] for k in res[kind].metrics}, kind
        assert (res[kind].status, res[kind].status_message) == (
            entry["status"], entry["status_message"]), kind


def test_a_python_loop_of_controller_step_equals_the_rust_sampled_loop():
    # paper-exp-sine with exact sensors: the loop sees the recorded state at every tick.
    spec = tomllib.loads((ROOT / "scenarios" / "paper-exp-sine.toml").read_text())
    del spec["sensor"]
    spec["duration"] = 2.0
    res = usde.simulate(spec)
    g = spec["gains"]
    period = spec["execution"]["period"]
    arm = usde.Arm.scara()
    for kind in KINDS:
        cols = res[kind].columns
        ctl = usde.Controller(arm, kind, k=g["k"], K=g["K"], eta=g["eta"], sigma=g["sigma"],
                              period=period)
        n = len(cols["t"])
        assert n == round(spec["duration"] / period) + 1
        for i in range(n):
            col = lambda name: np.array([cols[f"{name}1"][i], cols[f"{name}2"][i]])
            tau = ctl.step(col("q"), col("dq"), col("q_d"), col("dq_d"), col("ddq_d"),
                           dt=period)
            assert ctl.status == "ok"
            assert np.array_equal(tau, col("tau")), (kind, i, tau, col("tau"))
            assert np.array_equal(ctl.estimate, col("estimate")), (kind, i)


def test_hardware_semantics_from_python():
    arm = usde.Arm.scara()
    ctl = usde.Controller(arm, "usde", torque_limits=[2.0, 2.0], q_bounds=[3.0, 3.0])
    tau = ctl.step([0.5, -0.5], [0.0, 0.0], [0.0, 0.0])
    assert ctl.status == "ok" and np.all(np.abs(tau) <= 2.0)
    held = ctl.step([np.nan, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert ctl.status == "q of joint `joint_1` is not finite" and np.array_equal(held, tau)
    ctl.step([4.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert ctl.status == "|q| of joint `joint_1` is beyond its bound"
    ctl.step([0.5, -0.5], [0.0, 0.0], [0.0, 0.0], dt=-1.0)
    assert ctl.status == "dt is not a finite positive period"
    ctl.step([0.5, -0.5], [0.0, 0.0], [0.0, 0.0], dt=1.1e-3, tau_applied=[1.0, -1.0])
    assert ctl.status == "ok"
    ctl.reset()
    assert np.array_equal(ctl.estimate, [0.0, 0.0])
    diff = usde.Controller(arm, "mude", velocity_filter=0.002)
    diff.step([0.1, 0.2], None, [0.0, 0.0])
    assert diff.status == "ok"
    with pytest.raises(ValueError, match="`qd` is required"):
        ctl.step([0.1, 0.2], None, [0.0, 0.0])


def test_the_arms_dynamics_match_pinocchio():
    path = ROOT / "models" / "puma560.urdf"
    arm = usde.Arm.from_urdf(path)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    assert arm.dof == model.nv == 6
    assert arm.joint_names == [model.names[i] for i in range(1, model.njoints)]
    rng = np.random.default_rng(3)
    q, qd, qdd = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    m = pin.crba(model, data, q)
    m = np.triu(m) + np.triu(m, 1).T
    assert np.allclose(arm.mass_matrix(q), m, rtol=1e-12, atol=1e-12)
    assert np.allclose(arm.coriolis(q, qd), pin.computeCoriolisMatrix(model, data, q, qd),
                       rtol=1e-12, atol=1e-12)
    assert np.allclose(arm.gravity(q), pin.computeGeneralizedGravity(model, data, q),
                       rtol=1e-12, atol=1e-12)
    assert np.allclose(arm.rnea(q, qd, qdd), pin.rnea(model, data, q, qd, qdd),
                       rtol=1e-12, atol=1e-12)
    assert arm.chain == {"root": "base", "tip": "link_6", "held": {}}


def test_a_tree_arm_from_python_is_the_clis():
    """The Panda of example-robot-data with its hand, fingers held open: the same terms as
    `usde dynamics` with the same flags, and the chain reported alike."""
    import importlib.metadata
    import json
    import subprocess

    robots = importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots")
    path = robots / "panda_description/urdf/panda.urdf"
    arm = usde.Arm.from_urdf(path, tip="panda_hand", lock={"panda_finger_joint1": 0.03})
    assert arm.dof == 7 and arm.joint_names[-1] == "panda_joint7"
    assert arm.chain["held"] == {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03}
    q = np.linspace(-1.0, 1.0, 7)
    bin_ = os.environ.get("USDE_BIN", str(ROOT / "target" / "release" / "usde"))
    out = json.loads(subprocess.run(
        [bin_, "dynamics", "--urdf", str(path), "--tip", "panda_hand",
         "--lock", "panda_finger_joint1=0.03", "--q", ",".join(repr(float(x)) for x in q)],
        capture_output=True, text=True, check=True).stdout)
    assert np.array_equal(arm.mass_matrix(q), np.array(out["M"]))
    assert np.array_equal(arm.gravity(q), np.array(out["g"]))
    assert out["joints"] == arm.joint_names


def test_bad_inputs_raise_with_one_line_messages(tmp_path):
    arm = usde.Arm.scara()
    with pytest.raises(ValueError, match="unknown estimator"):
        usde.Controller(arm, "kalman")
    with pytest.raises(ValueError, match="`k` must be positive, got 0"):
        usde.Controller(arm, "usde", k=0.0)
    with pytest.raises(ValueError, match="`K` needs 2 entries, got 3"):
        usde.Controller(arm, "usde", K=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="`K` must be positive"):
        usde.Controller(arm, "usde", K=[1.0, -2.0])
    with pytest.raises(ValueError, match="on_reject"):
        usde.Controller(arm, "usde", on_reject="panic")
    ctl = usde.Controller(arm, "usde")
    with pytest.raises(ValueError, match="`q` needs 2 entries, got 3"):
        ctl.step([0.0, 0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(OSError):
        usde.Arm.from_urdf(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/></robot>")
    with pytest.raises(ValueError, match="no moving joint"):
        usde.Arm.from_urdf(bad)
    with pytest.raises(ValueError, match="lock: joint `ghost` does not exist"):
        usde.Arm.from_urdf(ROOT / "models" / "puma560.urdf", lock={"ghost": 0.0})
    # The Puma's published link 3 inertia breaks the triangle inequality: a warning, or an error.
    with pytest.warns(UserWarning, match="link `link_3`: inertia breaks the triangle inequality"):
        usde.Arm.from_urdf(ROOT / "models" / "puma560.urdf")
    with pytest.raises(ValueError, match="strict"):
        usde.Arm.from_urdf(ROOT / "models" / "puma560.urdf", strict=True)
    text = (ROOT / "scenarios" / "paper-sim.toml").read_text().replace("k = 0.01", "k = 0.0")
    with pytest.raises(ValueError) as e:
        usde.simulate(text)
    assert str(e.value).count("\n") == 0 and "`gains.k`: must be positive" in str(e.value)
    with pytest.raises(OSError):
        usde.simulate(str(tmp_path / "nothing.toml"))
    with pytest.raises(ValueError, match="unknown field"):
        usde.simulate({"name": "x", "nonsense": 1})
    long = (ROOT / "scenarios" / "paper-exp-sine.toml").read_text().replace(
        "duration = 10.0", "duration = 1e12")
    with pytest.raises(ValueError, match="`duration`.*budget"):
        usde.simulate(long)
    with pytest.raises(ValueError, match="budget is 1e3"):
        usde.simulate(ROOT / "scenarios" / "paper-exp-sine.toml", max_steps=1e3)


def test_help_teaches_the_arguments():
    doc = usde.Controller.__doc__
    for word in ["kind", "usde", "mude", "torque_limits", "on_reject", "velocity_filter", "[s]"]:
        assert word in doc, word
    assert (pathlib.Path(usde.__file__).parent / "__init__.pyi").exists()


ARM_LINE = 'arm = usde.Arm.from_urdf("models/panda-like.urdf")'


@pytest.mark.parametrize("arm", ['usde.Arm.from_urdf("models/panda-like.urdf")',
                                 'usde.Arm.from_urdf("models/puma560.urdf")', "usde.Arm.scara()"])
def test_the_readme_quick_start_tracks_on_the_panda_the_puma_and_the_scara(arm, monkeypatch, capsys):
    # The README's Python quick start as it is, on each arm it names: every tick used, and the
    # tracking error it prints within 0.05 rad of a 0.4 rad move.
    readme = (ROOT / "README.md").read_text()
    section = readme.split("### Python", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    assert ARM_LINE in code
    monkeypatch.chdir(ROOT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the Puma's published inertia warns
        exec(compile(code.replace(ARM_LINE, "arm = " + arm), "README.md", "exec"), {})
    status, error, unit = capsys.readouterr().out.split()
    assert status == "ok" and unit == "rad" and float(error) < 0.05, (arm, status, error)


