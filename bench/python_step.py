"""Cost of one Controller.step from Python (numpy arrays in, one out), on the SCARA and the
Panda-like arm: `python bench/python_step.py` after `pip install .` (BENCHMARKS.md)."""

import pathlib
import timeit

import numpy as np

import usde

ROOT = pathlib.Path(__file__).resolve().parents[1]
for name, arm in [("SCARA", usde.Arm.scara()),
                  ("Panda-like", usde.Arm.from_urdf(ROOT / "models" / "panda-like.urdf"))]:
    n = arm.dof
    q, qd, q_d = np.full(n, 0.1), np.full(n, 0.05), np.full(n, 0.3)
    zero = np.zeros(n)
    for kind in ["usde", "mude"]:
        ctl = usde.Controller(arm, kind)
        step = lambda: ctl.step(q, qd, q_d, zero, zero, dt=1e-3)
        runs = [min(timeit.repeat(step, number=20000, repeat=5)) / 20000 * 1e6 for _ in range(3)]
        print(f"{name} {kind}: {min(runs):.2f} us per ctl.step (best of 3 x 5 x 20000)")
    # The same step with Python lists (each converted item by item).
    ql, qdl, q_dl, zl = q.tolist(), qd.tolist(), q_d.tolist(), zero.tolist()
    ctl = usde.Controller(arm, "mude")
    step = lambda: ctl.step(ql, qdl, q_dl, zl, zl, dt=1e-3)
    runs = [min(timeit.repeat(step, number=20000, repeat=5)) / 20000 * 1e6 for _ in range(3)]
    print(f"{name} mude, lists: {min(runs):.2f} us per ctl.step (best of 3 x 5 x 20000)")
