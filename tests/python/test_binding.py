"""The Python layer made as PyO3/rust-numpy projects make theirs: arrays of any stride read where
they lie, complex input refused, an exception hierarchy, budgets and gravity checked with
messages that name them, and a tick's status spelled with the joint's name."""

import os
import pathlib

import numpy as np
import pytest

import usde

ROOT = pathlib.Path(__file__).resolve().parents[2]
PUMA = ROOT / "models" / "puma560.urdf"


def puma():
    with pytest.warns(UserWarning):
        return usde.Arm.from_urdf(PUMA)


def test_arrays_of_any_stride_equal_a_contiguous_copy():
    arm = puma()
    base = np.linspace(-0.6, 0.9, 12)
    q = base[::2]                                   # a strided view
    grid = np.stack([base[:6], base[6:]], axis=1)   # a column of a 2-D array
    rev = base[:6][::-1]                            # a reversed view
    for view in (q, grid[:, 0], grid[:, 1], rev):
        assert not view.flags["C_CONTIGUOUS"] or view.strides[0] != 8
        copy = np.ascontiguousarray(view)
        assert np.array_equal(arm.mass_matrix(view), arm.mass_matrix(copy))
        assert np.array_equal(arm.rnea(view, rev, q), arm.rnea(copy, rev.copy(), q.copy()))
    ctl = usde.Controller(arm, "mude", K=np.full(12, 1e-3)[::2])
    other = usde.Controller(arm, "mude", K=np.full(6, 1e-3))
    for _ in range(5):
        a = ctl.step(q, rev, grid[:, 1], qd_d=base[1::2])
        b = other.step(q.copy(), rev.copy(), grid[:, 1].copy(), qd_d=base[1::2].copy())
        assert np.array_equal(a, b)


def test_complex_input_is_refused_naming_the_argument():
    arm = usde.Arm.scara()
    with pytest.raises(usde.Error, match="`q`: complex values are not accepted"):
        arm.mass_matrix(np.array([0.1 + 0.5j, 0.2]))
    with pytest.raises(usde.Error, match="`qd`: complex values are not accepted"):
        arm.coriolis([0.1, 0.2], [0.3, 1j])
    with pytest.raises(usde.Error, match="`qd`: complex"):
        arm.coriolis([0.1, 0.2], [np.complex128(0.3), 0.0])
    ctl = usde.Controller(arm, "usde")
    with pytest.raises(usde.Error, match="`q_d`: complex"):
        ctl.step([0.0, 0.0], [0.0, 0.0], np.zeros(2, dtype=complex))
    # A log of arrays too: every signal, as an array or as nested lists.
    t = np.arange(50) * 1e-3
    log = {"t": t, "q": np.zeros((50, 2)), "dq": np.zeros((50, 2)), "tau": np.ones((50, 2))}
    assert usde.estimate(arm, log, "mude")["estimate"].shape == (50, 2)
    for key in ["t", "q", "dq", "tau"]:
        bad = dict(log)
        bad[key] = log[key] + 0.5j
        with pytest.raises(usde.LogError, match=f"`{key}`: complex values are not accepted"):
            usde.estimate(arm, bad, "mude")
    listed = dict(log, tau=[[1.0, 1j]] * 50)
    with pytest.raises(usde.LogError, match="`tau`: complex values are not accepted"):
        usde.estimate(arm, listed, "mude")


def test_the_exception_hierarchy(tmp_path):
    assert issubclass(usde.Error, ValueError)
    assert issubclass(usde.UrdfError, usde.Error) and issubclass(usde.ScenarioError, usde.Error)
    with pytest.raises(FileNotFoundError, match="missing.urdf"):
        usde.Arm.from_urdf(tmp_path / "missing.urdf")
    with pytest.raises(IsADirectoryError):
        usde.Arm.from_urdf(tmp_path)
    with pytest.raises(FileNotFoundError):
        usde.simulate(str(tmp_path / "nothing.toml"))
    with pytest.raises(IsADirectoryError):
        usde.simulate(tmp_path)
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/></robot>")
    with pytest.raises(usde.UrdfError, match="no moving joint"):
        usde.Arm.from_urdf(bad)
    with pytest.raises(usde.ScenarioError, match="unknown field"):
        usde.simulate({"name": "x", "nonsense": 1})
    with pytest.raises(usde.Error, match="`kind`"):
        usde.Controller(usde.Arm.scara(), "lqr")
    if os.geteuid() != 0:  # root reads any file
        locked = tmp_path / "locked.urdf"
        locked.write_text(PUMA.read_text())
        locked.chmod(0)
        with pytest.raises(PermissionError):
            usde.Arm.from_urdf(locked)


