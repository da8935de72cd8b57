"""MuJoCo (PyPI `mujoco`, extra `usde[mujoco]`) as an independent plant for usde's controllers.

`load(path)` reads a URDF with MuJoCo's own URDF importer, visual geometry discarded and fixed
links kept as bodies (`fusestatic="false"`), so that MuJoCo's model is the same rigid-body model
as usde's `Arm.from_urdf(path)`: tests/python/test_mujoco.py checks that MuJoCo's `mj_fullM`
and `qfrc_bias` equal usde's `M` and `C q' + G` on the shipped arms.

MuJoCo's compiler refuses an inertia that violates the triangle inequality (A + B >= C) unless
`balanceinertia` is set, which then changes that inertia: `load(path, balance_inertia=True)`
allows it, and the model then differs from usde's on that body (the warning says which).
"""

from __future__ import annotations

import os
import re
import warnings

import mujoco
import numpy as np

__all__ = ["load", "mass_matrix"]


def load(path: str | os.PathLike[str], *, balance_inertia: bool = False) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The URDF at `path` as a MuJoCo model and data (root link fixed to the world, gravity
    (0, 0, -9.81) m/s^2, joints in the URDF's order)."""
    text = open(path, encoding="utf-8").read()
    options = 'discardvisual="true" fusestatic="false"'
    if balance_inertia:
        options += ' balanceinertia="true"'
        warnings.warn(f"{path}: MuJoCo's balanceinertia may change inertias that violate the "
                      "triangle inequality; the model then differs from usde's", stacklevel=2)
    text, n = re.subn(r"(<robot\b[^>]*>)", rf"\1<mujoco><compiler {options}/></mujoco>", text, count=1)
    if n != 1:
        raise ValueError(f"{path}: no <robot> element")
    try:
        model = mujoco.MjModel.from_xml_string(text)
    except ValueError as e:
        raise ValueError(f"{path}: MuJoCo refused the model: {e}".replace("\n", " ")) from e
    return model, mujoco.MjData(model)


def mass_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's dense inertia matrix at the current state (`mj_fullM`)."""
    m = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, m)
    return m
