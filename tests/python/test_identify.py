"""`usde identify` against a truth no one wrote here: MuJoCo as the plant.

The Panda-like arm runs in MuJoCo with its URDF's bodies plus rotor inertia (`armature`),
viscous friction (`damping`) and dry friction (`frictionloss`, MuJoCo's constraint-based
Coulomb friction), tracking a five-harmonic Fourier series (as used for identification) by
computed torque at a jittering 1 kHz (0.7 to 1.3 ms, the torque held, RK4 in 4 sub-steps). The
log has quantized encoders (2^17 counts per turn), a velocity with noise and a torque with noise.
usde is given a URDF whose masses and inertias are 20 to 40 % off and whose centres of mass are
moved, no friction and no rotor inertia, and identifies the arm from `t, q, q', tau` alone.

Checked: the identified model's torque on a held-out log is far closer to MuJoCo's applied torque
than the nominal's, on every joint (the ratios are printed and in the issue's note); the base
parameters carrying the torque are recovered from MuJoCo's own model; the identified URDF loads
in Pinocchio and MuJoCo; every body is physically consistent.
"""

import json
import math
import pathlib
import re
import subprocess

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
import usde.mujoco as umj  # noqa: E402

from oracle import BIN  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "models" / "panda-like.urdf"
N = 7
ARMATURE = np.array([0.10, 0.10, 0.08, 0.08, 0.03, 0.03, 0.02])
DAMPING = np.array([1.0, 1.2, 0.8, 0.8, 0.3, 0.3, 0.2])
FRICTIONLOSS = np.array([0.8, 0.8, 0.6, 0.6, 0.3, 0.3, 0.2])
COUNTS = 2**17
OFFSET = np.array([0.0, 0.3, 0.0, -1.6, 0.0, 1.6, 0.0])


def fourier(seed):
    """q_d(t) = offset + sum_l (a sin(l w t) - b cos(l w t)) / (l w), period 10 s."""
    rng = np.random.default_rng(seed)
    w = 2 * math.pi / 10
    a, b = rng.uniform(-0.35, 0.35, (2, N, 5))

    def at(t):
        q, qd, qdd = OFFSET.copy(), np.zeros(N), np.zeros(N)
        for l in range(1, 6):
            lw = l * w
            s, c = math.sin(lw * t), math.cos(lw * t)
            q += (a[:, l - 1] * s - b[:, l - 1] * c) / lw
            qd += a[:, l - 1] * c + b[:, l - 1] * s
            qdd += lw * (-a[:, l - 1] * s + b[:, l - 1] * c)
        return q, qd, qdd

    return at


def plant():
    model, data = umj.load(URDF)
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.dof_armature[:] = ARMATURE
    model.dof_damping[:] = DAMPING
    model.dof_frictionloss[:] = FRICTIONLOSS
    return model, data


def record(path, seed, seconds):
    """Runs MuJoCo on the Fourier series `seed` and writes the log a drive would: quantized q,
    a noisy velocity, the torque applied (with noise) until the next row."""
    model, data = plant()
    reference = fourier(seed)
    rng = np.random.default_rng(seed + 10)
    data.qpos[:], data.qvel[:] = reference(0.0)[:2]
    mujoco.mj_forward(model, data)
    m = np.zeros((N, N))
    rows, t, i = [], 0.0, 0
    while t < seconds:
        q_d, qd_d, qdd_d = reference(t)
        q, qd = np.array(data.qpos), np.array(data.qvel)
        mujoco.mj_fullM(model, data, m)  # M + armature
        e, ed = q_d - q, qd_d - qd
        tau = m @ (qdd_d + 400 * e + 40 * ed) + data.qfrc_bias + DAMPING * qd
        q_enc = np.round(q / (2 * math.pi) * COUNTS) * (2 * math.pi) / COUNTS
        rows.append([t, *q_enc, *(qd + rng.normal(0, 2e-3, N)), *(tau + rng.normal(0, 0.02, N))])
        h = 1e-3 * (1 + 0.3 * math.sin(1.7 * i))
        model.opt.timestep = h / 4
        data.qfrc_applied[:] = tau
        for _ in range(4):
            mujoco.mj_step(model, data)
        t += h
        i += 1
    header = ["t"] + [f"q{j}" for j in range(1, N + 1)] + [f"dq{j}" for j in range(1, N + 1)] \
        + [f"tau{j}" for j in range(1, N + 1)]
    np.savetxt(path, np.array(rows), delimiter=",", header=",".join(header), comments="")
    return np.array(rows)


