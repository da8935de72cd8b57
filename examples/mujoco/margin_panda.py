"""How large a margin the calibration recipe of docs/detect.md needs, measured as a new user
would use it: calibrate on one or more contact-free logs of a kind of motion, then run the
detector on other contact-free logs of the same kind, where every contact found is a false alarm.

The arm, the loop, the motion (minimum-jerk moves between random poses, with holds) and the
nuisances are collision_panda.py's: MuJoCo is the plant, the GMO's residual at k = 0.02 s is
checked against a band scheduled on |q'| and |tau| (and the plain largest-residual band), with the
model's masses 10 % off, unmodelled friction, quantized encoders, a jittering period and torque
noise ("all (mass +10%)", or `--condition`). Each log is 7 episodes (about 31 s), each from its
own random poses; three calibrate, five are held out.

    pip install ".[mujoco]"
    python examples/mujoco/margin_panda.py                          # about 10 s
    python examples/mujoco/margin_panda.py --condition "mass +20%"

Prints, per scheme, number of calibration logs and margin, the false alarms over the held-out
logs, and writes nothing.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import collision_panda as cp  # noqa: E402

import usde  # noqa: E402

EPISODES = 7  # a log of about 31 s
MARGINS = (1.5, 2.0, 2.5, 3.0)


def logs(condition, arm, model, count, seed):
    """`count` contact-free logs, each of its own random moves."""
    out = []
    for i in range(count):
        rng = np.random.default_rng(seed + 10 * i)
        p = cp.plan(model, rng, EPISODES, False)
        out.append(cp.log_of(cp.run(model, condition, arm, p, seed + 10 * i + 1)))
    return out


def study(condition_name="all (mass +10%)", calibration_logs=(1, 2, 3), held_out=5, seed=7,
          margins=MARGINS):
    """{(scheme, number of calibration logs, margin): (false alarms, held-out seconds)}."""
    condition = cp.CONDITIONS[condition_name]
    model = cp.scene()
    folder = pathlib.Path(__file__).resolve().parents[2] / "target" / "margin-panda"
    folder.mkdir(parents=True, exist_ok=True)
    nominal = (cp.scaled_urdf(folder / "nominal.urdf", condition.mass) if condition.mass != 1.0
               else cp.ip.URDF)
    arm = usde.Arm.from_urdf(nominal)
    free = logs(condition, arm, model, max(calibration_logs) + held_out, seed)
    calibrating, checking = free[:max(calibration_logs)], free[max(calibration_logs):]
    seconds = sum(float(x["t"][-1] - x["t"][0]) - cp.SETTLE for x in checking)
    out = {}
    for scheme in ("scheduled", "calibrated"):
        for m in calibration_logs:
            for margin in margins:
                options = cp.detection_options(condition, scheme, calibrating[:m])
                options["margin"] = margin
                band = usde.detect(arm, checking[0], "gmo", **options)["band"]
                scoring = {k: v for k, v in options.items()
                           if k not in ("calibrate", "scheduled", "margin")}
                alarms = sum(len(usde.detect(arm, x, "gmo", band=band, **scoring)["contacts"])
                             for x in checking)
                out[(scheme, m, margin)] = (alarms, seconds)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--condition", default="all (mass +10%)", choices=sorted(cp.CONDITIONS))
    args = parser.parse_args(argv)
    result = study(args.condition)
    print(f"{args.condition}: false alarms on held-out contact-free logs")
    print("| scheme | calibration logs | " + " | ".join(f"margin {m}" for m in MARGINS) + " |")
    print("|---|---|" + "---|" * len(MARGINS))
    for scheme in ("scheduled", "calibrated"):
        for m in (1, 2, 3):
            cells = []
            for margin in MARGINS:
                alarms, seconds = result[(scheme, m, margin)]
                cells.append(f"{alarms} in {seconds:.0f} s")
            print(f"| {scheme} | {m} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