def test_budgets_and_gravity_are_checked_by_name():
    scenario = ROOT / "scenarios" / "paper-sim.toml"
    for bad in (float("nan"), 0.0, -1.0):
        with pytest.raises(usde.Error, match="`max_steps` must be a positive number"):
            usde.simulate(scenario, max_steps=bad)
        with pytest.raises(usde.Error, match="`max_samples` must be a positive number"):
            usde.sweep(scenario, {"gains.k": [0.01]}, max_samples=bad)
    with pytest.raises(usde.Error, match=r"`gravity` must be 3 finite numbers"):
        usde.Arm.from_urdf(PUMA, gravity=(0.0, float("nan"), -9.81))
    with pytest.raises(usde.Error, match=r"`gravity`: expected 3 numbers"):
        usde.Arm.from_urdf(PUMA, gravity=9.81)
    with pytest.raises(usde.Error, match=r"`gravity` needs 3 entries, got 2"):
        usde.Arm.from_urdf(PUMA, gravity=[0.0, -9.81])


def test_a_rejected_tick_names_its_joint():
    arm = puma()
    ctl = usde.Controller(arm, "mude")
    q = np.zeros(6)
    q[2] = np.nan
    ctl.step(q, np.zeros(6), np.zeros(6))
    assert ctl.status == "q of joint `joint_3` is not finite"
    assert (ctl.status_code, ctl.status_signal, ctl.status_joint) == ("not-finite", "q", 2)
    ctl.step(np.zeros(6), np.zeros(6), np.zeros(6))
    assert (ctl.status, ctl.status_code, ctl.status_joint) == ("ok", "ok", None)
    ctl = usde.Controller(arm, "usde", qd_bounds=np.full(6, 1.0))
    ctl.step(np.zeros(6), np.array([0, 0, 0, 0, 2.0, 0]), np.zeros(6))
    assert ctl.status == "|qd| of joint `joint_5` is beyond its bound"


def test_kinds_and_names_come_from_the_core():
    assert usde.KINDS == ("pd", "ndo", "usde", "mude", "gmo")
    for kind in usde.KINDS:
        assert usde.Controller(usde.Arm.scara(), kind).kind == kind
    assert usde.Arm.scara().joint_names == ["joint_1", "joint_2"]
    import usde as fresh
    assert fresh.mujoco.__name__ == "usde.mujoco"


def closed_loop(arm, ctl, target, seconds=6.0, ts=1e-3, sub=4):
    """A plant of the arm's own dynamics (its rigid bodies, rotor inertia and URDF friction,
    semi-implicit Euler) under the controller: the largest |e| over the last second, and whether
    every tick was used."""
    n = arm.dof
    q, qd = np.zeros(n), np.zeros(n)
    late, used = 0.0, True
    for tick in range(int(seconds / ts)):
        tau = ctl.step(q, qd, target, dt=ts)
        used = used and ctl.status == "ok"
        for _ in range(sub):
            qdd = np.linalg.solve(arm.mass_matrix(q), tau - arm.rnea(q, qd, np.zeros(n)) - arm.friction(qd))
            qd = qd + qdd * (ts / sub)
            q = q + qd * (ts / sub)
        if tick * ts >= seconds - 1.0:
            late = max(late, float(np.max(np.abs(q - target))))
        if not np.all(np.isfinite(q)) or np.max(np.abs(q)) > 100:
            return float("inf"), False
    return late, used


def test_the_documented_defaults_track_the_puma_and_the_panda():
    # The report: K = 5 on the Puma's 4e-5 kg m^2 wrist ran joint 6 to -826 rad while the
    # status said "ok". The default gains now scale with the arm's inertia.
    for path in ["models/puma560.urdf", "models/panda-like.urdf"]:
        with pytest.warns(UserWarning) if "puma" in path else _no_warning():
            arm = usde.Arm.from_urdf(ROOT / path)
        target = np.array([0.2 * (-1) ** j for j in range(arm.dof)])
        for kind in ["usde", "mude"]:
            late, used = closed_loop(arm, usde.Controller(arm, kind), target)
            assert used and late < 1e-2, (path, kind, late, used)


