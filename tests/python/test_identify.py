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
import pathlib
import subprocess

import numpy as np
import pytest

pytest.importorskip("mujoco")

from oracle import BIN  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def load_example():
    import importlib.util
    spec = importlib.util.spec_from_file_location("identify_panda", ROOT / "examples" / "mujoco" / "identify_panda.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


ex = load_example()
URDF, N, ARMATURE, DAMPING, FRICTIONLOSS = ex.URDF, ex.N, ex.ARMATURE, ex.DAMPING, ex.FRICTIONLOSS

def truth_theta():
    """MuJoCo's model as usde's parameters: the URDF's bodies (`usde dynamics`), then armature,
    damping, frictionloss."""
    out = subprocess.run([BIN, "dynamics", "--urdf", str(URDF), "--q", ",".join(["0"] * N)],
                         capture_output=True, text=True, check=True)
    return np.concatenate([json.loads(out.stdout)["parameters"], ARMATURE, DAMPING, FRICTIONLOSS])


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("identify")
    # What the example's documented commands do.
    ex.record(tmp / "train.csv", seed=1, seconds=40.0)
    ex.record(tmp / "held-out.csv", seed=2, seconds=20.0)
    ex.nominal_urdf(tmp / "nominal.urdf")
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
    mj, _ = ex.umj.load(out / "identified.urdf")
    assert mj.nv == N
    for m in report["masses"]:
        assert 0.3 * m["nominal"] < m["identified"] < 3 * m["nominal"], m
    for figure in ["validation.png", "validation.svg", "identify.md"]:
        assert (out / figure).stat().st_size > 1000


def test_python_identifies_as_the_command_does(identified):
    import usde
    out, report = identified
    logs = out.parent
    ours = usde.identify(logs / "nominal.urdf", (logs / "train.csv",), validate=[str(logs / "held-out.csv")])
    assert ours["urdf"] == (out / "identified.urdf").read_text()
    for key in ["rank", "condition", "rows", "validation", "masses"]:
        assert ours[key] == report[key], key
    with pytest.raises(ValueError, match="a log is a path"):
        usde.identify(logs / "nominal.urdf", [3])
    with pytest.raises(usde.LogError, match="no-such-column"):
        usde.identify(logs / "nominal.urdf", [logs / "train.csv"], columns="tau=no-such-column*")


def load_remark5():
    import importlib.util
    import sys
    sys.path.insert(0, str(ROOT / "examples" / "mujoco"))
    spec = importlib.util.spec_from_file_location("remark5_panda", ROOT / "examples" / "mujoco" / "remark5_panda.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_remark_5_closed_the_identified_model_in_the_estimators_in_mujoco(identified):
    """The USDE and the MUDE in MuJoCo with the nominal, identified and true model (the README's
    table), and the GMO's free-motion residual through `usde.estimate` with each URDF: the
    identified file's friction and rotor inertia are taken as known with no extra step."""
    r5 = load_remark5()
    out, _ = identified
    logs = out.parent
    urdfs = {"nominal": logs / "nominal.urdf", "identified": out / "identified.urdf", "true": logs / "true.urdf"}
    r5.true_urdf(urdfs["true"])
    result = r5.study(urdfs, logs / "held-out.csv", seconds=10.0)
    r5.write(result, logs)
    print(r5.table(result))
    row = {(r["estimator"], r["model"]): r for r in result["loops"]}
    worst = {key: {m: max(r[m]) for m in ["tracking_rms", "estimation_rms", "model_error_rms"]}
             for key, r in row.items()}
    for key, w in worst.items():
        assert all(np.isfinite(v) for v in w.values()), key
        assert w["tracking_rms"] < 0.03, (key, w)  # Measured: 11 to 12 mrad, whatever the model.
    # Lemma 2 in MuJoCo: with the true M the USDE returns the filtered truth (measured 0.002 N m
    # of a 33 N m term); the identified M comes close (0.017), the nominal does not (0.20).
    usde_cost = {m: worst[("usde", m)]["model_error_rms"] for m in r5.MODELS}
    assert usde_cost["true"] < 0.01, usde_cost
    assert usde_cost["identified"] < 0.2 * usde_cost["nominal"], usde_cost
    # The MUDE estimates the external torque: 1.9 N m off with the nominal model, 0.06 with the
    # identified one (as with the true one: what is left is MuJoCo's dry friction law).
    mude_cost = {m: worst[("mude", m)]["model_error_rms"] for m in r5.MODELS}
    assert mude_cost["identified"] < 0.1 * mude_cost["nominal"], mude_cost
    assert mude_cost["identified"] < 1.5 * mude_cost["true"], mude_cost
    assert worst[("mude", "identified")]["estimation_rms"] < 0.25, worst
    # GMO in free motion: the residual is model error alone. Measured: identified / nominal 0.05
    # to 0.21 per joint, the identified model's as small as the true model's.
    g = {m: np.array(v) for m, v in result["gmo_free_motion_rms"].items()}
    ratio = g["identified"] / g["nominal"]
    print("GMO free-motion residual, identified / nominal:", ratio.round(3))
    assert np.all(np.isfinite(ratio)) and np.all(ratio < 0.3), ratio
    assert g["identified"].max() < 1.2 * g["true"].max(), g
    for name in ["remark5.md", "remark5.json", "remark5.png"]:
        assert (logs / name).stat().st_size > 500
