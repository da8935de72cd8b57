"""A robot's logs for `usde identify`, from MuJoCo: the Panda-like arm (models/panda-like.urdf)
with rotor inertia (armature), viscous friction (damping) and dry friction (frictionloss, MuJoCo's
constraint-based Coulomb friction), tracking a five-harmonic Fourier series (as used for
identification) by computed torque at a jittering 1 kHz (0.7 to 1.3 ms, torque held, RK4 in 4
sub-steps), logged as a drive would: encoders of 2^17 counts per turn, a noisy velocity and a
noisy torque. Also writes nominal.urdf: the URDF with every mass and inertia 20 to 40 % off and
every centre of mass moved by 1 cm, as a CAD model would be, with no friction or rotor inertia.

    pip install ".[mujoco]"
    python examples/mujoco/identify_panda.py [--out out/identify-panda] [--seconds 40]
    usde identify --arm out/identify-panda/nominal.urdf --log out/identify-panda/train.csv \
        --validate out/identify-panda/held-out.csv --out out/identify-panda/identified

(tests/python/test_identify.py runs exactly this and checks the result against MuJoCo's model.)
"""

import argparse
import math
import pathlib
import re

import mujoco
import numpy as np

import usde.mujoco as umj

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "models" / "panda-like.urdf"
N = 7
ARMATURE = np.array([0.10, 0.10, 0.08, 0.08, 0.03, 0.03, 0.02])
DAMPING = np.array([1.0, 1.2, 0.8, 0.8, 0.3, 0.3, 0.2])
FRICTIONLOSS = np.array([0.8, 0.8, 0.6, 0.6, 0.3, 0.3, 0.2])
COUNTS = 2**17
OFFSET = np.array([0.0, 0.3, 0.0, -1.6, 0.0, 1.6, 0.0])


def fourier(seed, offset=OFFSET):
    """q_d(t) = offset + sum_l (a sin(l w t) - b cos(l w t)) / (l w), period 10 s (the
    Panda-like arm's pose by default; any arm's `offset`, one entry per joint)."""
    rng = np.random.default_rng(seed)
    w = 2 * math.pi / 10
    n = len(offset)
    a, b = rng.uniform(-0.35, 0.35, (2, n, 5))

    def at(t):
        q, qd, qdd = np.array(offset, dtype=float), np.zeros(n), np.zeros(n)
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




def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/identify-panda"))
    p.add_argument("--seconds", type=float, default=40.0, help="of the training log (the held-out one is half)")
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    record(a.out / "train.csv", seed=1, seconds=a.seconds)
    record(a.out / "held-out.csv", seed=2, seconds=a.seconds / 2)
    nominal_urdf(a.out / "nominal.urdf")
    print(f"wrote {a.out}/train.csv, held-out.csv and nominal.urdf")


if __name__ == "__main__":
    main()
