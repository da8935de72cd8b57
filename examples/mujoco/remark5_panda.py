"""Remark 5 closed in MuJoCo: the USDE and the MUDE run with the identified model, the wrong
nominal one and the true one, on the Panda-like arm of identify_panda.py (MuJoCo adds rotor
inertia, viscous and dry friction to the URDF's bodies), under an external torque; and the GMO's
residual in free motion with each model.

The paper's USDE needs `M` (Remark 5 names relaxing that as future work); `usde identify` gives
`M` (and the MUDE's `C`, `G` and friction) from the arm's own logs, without acceleration. Here the
three models are:

* nominal: models/panda-like.urdf with masses and inertias 20 to 40 % off and centres of mass
  moved 1 cm (identify_panda.nominal_urdf), no friction, no rotor inertia;
* identified: `usde.identify` on identify_panda's 40 s training log (its default k = 0.2 s);
* true: the URDF MuJoCo runs, with MuJoCo's armature as Drake transmissions and its damping and
  frictionloss as <dynamics damping friction> (usde reads dry friction as
  `friction tanh(q'/0.01)`, MuJoCo as a constraint: the one thing even this model gets wrong).

Every closed loop has the same gains (`K` = 10 rad/s times the true arm's `M_ii` at the zero pose,
a quarter of the default bandwidth, as the figures were first made; `eta` = 5/s; k = 0.02 s), tracks the same Fourier series at 1 kHz, and the
external torque is 5 sin(0.6 pi t) N m on joint 2, a 3 N m step at 4 s on joint 4 and
sin(pi t) N m on joint 6. Against a truth MuJoCo gives (usde.mujoco.run with the true model):
the USDE estimates the lumped `eps = M q'' + M' q' - tau` of the true `M`, the MUDE the external
torque; each error is also given against the truth passed through the estimators' own filter
(6), which Lemma 2 says an estimator with the right model returns: that error is what the model
costs, the filter's lag set apart. The GMO runs on identify_panda's held-out log (free motion: its residual is model error
alone) through `usde.estimate`, as `usde estimate --arm FILE --estimator gmo` does.

    pip install ".[mujoco]"
    python examples/mujoco/remark5_panda.py [--out out/remark5-panda] [--seconds 10]

Writes remark5.md, remark5.json and remark5.png into --out (and the logs and the three URDFs).
tests/python/test_identify.py runs `study` on the identification it checks.
"""

import argparse
import json
import math
import pathlib
import re
import sys

import mujoco
import numpy as np

import usde
import usde.mujoco as umj

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import identify_panda as ip  # noqa: E402

MODELS = ("nominal", "identified", "true")
KINDS = ("usde", "mude")
WINDOW = 1.0  # [s]: metrics from here on, after the start-up transient
PERIOD = 1e-3
K_FILTER = 0.02  # [s]
ETA = 5.0  # [1/s]


def true_urdf(path):
    """The URDF MuJoCo runs: its bodies, MuJoCo's armature as Drake transmissions (gear 1), its
    damping and frictionloss as each joint's <dynamics>."""
    text = ip.URDF.read_text()
    joints = re.findall(r'<joint name="([^"]+)" type="(?:revolute|prismatic|continuous)"', text)
    assert len(joints) == ip.N, joints
    for j, name in enumerate(joints):
        start = text.index(f'<joint name="{name}"')
        end = text.index("</joint>", start)
        text = (text[:end] + f'  <dynamics damping="{float(ip.DAMPING[j])!r}" friction="{float(ip.FRICTIONLOSS[j])!r}"/>\n  '
                + text[end:])
    text = text.replace("<robot ", '<robot xmlns:drake="http://drake.mit.edu" ', 1)
    transmissions = "".join(
        f'  <transmission name="{name}_rotor">\n    <joint name="{name}"/>\n    <actuator name="{name}_motor">\n'
        f'      <drake:rotor_inertia value="{float(ip.ARMATURE[j])!r}"/>\n      <drake:gear_ratio value="1.0"/>\n'
        "    </actuator>\n  </transmission>\n"
        for j, name in enumerate(joints))
    path.write_text(text.replace("</robot>", transmissions + "</robot>"))