def test_gains_the_period_cannot_hold_are_refused_naming_the_joint():
    arm = puma()
    with pytest.raises(usde.Error, match=r"`K` on joint `joint_4`: .* the largest safe value there is 1\.640e0"):
        usde.Controller(arm, "usde", K=[5.0] * 6)


def test_a_runaway_is_its_own_status():
    arm = puma()
    ctl = usde.Controller(arm, "mude", on_runaway="zero")
    tau = ctl.step(np.zeros(6), np.array([0, 0, 7.0, 0, 0, 0]), np.zeros(6))
    assert (ctl.status_code, ctl.status_signal, ctl.status_joint) == ("runaway", "qd", 2)
    assert ctl.status == "runaway: |qd| of joint `joint_3` is 7.000, past its runaway limit 6.000"
    assert np.all(tau == 0.0)
    # Latched until a reset, then the next runaway is its own.
    ctl.step(np.zeros(6), np.zeros(6), np.array([0, 2.0, 0, 0, 0, 0]))
    assert (ctl.status_code, ctl.status_signal, ctl.status_joint) == ("runaway", "qd", 2)
    ctl.reset()
    ctl.step(np.zeros(6), np.zeros(6), np.array([0, 2.0, 0, 0, 0, 0]))
    assert (ctl.status_code, ctl.status_signal, ctl.status_joint) == ("runaway", "e", 1)
    off = usde.Controller(arm, "mude", error_limits=np.full(6, np.inf), velocity_limits=np.full(6, np.inf))
    off.step(np.zeros(6), np.array([0, 0, 7.0, 0, 0, 0]), np.array([0, 2.0, 0, 0, 0, 0]))
    assert off.status == "ok"


class _no_warning:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_a_run_that_diverges_is_kept_and_marked_and_the_others_run(tmp_path):
    text = (ROOT / "scenarios" / "paper-exp-sine.toml").read_text()
    text = text.replace("duration = 10.0", "duration = 3.0").replace(
        "sigma = 50.0", 'sigma = 150.0\nndo_scheme = "forward-euler"'
    )
    runs = usde.simulate(text)
    assert sorted(runs) == ["gmo", "mude", "ndo", "pd", "usde"]
    ndo = runs["ndo"]
    assert ndo.status == "diverged", ndo.status_message
    assert ndo.metrics["rmse_e"] is None
    assert 0 < ndo.status_t < 3.0 and ndo.status_joint == 0
    assert "diverged at t = " in ndo.status_message
    t = ndo.columns["t"]
    assert 0 < len(t) and t[-1] < ndo.status_t
    for name in ["pd", "usde", "mude", "gmo"]:
        r = runs[name]
        assert (r.status, r.status_message, r.status_t, r.status_joint) == ("ok", "ok", None, None)
        assert len(r.metrics["rmse_e"]) == 2 and r.columns["t"][-1] == pytest.approx(3.0)


def test_a_missing_optional_dependency_names_its_extra(monkeypatch):
    import sys

    res = usde.simulate(ROOT / "scenarios" / "paper-sim.toml")
    for module in ["pandas", "ray", "mujoco"]:
        monkeypatch.setitem(sys.modules, module, None)  # as if not installed
    with pytest.raises(ModuleNotFoundError, match=r'RunResult.to_pandas\(\) needs pandas.*pip install "usde\[pandas\]"'):
        res["usde"].to_pandas()
    with pytest.raises(ModuleNotFoundError, match=r'usde.sweep needs pandas.*"usde\[pandas\]"'):
        usde.sweep(ROOT / "scenarios" / "paper-sim.toml", {"gains.k": [0.01]})
    monkeypatch.delitem(sys.modules, "pandas")
    with pytest.raises(ModuleNotFoundError, match=r'backend="ray"\) needs ray.*"usde\[ray\]"'):
        usde.sweep(ROOT / "scenarios" / "paper-sim.toml", {"gains.k": [0.01]}, backend="ray")
    monkeypatch.delitem(sys.modules, "usde.mujoco", raising=False)
    import importlib

    with pytest.raises(ModuleNotFoundError, match=r'usde.mujoco needs mujoco.*"usde\[mujoco\]"'):
        importlib.import_module("usde.mujoco")


def test_the_extras_are_declared():
    import tomllib

    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert {"pandas", "ray", "mujoco", "all"} <= set(extras)
    from usde._extras import EXTRAS

    assert set(EXTRAS.values()) <= set(extras)


