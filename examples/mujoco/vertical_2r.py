"""The estimators in MuJoCo: the vertical two-link arm (models/vertical-2r.urdf) read by MuJoCo's
URDF importer, with joint damping, dry friction (frictionloss), rotor inertia (armature) and a
disturbance through qfrc_applied that none of the controllers model; PD, NDO, USDE and MUDE
close the loop at 1 kHz on MuJoCo's 0.25 ms steps. Prints tracking RMSE and the relative
estimation error per joint, and draws the figure into out/mujoco-vertical-2r.png (the README's
copy in docs/figures is this figure, refreshed by passing --figure docs/figures/mujoco-vertical-2r.png).

    pip install ".[mujoco]" matplotlib
    python examples/mujoco/vertical_2r.py [--duration 10] [--figure PATH]
"""

import argparse
import pathlib

import numpy as np

import usde
import usde.mujoco as umj

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "models" / "vertical-2r.urdf"
# What MuJoCo has and the controllers do not (per joint).
DAMPING, FRICTIONLOSS, ARMATURE = [0.8, 0.4], [0.5, 0.3], [0.02, 0.01]
GAINS = dict(k=0.02, K=[20.0, 5.0], eta=[1.0, 1.0], sigma=50.0)


def disturbance(t):
    return np.array([0.5 * np.sin(2 * np.pi * t) + 0.3, 0.2 * np.sin(2 * np.pi * 1.5 * t)])


def reference(t):
    return (np.array([np.sin(t), 0.5 * np.sin(t)]), np.array([np.cos(t), 0.5 * np.cos(t)]),
            np.array([-np.sin(t), -0.5 * np.sin(t)]))


def simulate(kind, duration):
    model, data = umj.load(URDF)
    model.opt.timestep = 2.5e-4
    model.dof_damping[:] = DAMPING
    model.dof_frictionloss[:] = FRICTIONLOSS
    model.dof_armature[:] = ARMATURE
    arm = usde.Arm.from_urdf(URDF, gravity=tuple(model.opt.gravity))
    ctl = usde.Controller(arm, kind, period=1e-3, **GAINS)
    return umj.run(model, data, arm, ctl, reference, duration, period=1e-3, disturbance=disturbance)


def summary(runs):
    """Per controller: tracking RMSE per joint, relative RMS estimation error over [1 s, end]."""
    rows = {}
    for kind, r in runs.items():
        rmse = np.sqrt(np.mean((r["q"] - r["q_d"]) ** 2, axis=0))
        late = r["t"] >= 1.0
        truth = r["eps"] if kind == "usde" else r["d"]
        est = None
        if kind != "pd":
            err = r["estimate"][late] - truth[late]
            est = np.sqrt(np.mean(err ** 2, axis=0)) / np.sqrt(np.mean(truth[late] ** 2, axis=0))
        rows[kind] = (rmse, est)
    return rows


def figure(runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    u = runs["usde"]
    for j in range(2):
        ax[0, j].plot(u["t"], u["eps"][:, j], color="black", lw=2.2, label="MuJoCo's eps (truth)")
        ax[0, j].plot(u["t"], u["estimate"][:, j], color="tab:orange", lw=1.2, ls="--", label="USDE eps_hat")
        ax[0, j].set_title(f"joint {j + 1}: lumped term eps [N m]")
        for kind, style in [("pd", ":"), ("ndo", "-."), ("usde", "-"), ("mude", "--")]:
            r = runs[kind]
            ax[1, j].plot(r["t"], r["q"][:, j] - r["q_d"][:, j], ls=style, lw=1.4, label=kind.upper())
        ax[1, j].set_title(f"joint {j + 1}: tracking error [rad]")
        ax[1, j].set_xlabel("t [s]")
        ax[1, j].set_ylim(-0.05, 0.05)
    ax[0, 0].legend(loc="upper right", fontsize=8)
    ax[1, 0].legend(loc="upper right", fontsize=8, ncol=2)
    fig.suptitle("vertical 2R in MuJoCo: damping, dry friction, armature and a disturbance unmodelled")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--figure", type=pathlib.Path, default=pathlib.Path("out") / "mujoco-vertical-2r.png",
                   help="where the figure goes (default: out/mujoco-vertical-2r.png; the folder is made)")
    a = p.parse_args()
    runs = {kind: simulate(kind, a.duration) for kind in ["pd", "ndo", "usde", "mude"]}
    print("| controller | tracking RMSE [rad] | relative estimation error |")
    print("|---|---|---|")
    for kind, (rmse, est) in summary(runs).items():
        e = "" if est is None else ", ".join(f"{100 * x:.1f} %" for x in est)
        print(f"| {kind.upper()} | {', '.join(f'{x:.2e}' for x in rmse)} | {e} |")
    a.figure.parent.mkdir(parents=True, exist_ok=True)
    figure(runs, a.figure)
    print(f"figure: {a.figure}")


if __name__ == "__main__":
    main()