def external(t):
    """The external torque [N m] MuJoCo applies (through qfrc_applied)."""
    d = np.zeros(ip.N)
    d[1] = 5.0 * math.sin(0.6 * math.pi * t)
    d[3] = 3.0 * min(max((t - 4.0) / 0.05, 0.0), 1.0)
    d[5] = 1.0 * math.sin(math.pi * t)
    return d


def closed_loop(urdf, kind, seconds, truth, gains):
    """One closed loop in MuJoCo with the controllers' model from `urdf`."""
    model, data = ip.plant()
    model.opt.timestep = PERIOD / 4
    reference = ip.fourier(3)
    data.qpos[:], data.qvel[:] = reference(0.0)[:2]
    mujoco.mj_forward(model, data)
    arm = usde.Arm.from_urdf(urdf)
    ctl = usde.Controller(arm, kind, k=K_FILTER, K=gains, eta=[ETA] * ip.N, period=PERIOD)
    r = umj.run(model, data, arm, ctl, reference, seconds, period=PERIOD, disturbance=external, truth=truth)
    if ctl.status_code != "ok":
        raise RuntimeError(f"{kind} with {urdf}: {ctl.status}")
    return r


def filtered(x, t, k):
    """The estimators' own first-order filter `1/(k s + 1)` (6) applied to the sampled truth `x`
    (exact for a signal linear over each interval, zero initial state as the estimators'):
    Lemma 2 says an estimator with the right model returns this, so the estimate's error against
    it is what the model costs, the filter's lag set apart."""
    y = np.zeros_like(x)
    for n in range(1, len(t)):
        h = t[n] - t[n - 1]
        a = math.exp(-h / k)
        # y' = (x - y)/k with x linear over [t_{n-1}, t_n]: the exact step.
        slope = (x[n] - x[n - 1]) / h
        y[n] = a * y[n - 1] + (1 - a) * x[n - 1] + slope * (h - k * (1 - a))
    return y


def rms(x, axis=0):
    return np.sqrt(np.mean(np.asarray(x) ** 2, axis=axis))


def study(urdfs, held_out, seconds=10.0):
    """Runs every estimator with every model; `urdfs` maps each of MODELS to a URDF path,
    `held_out` is a free-motion log for the GMO. Returns the figures as a dict."""
    truth = usde.Arm.from_urdf(urdfs["true"])
    gains = 10.0 * np.diag(truth.mass_matrix(np.zeros(ip.N)))
    loops, rows = {}, []
    for kind in KINDS:
        for name in MODELS:
            r = closed_loop(urdfs[name], kind, seconds, truth, gains)
            late = r["t"] >= WINDOW
            target = r["eps"] if kind == "usde" else r["dist"]
            error = r["estimate"] - target
            loops[(kind, name)] = (r, error)
            rows.append({
                "estimator": kind, "model": name,
                "tracking_rms": rms((r["q_d"] - r["q"])[late]).tolist(),
                "estimation_rms": rms(error[late]).tolist(),
                "model_error_rms": rms((r["estimate"] - filtered(target, r["t"], K_FILTER))[late]).tolist(),
                "target_rms": rms(target[late]).tolist(),
            })
    gmo = {}
    for name in MODELS:
        e = usde.estimate(usde.Arm.from_urdf(urdfs[name]), held_out, "gmo", k=K_FILTER)
        late = np.asarray(e["t"]) >= WINDOW
        gmo[name] = rms(np.asarray(e["estimate"])[late]).tolist()
    return {"loops": rows, "gmo_free_motion_rms": gmo, "seconds": seconds, "_runs": loops}