def nominal_urdf(path):
    """The URDF with every link's mass and inertia 20 to 40 % off and its centre of mass moved."""
    text = URDF.read_text()
    factors = iter([1.3, 0.7, 1.4, 0.75, 1.2, 0.6, 1.35, 0.8, 1.25, 0.65])

    def scale(match):
        f = next(factors)
        block = match.group(0)
        block = re.sub(r'<mass value="([^"]+)"', lambda m: f'<mass value="{float(m.group(1)) * f!r}"', block)
        block = re.sub(r'(i[xyz]{2})="([^"]+)"', lambda m: f'{m.group(1)}="{float(m.group(2)) * f!r}"', block)
        block = re.sub(r'<origin xyz="([^"]+)"',
                       lambda m: '<origin xyz="{}"'.format(" ".join(repr(float(x) + 0.01) for x in m.group(1).split())),
                       block)
        return block

    path.write_text(re.sub(r"<inertial>.*?</inertial>", scale, text, flags=re.S))


def truth_theta():
    """MuJoCo's model as usde's parameters: the URDF's bodies (`usde dynamics`), then armature,
    damping, frictionloss."""
    out = subprocess.run([BIN, "dynamics", "--urdf", str(URDF), "--q", ",".join(["0"] * N)],
                         capture_output=True, text=True, check=True)
    return np.concatenate([json.loads(out.stdout)["parameters"], ARMATURE, DAMPING, FRICTIONLOSS])


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("identify")
    record(tmp / "train.csv", seed=1, seconds=40.0)
    record(tmp / "held-out.csv", seed=2, seconds=20.0)
    nominal_urdf(tmp / "nominal.urdf")
    out = tmp / "out"
    run = subprocess.run([BIN, "identify", "--arm", str(tmp / "nominal.urdf"),
                          "--log", str(tmp / "train.csv"), "--validate", str(tmp / "held-out.csv"),
                          "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    print(run.stdout)
    return out, json.loads((out / "identify.json").read_text())


def test_the_identified_model_predicts_mujocos_torque_on_a_held_out_log(identified):
    _, report = identified
    v = report["validation"][0]
    assert v["held_out"]
    nominal, ident = np.array(v["rms_nominal"]), np.array(v["rms_identified"])
    ratio = ident / nominal
    print("held-out torque RMS [N m]: nominal", nominal.round(4), "identified", ident.round(4),
          "ratio", ratio.round(4))
    # Measured: 0.023 to 0.045 (k = 0.2 s, the default).
    assert np.all(np.isfinite(ratio)) and np.all(ratio < 0.1), ratio


def test_the_base_parameters_carrying_the_torque_are_mujocos(identified):
    _, report = identified
    names = [p["name"] for p in report["parameters"]]
    truth = truth_theta()
    assert len(truth) == len(names) == 13 * N
    index = {n: i for i, n in enumerate(names)}
    worst = 0.0
    for b in report["base"]:
        want = truth[index[b["lead"]]] + sum(a["coefficient"] * truth[index[a["name"]]] for a in b["absorbed"])
        if abs(want) * b["torque_share"] / max(abs(b["value"]), 1e-300) > 0.01:
            worst = max(worst, abs(b["value"] - want) / abs(want))
    # Measured: 2.3 % (MuJoCo's dry friction is a soft constraint, not usde's tanh).
    print("worst relative error of the base parameters carrying 1 % of the torque or more:", worst)
    assert np.isfinite(worst) and worst < 0.05, worst


def test_the_identified_urdf_is_physical_and_loads_in_pinocchio_and_mujoco(identified):
    out, report = identified
    import pinocchio as pin
    model = pin.buildModelFromUrdf(str(out / "identified.urdf"))
    assert model.nv == N
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        assert inertia.mass > 0
        # Pseudo-inertia positive semidefinite: principal moments obey the triangle inequality.
        moments = np.linalg.eigvalsh(inertia.inertia)
        assert moments.min() >= -1e-12 and 2 * moments.max() <= moments.sum() * (1 + 1e-9), moments
    mj, _ = umj.load(out / "identified.urdf")
    assert mj.nv == N
    for m in report["masses"]:
        assert 0.3 * m["nominal"] < m["identified"] < 3 * m["nominal"], m
    for figure in ["validation.png", "validation.svg", "identify.md"]:
        assert (out / figure).stat().st_size > 1000


def test_python_identifies_as_the_command_does(identified):
    import usde
    out, report = identified
    logs = out.parent
    ours = usde.identify(logs / "nominal.urdf", [logs / "train.csv"], validate=[logs / "held-out.csv"])
    assert ours["urdf"] == (out / "identified.urdf").read_text()
    for key in ["rank", "condition", "rows", "validation", "masses"]:
        assert ours[key] == report[key], key
    with pytest.raises(usde.LogError, match="no-such-column"):
        usde.identify(logs / "nominal.urdf", [logs / "train.csv"], columns="tau=no-such-column*")