def test_a_log_is_estimated_as_the_cli_does_and_a_bad_one_is_a_log_error(tmp_path):
    import subprocess

    usde_bin = os.environ.get("USDE_BIN", str(ROOT / "target" / "release" / "usde"))
    scenario = ROOT / "scenarios" / "paper-exp-step.toml"
    subprocess.run([usde_bin, "run", str(scenario), "--full-csv", "--no-figures", "--out", str(tmp_path / "run")],
                   check=True, capture_output=True)
    log = tmp_path / "run" / "paper-exp-step" / "mude.csv"
    subprocess.run([usde_bin, "estimate", "--arm", "scara", "--log", str(log), "--estimator", "mude",
                    "--k", "0.3", "--velocity-filter", "0.002", "--out", str(tmp_path / "est")],
                   check=True, capture_output=True)
    import csv

    with open(tmp_path / "est" / "estimate.csv") as f:
        rows = list(csv.DictReader(f))
    res = usde.estimate(usde.Arm.scara(), log, "mude", k=0.3, velocity_filter=0.002)
    assert res["quantity"] == "d_hat" and res["estimate"].shape == (len(rows), 2)
    cli = np.array([[float(r["d_hat1"]), float(r["d_hat2"])] for r in rows])
    assert np.array_equal(res["estimate"], cli)
    assert res["status"] == [r["status"] for r in rows]
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.001,0,zero,0,0\n")
    with pytest.raises(usde.LogError, match="line 3"):
        usde.estimate(usde.Arm.scara(), bad, "mude", velocity_filter=0.002)
    assert issubclass(usde.LogError, usde.Error)
    with pytest.raises(FileNotFoundError):
        usde.estimate(usde.Arm.scara(), tmp_path / "none.csv", "mude")
    with pytest.raises(usde.Error, match="estimates nothing"):
        usde.estimate(usde.Arm.scara(), log, "pd")


def test_a_robots_own_layout_is_read_by_columns_a_dict_or_a_layout_file(tmp_path):
    # The log usde run writes, rewritten as a robot might (tabs, its own names numbered from 0,
    # time in ms, a motor current for the torque, no velocity), estimated three ways alike.
    import subprocess
    import pandas as pd

    usde_bin = os.environ.get("USDE_BIN", str(ROOT / "target" / "release" / "usde"))
    scenario = ROOT / "scenarios" / "paper-exp-step.toml"
    subprocess.run([usde_bin, "run", str(scenario), "--full-csv", "--no-figures", "--out", str(tmp_path / "run")],
                   check=True, capture_output=True)
    log = tmp_path / "run" / "paper-exp-step" / "mude.csv"
    arm = usde.Arm.scara()
    want = usde.estimate(arm, log, "mude", k=0.3, velocity_filter=0.002)
    frame = pd.read_csv(log)
    robot = pd.DataFrame({
        "ms": np.round(frame["t"] * 1e3, 6),
        "pos_0": frame["q_meas1"], "pos_1": frame["q_meas2"],
        "amps_0": frame["tau_applied1"] / 0.25, "amps_1": frame["tau_applied2"] / 0.25,
    })
    path = tmp_path / "robot.tsv"
    robot.to_csv(path, sep="\t", index=False, float_format="%.17g")
    spec = "t=ms, t_unit=ms, q=pos_*, tau=amps_*, tau_scale=0.25"
    layout = tmp_path / "layout.toml"
    layout.write_text('t = "ms"\nt_unit = "ms"\nq = ["pos_0", "pos_1"]\ntau = { columns = [4, 5], scale = 0.25 }\n')
    for kwargs in [dict(columns=spec),
                   dict(columns={"t": "ms", "t_unit": "ms", "q": "pos_*", "tau": "amps_*", "tau_scale": [0.25, 0.25]}),
                   dict(layout=layout)]:
        got = usde.estimate(arm, path, "mude", k=0.3, velocity_filter=0.002, **kwargs)
        scale = np.abs(want["estimate"]).max()
        assert scale > 0.1 and np.abs(got["estimate"] - want["estimate"]).max() < 1e-9 * scale, kwargs
    with pytest.raises(usde.LogError, match="unknown key `volts`"):
        usde.estimate(arm, path, "mude", velocity_filter=0.002, columns="volts=3")
    with pytest.raises(usde.LogError, match=r"the pattern `vel_\*` matches 0 columns"):
        usde.estimate(arm, path, "mude", columns=spec + ", dq=vel_*")
    with pytest.raises(ValueError, match="not both"):
        usde.estimate(arm, path, "mude", columns=spec, layout=layout)
    # A repeated timestamp is warned about with its line.
    lines = path.read_text().splitlines()
    lines.insert(11, lines[10])
    (tmp_path / "repeated.tsv").write_text("\n".join(lines) + "\n")
    with pytest.warns(UserWarning, match="line 12: .* repeats"):
        usde.estimate(arm, tmp_path / "repeated.tsv", "mude", velocity_filter=0.002, columns=spec)