def table(result):
    """The study as Markdown: worst joint and per joint."""
    out = ["| estimator | model | tracking RMS [mrad] | estimation error RMS [N m] "
           "| against the filtered truth (Lemma 2) [N m] |", "|---|---|---|---|---|"]
    for row in result["loops"]:
        out.append(f"| {row['estimator'].upper()} | {row['model']} | {1e3 * max(row['tracking_rms']):.2f} "
                   f"| {max(row['estimation_rms']):.3f} | {max(row['model_error_rms']):.3f} |")
    out += ["", "Worst joint of each, over t >= 1 s. The truth's RMS, worst joint: "
            + ", ".join(f"{k.upper()} {max(r['target_rms']):.2f} N m" for k, r in
                        [(row["estimator"], row) for row in result["loops"] if row["model"] == "true"]) + "."]
    g = result["gmo_free_motion_rms"]
    out += ["", "GMO residual in free motion (held-out log, no contact), RMS per joint [N m]:", "",
            "| model | " + " | ".join(f"joint {j + 1}" for j in range(ip.N)) + " | worst |",
            "|---|" + "---|" * (ip.N + 1)]
    for name in MODELS:
        out.append(f"| {name} | " + " | ".join(f"{x:.3f}" for x in g[name]) + f" | {max(g[name]):.3f} |")
    ratio = np.array(g["identified"]) / np.array(g["nominal"])
    out.append("| identified / nominal | " + " | ".join(f"{x:.3f}" for x in ratio) + f" | {ratio.max():.3f} |")
    return "\n".join(out) + "\n"


def figure(result, path, joint=1):
    """Joint `joint`'s estimates against the truth, and their error against the filtered truth,
    from t = WINDOW on (the start-up transient, tens of N m, is left out, as the metrics do)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    style = {"nominal": dict(color="tab:red", lw=1.2), "identified": dict(color="tab:blue", lw=2.6),
             "true": dict(color="tab:green", lw=1.0, ls="--")}
    fig, ax = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    for i, kind in enumerate(KINDS):
        truth_name = "eps (MuJoCo, true M)" if kind == "usde" else "external torque"
        for name in MODELS:
            r, _ = result["_runs"][(kind, name)]
            late = r["t"] >= WINDOW
            target = r["eps"] if kind == "usde" else r["dist"]
            if name == "true":
                ax[i, 0].plot(r["t"][late], target[late, joint], color="black", lw=3.0, label=truth_name)
            ax[i, 0].plot(r["t"][late], r["estimate"][late, joint], label=f"{name} model", **style[name])
            model_error = r["estimate"] - filtered(target, r["t"], K_FILTER)
            ax[i, 1].plot(r["t"][late], model_error[late, joint], label=f"{name} model", **style[name])
        ax[i, 0].set_ylabel(f"{kind.upper()}, joint {joint + 1} [N m]")
        ax[i, 1].set_ylabel("estimate - filtered truth [N m]")
        ax[i, 1].axhline(0.0, color="grey", lw=0.5)
        for a in ax[i]:
            a.legend(fontsize=8, loc="upper right")
    ax[0, 0].set_title("estimate and truth")
    ax[0, 1].set_title("what the model costs (Lemma 2: zero with the right model)")
    for a in ax[1]:
        a.set_xlabel(f"t [s] (from {WINDOW:g} s: the start-up transient is left out)")
    fig.suptitle("Remark 5 in MuJoCo: the Panda-like arm with the nominal, identified and true model "
                 "(identified and true coincide)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(result, out):
    (out / "remark5.md").write_text(table(result))
    (out / "remark5.json").write_text(json.dumps({k: v for k, v in result.items() if not k.startswith("_")}, indent=1))
    figure(result, out / "remark5.png")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/remark5-panda"))
    p.add_argument("--seconds", type=float, default=10.0, help="of each closed loop")
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    ip.record(a.out / "train.csv", seed=1, seconds=40.0)
    ip.record(a.out / "held-out.csv", seed=2, seconds=20.0)
    urdfs = {name: a.out / f"{name}.urdf" for name in MODELS}
    ip.nominal_urdf(urdfs["nominal"])
    true_urdf(urdfs["true"])
    urdfs["identified"].write_text(usde.identify(urdfs["nominal"], [a.out / "train.csv"])["urdf"])
    result = study(urdfs, a.out / "held-out.csv", a.seconds)
    write(result, a.out)
    print(table(result))
    print(f"wrote {a.out}/remark5.md, remark5.json and remark5.png")


if __name__ == "__main__":
    main()
