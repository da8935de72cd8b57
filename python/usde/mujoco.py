"""MuJoCo (PyPI `mujoco`, extra `usde[mujoco]`) as an independent plant for usde's controllers.

`run(model, data, arm, controller, reference, duration)` closes the loop: every control period
the controller reads MuJoCo's `qpos`, `qvel` and computes a torque, which MuJoCo integrates,
held, over its own time steps, with whatever the MuJoCo model adds (joint `damping`,
`frictionloss`, `armature`, a disturbance through `qfrc_applied`). It records the ground truth
of what the estimators estimate, from MuJoCo's forces at each sample (see `run`).

`load(path)` reads a URDF with MuJoCo's own URDF importer, visual geometry discarded and fixed
links kept as bodies (`fusestatic="false"`), so that MuJoCo's model is the same rigid-body model
as usde's `Arm.from_urdf(path)`: tests/python/test_mujoco.py checks that MuJoCo's `mj_fullM`
and `qfrc_bias` equal usde's `M` and `C q' + G` on the shipped arms. Its meshes are found as the
3-D view finds them (`package://`, `file://`, relative; ROS_PACKAGE_PATH), so a description
package's URDF loads where it lies, with its collision meshes.

MuJoCo's compiler refuses an inertia that violates the triangle inequality (A + B >= C) unless
`balanceinertia` is set, which then changes that inertia: `load(path, balance_inertia=True)`
allows it, and the model then differs from usde's on that body (the warning says which).
"""

from __future__ import annotations

import os
import re
import warnings

import numpy as np

from ._extras import require

mujoco = require("mujoco", "usde.mujoco")

__all__ = ["load", "mass_matrix", "run", "spec"]


# The mesh formats MuJoCo decodes (not Collada's .dae).
_MESH_FORMATS = (".stl", ".obj", ".msh")


def _meshes(path: str | os.PathLike[str], text: str) -> str:
    """`text` with every `<mesh filename>` made the absolute path of the file it names, resolved
    as the 3-D view and `usde identify` resolve it (`package://` under a folder named after the
    package above the URDF, or on ROS_PACKAGE_PATH; `file://`; relative to the URDF's folder).

    MuJoCo reads a visual mesh even when it discards it, and decodes STL, OBJ and MSH only: a
    visual whose mesh cannot be found or read is left out (MuJoCo drops visuals anyway), and so
    is a collision of a format it cannot read, with a warning naming it (the body's
    `<inertial>` still gives its dynamics). A collision mesh that cannot be found is an error."""
    from ._usde import _resolve_mesh

    def element(m: re.Match[str]) -> str:
        block, kind = m.group(0), m.group(1)
        found = re.search(r"""<mesh\b[^>]*?\bfilename\s*=\s*(["'])(.*?)\1""", block, re.S)
        if found is None:
            return block
        name = found.group(2)
        resolved = _resolve_mesh(os.fspath(path), name)
        if resolved is None:
            if kind == "visual":
                return ""
            raise ValueError(
                f"{path}: collision mesh {name!r} not found (looked beside the URDF, for a folder "
                "named after its package above it, and on ROS_PACKAGE_PATH)")
        if not str(resolved).lower().endswith(_MESH_FORMATS):
            if kind == "collision":
                warnings.warn(f"{path}: collision mesh {name!r} left out: MuJoCo reads STL, OBJ "
                              "and MSH meshes only (the body's <inertial> is kept)", stacklevel=5)
            return ""
        quote = found.group(1)
        start, end = found.span(2)
        return block[:start] + str(resolved).replace(quote, "") + block[end:]

    return re.sub(r"<(visual|collision)\b.*?</\1\s*>", element, text, flags=re.S)


def _urdf(path: str | os.PathLike[str], balance_inertia: bool) -> str:
    """The URDF's text with its meshes resolved and MuJoCo's compiler options for usde's model
    (see `load`)."""
    text = _meshes(path, open(path, encoding="utf-8").read())
    # strippath: MuJoCo's URDF importer otherwise keeps a mesh's file name only.
    options = 'discardvisual="true" fusestatic="false" strippath="false"'
    if balance_inertia:
        options += ' balanceinertia="true"'
        warnings.warn(f"{path}: MuJoCo's balanceinertia may change inertias that violate the "
                      "triangle inequality; the model then differs from usde's", stacklevel=3)
    text, n = re.subn(r"(<robot\b[^>]*>)", rf"\1<mujoco><compiler {options}/></mujoco>", text, count=1)
    if n != 1:
        raise ValueError(f"{path}: no <robot> element")
    return text