JOINT_STATE_MSGDEF = """std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""


def test_a_ros2_bag_of_joint_states_is_read_as_the_csv_log(tmp_path):
    # A bag written by the MCAP project's own ROS 2 writer (zstd chunks): the arm's joints in
    # another order with a gripper joint among them, a second publisher on the topic with the
    # gripper alone (skipped), and another JointState topic; estimated from the CLI and Python
    # alike, equal to the estimate of the CSV log it was made from.
    import subprocess

    import pandas as pd
    from mcap_ros2.writer import Writer

    usde_bin = os.environ.get("USDE_BIN", str(ROOT / "target" / "release" / "usde"))
    scenario = ROOT / "scenarios" / "paper-exp-step.toml"
    subprocess.run([usde_bin, "run", str(scenario), "--full-csv", "--no-figures", "--out", str(tmp_path / "run")],
                   check=True, capture_output=True)
    log = tmp_path / "run" / "paper-exp-step" / "mude.csv"
    arm = usde.Arm.scara()
    want = usde.estimate(arm, log, "mude", k=0.3)
    frame = pd.read_csv(log)
    bag = tmp_path / "run.mcap"
    with open(bag, "wb") as f:
        writer = Writer(f)
        schema = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_MSGDEF)
        for i, row in frame.iterrows():
            ns = round(row["t"] * 1e9)
            header = {"stamp": {"sec": ns // 10**9, "nanosec": ns % 10**9}, "frame_id": ""}
            writer.write_message("/joint_states", schema, {
                "header": header, "name": ["joint_2", "gripper", "joint_1"],
                "position": [row["q_meas2"], 0.01, row["q_meas1"]],
                "velocity": [row["qd_meas2"], 0.0, row["qd_meas1"]],
                "effort": [row["tau_applied2"], 0.0, row["tau_applied1"]]}, log_time=ns, publish_time=ns)
            if i % 100 == 0:
                writer.write_message("/joint_states", schema, {
                    "header": header, "name": ["gripper"], "position": [0.01], "velocity": [0.0],
                    "effort": [0.0]}, log_time=ns, publish_time=ns)
                writer.write_message("/other/joint_states", schema, {
                    "header": header, "name": ["wheel"], "position": [0.0], "velocity": [], "effort": []},
                    log_time=ns, publish_time=ns)
        writer.finish()
    got = usde.estimate(arm, bag, "mude", k=0.3, columns="topic=/joint_states")
    scale = np.abs(want["estimate"]).max()
    assert scale > 0.1
    assert np.abs(got["estimate"] - want["estimate"]).max() < 1e-9 * scale
    assert np.abs(got["t"] - want["t"]).max() < 1e-12
    out = tmp_path / "cli"
    subprocess.run([usde_bin, "estimate", "--arm", "scara", "--log", str(bag), "--estimator", "mude", "--k", "0.3",
                    "--columns", "topic=/joint_states", "--out", str(out)], check=True, capture_output=True)
    cli = pd.read_csv(out / "estimate.csv")
    assert np.array_equal(cli[["d_hat1", "d_hat2"]].to_numpy(), got["estimate"])
    with pytest.raises(usde.LogError, match="several topics .*/joint_states, /other/joint_states"):
        usde.estimate(arm, bag, "mude")
    with pytest.raises(usde.LogError, match="no sensor_msgs/msg/JointState .* on `/nope`"):
        usde.estimate(arm, bag, "mude", columns="topic=/nope")
    with pytest.raises(usde.LogError, match="none of the .* messages on `/other/joint_states` names a joint"):
        usde.estimate(arm, bag, "mude", columns="topic=/other/joint_states")
    with pytest.raises(usde.LogError, match="bag's are its JointState fields"):
        usde.estimate(arm, bag, "mude", columns="topic=/joint_states, q=pos_*")
