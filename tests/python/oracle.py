"""Shared by the dynamics tests: `usde dynamics` as a function, Pinocchio's terms at the same
state, and the relative error that compares them (see test_dynamics.py for the floors)."""

import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("USDE_BIN", str(ROOT / "target" / "release" / "usde"))
TOL = 1e-9


def usde_dynamics(urdf, q, qd, qdd, *chain):
    """`usde dynamics` at (q, qd, qdd); `chain` are extra flags (`--tip`, `--lock`, ...)."""
    out = subprocess.run(
        [BIN, "dynamics", "--urdf", str(urdf), *chain,
         "--q", ",".join(repr(float(x)) for x in q),
         "--qd", ",".join(repr(float(x)) for x in qd),
         "--qdd", ",".join(repr(float(x)) for x in qdd)],
        capture_output=True, text=True, check=True)
    result = json.loads(out.stdout)
    keys = ("M", "C", "g", "Mdot", "tau", "parameters", "Y", "Y_p", "Y_H")
    terms = {k: np.array(v) for k, v in result.items() if k in keys}
    return terms, result["joints"], result["chain"]


def configuration(model, angles):
    """Pinocchio's configuration vector for joint angles `angles` (continuous joints take cos,
    sin)."""
    q = np.zeros(model.nq)
    for jid in range(1, model.njoints):
        j = model.joints[jid]
        x = angles[j.idx_v]
        if j.nq == 2:
            q[j.idx_q:j.idx_q + 2] = [math.cos(x), math.sin(x)]
        else:
            q[j.idx_q] = x
    return q


def pinocchio_terms(model, angles, v, a):
    """Pinocchio's M, C, g, Mdot, tau at joint angles `angles`."""
    q = configuration(model, angles)
    data = model.createData()
    pin.crba(model, data, q)
    m = np.triu(data.M) + np.triu(data.M, 1).T
    c = pin.computeCoriolisMatrix(model, model.createData(), q, v).copy()
    g = pin.computeGeneralizedGravity(model, model.createData(), q).copy()
    tau = pin.rnea(model, model.createData(), q, v, a).copy()
    return {"M": m, "C": c, "g": g, "Mdot": c + c.T, "tau": tau}


def relative(ours, theirs, floor=1e-300):
    scale = max(np.abs(theirs).max(), floor)
    return np.abs(ours - theirs).max() / scale


def floors(theirs, v, a):
    m = np.abs(theirs["M"]).max()
    vmax, amax = np.abs(v).max(), np.abs(a).max()
    return {"M": m, "C": m * vmax, "Mdot": m * vmax, "g": m * 9.81, "tau": m * amax}


def compare_with(urdf, model, seed, *chain, states=3):
    """Our terms against those of the Pinocchio `model` at `states` random states; `chain` are
    extra flags for `usde dynamics`. Returns the worst relative error of each term."""
    rng = np.random.default_rng(seed)
    worst = {}
    for _ in range(states):
        q, v, a = (rng.uniform(-2, 2, model.nv) for _ in range(3))
        ours = usde_dynamics(urdf, q, v, a, *chain)[0]
        theirs = pinocchio_terms(model, q, v, a)
        floor = floors(theirs, v, a)
        for key in ("M", "C", "g", "Mdot", "tau"):
            assert ours[key].shape == theirs[key].shape, (urdf, key)
            err = relative(ours[key], theirs[key], floor[key])
            worst[key] = max(worst.get(key, 0.0), err)
    bad = {k: e for k, e in worst.items() if not e < TOL}
    assert not bad, f"{urdf.name}: relative errors above {TOL}: {bad}"
    return worst