def load(path: str | os.PathLike[str], *, balance_inertia: bool = False) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The URDF at `path` as a MuJoCo model and data (root link fixed to the world, gravity
    (0, 0, -9.81) m/s^2, joints in the URDF's order)."""
    try:
        model = mujoco.MjModel.from_xml_string(_urdf(path, balance_inertia))
    except ValueError as e:
        raise ValueError(f"{path}: MuJoCo refused the model: {e}".replace("\n", " ")) from e
    return model, mujoco.MjData(model)


def spec(path: str | os.PathLike[str], *, balance_inertia: bool = False) -> mujoco.MjSpec:
    """The URDF at `path` as `load` reads it, as an editable `mujoco.MjSpec`: add collision
    geometry, obstacles or options, then `.compile()`. Exact, unlike a round trip through
    `mj_saveLastXML` (which prints 6 digits)."""
    try:
        return mujoco.MjSpec.from_string(_urdf(path, balance_inertia))
    except ValueError as e:
        raise ValueError(f"{path}: MuJoCo refused the model: {e}".replace("\n", " ")) from e


def mass_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's dense inertia matrix at the current state (`mj_fullM`)."""
    m = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, m)
    return m


def run(model: mujoco.MjModel, data: mujoco.MjData, arm, controller, reference, duration: float,
        *, period: float = 1e-3, disturbance=None, truth=None) -> dict[str, np.ndarray]:
    """Closes the loop for `duration` [s] at the control `period` [s] (a whole number of MuJoCo
    time steps), from the current state of `data`.

    `arm` is the controllers' model (`usde.Arm`: the rigid bodies MuJoCo has, and whatever rotor
    inertia and friction its URDF declares as known); `reference(t)` returns
    `(q_d, qd_d, qdd_d)`; `disturbance(t)`, if given, returns a joint torque added through
    `qfrc_applied`; `truth` is the model the truth is written against (default: `arm`).

    Returns arrays over the samples: `t`, `q`, `dq`, `q_d`, `tau`, `estimate`, `qacc`, the
    external torque `dist`, and the truth `d` and `eps` against `truth`'s model
    `M q'' + C q' + G + f(q') = tau + d` (eq. 1, with its known friction `f`): with MuJoCo's own
    acceleration `qacc` at the sample, under the torque applied from it (`mj_forward`),
    `d = M qacc + C qd + G + f(qd) - tau` (`truth.rnea(q, qd, qacc) + truth.friction(qd) - tau`)
    and the USDE's lumped term `eps = d - H = M qacc + M' qd - tau` (eq. 4, with
    `H = -M' qd + C qd + G + f`). Whatever MuJoCo adds that the model lacks (its `damping`,
    `frictionloss`, an armature the URDF does not declare, the disturbance) is in `d`.
    """
    truth = arm if truth is None else truth
    steps = round(period / model.opt.timestep)
    if steps < 1 or abs(steps * model.opt.timestep - period) > 1e-12 * period:
        raise ValueError(f"`period` {period} is not a whole number of MuJoCo steps ({model.opt.timestep})")
    n = round(duration / period) + 1
    nv = model.nv
    out = {k: np.zeros((n, nv)) for k in ["q", "dq", "q_d", "tau", "estimate", "qacc", "dist", "d", "eps"]}
    out["t"] = np.zeros(n)
    no_dist = np.zeros(nv)
    for i in range(n):
        t = data.time
        q, qd = np.array(data.qpos), np.array(data.qvel)
        q_d, qd_d, qdd_d = reference(t)
        tau = controller.step(q, qd, q_d, qd_d, qdd_d, dt=period)
        dist = no_dist if disturbance is None else np.asarray(disturbance(t), dtype=float)
        data.qfrc_applied[:] = tau + dist
        mujoco.mj_forward(model, data)
        qacc = np.array(data.qacc)
        d = truth.rnea(q, qd, qacc) + truth.friction(qd) - tau
        eps = truth.mass_matrix(q) @ qacc + truth.mass_matrix_dot(q, qd) @ qd - tau
        for key, value in [("q", q), ("dq", qd), ("q_d", q_d), ("tau", tau),
                           ("estimate", controller.estimate), ("qacc", qacc), ("dist", dist),
                           ("d", d), ("eps", eps)]:
            out[key][i] = value
        out["t"][i] = t
        if i == n - 1:
            break
        for s in range(steps):
            if disturbance is not None and s > 0:
                data.qfrc_applied[:] = tau + np.asarray(disturbance(data.time), dtype=float)
            mujoco.mj_step(model, data)
    return out
