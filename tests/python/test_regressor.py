"""The regressors of `usde dynamics` (SPEC section 8) against Pinocchio's.

usde identifies an arm's parameters from `(p - p_f)/k + H_f = tau_f` with `p = Y_p pi` and
`H = Y_H pi`; the regressors come from core's chain. Here, on every shipped URDF and on seeded
random chains (fixed joints merged, continuous and prismatic joints, arbitrary axes):

* `parameters` equal Pinocchio's `Inertia.toDynamicParameters()` of each joint's body;
* the torque regressor `Y(q, q', q'')` equals `computeJointTorqueRegressor` column by column;
* `Y_p pi = M q'` and `Y_H pi = g - C^T q'` with Pinocchio's own `M`, `C` and `g`.

Together with the Rust test `dY_p/dt + Y_H = Y` (crates/core/tests/chain.rs), the momentum
regressors are checked against an implementation we did not write.
"""

import pathlib

import numpy as np
import pinocchio as pin
import pytest

from oracle import configuration, pinocchio_terms, relative, usde_dynamics
from test_dynamics import random_chain_urdf

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "models").glob("*.urdf"))
TOL = 1e-9


def check(urdf, seed):
    model = pin.buildModelFromUrdf(str(urdf))
    rng = np.random.default_rng(seed)
    params = np.concatenate([model.inertias[j].toDynamicParameters()
                             for j in range(1, model.njoints)])
    for _ in range(3):
        angles, v, a = (rng.uniform(-2, 2, model.nv) for _ in range(3))
        ours = usde_dynamics(urdf, angles, v, a)[0]
        assert relative(ours["parameters"], params) < TOL, urdf.name
        q = configuration(model, angles)
        y = pin.computeJointTorqueRegressor(model, model.createData(), q, v, a)
        y = np.asarray(y).reshape(model.nv, 10 * model.nv)  # (eigenpy gives one row as 1-D)
        assert ours["Y"].shape == y.shape == (model.nv, 10 * model.nv)
        # Column by column: each parameter's own contribution.
        # (A column at rounding level, zero by symmetry in one and 1e-16 in the other, is compared
        # at a millionth of the largest.)
        scale = np.abs(y).max(axis=0, keepdims=True).clip(min=np.abs(y).max() * 1e-6)
        worst = (np.abs(ours["Y"] - y) / scale).max()
        assert worst < TOL, f"{urdf.name}: Y off by {worst} (relative, per column)"
        theirs = pinocchio_terms(model, angles, v, a)
        m = np.abs(theirs["M"]).max()
        assert relative(ours["Y_p"] @ params, theirs["M"] @ v, m * np.abs(v).max()) < TOL
        beta = theirs["g"] - theirs["C"].T @ v
        assert relative(ours["Y_H"] @ params, beta, m * 9.81) < TOL, urdf.name


@pytest.mark.parametrize("urdf", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_regressors_match_pinocchio(urdf):
    check(urdf, seed=3)


@pytest.mark.parametrize("seed", range(16))
def test_random_chain_regressors_match_pinocchio(seed, tmp_path):
    text, _ = random_chain_urdf(seed)
    path = tmp_path / f"random-{seed}.urdf"
    path.write_text(text)
    check(path, seed)


def test_a_wrong_regressor_column_is_caught():
    # The comparison can fail: one parameter's column halved, on any joint, is seen.
    urdf = ROOT / "models" / "puma560.urdf"
    model = pin.buildModelFromUrdf(str(urdf))
    angles, v, a = np.full(6, 0.3), np.full(6, 0.5), np.full(6, 0.1)
    ours = usde_dynamics(urdf, angles, v, a)[0]
    y = pin.computeJointTorqueRegressor(model, model.createData(), configuration(model, angles), v, a)
    scale = np.abs(y).max(axis=0).clip(min=np.abs(y).max() * 1e-6)
    assert (np.abs(ours["Y"] - y) / scale).max() < TOL
    for column in range(60):
        if np.abs(y[:, column]).max() < 1e-3 * np.abs(y).max():
            continue
        wrong = ours["Y"].copy()
        wrong[:, column] *= 0.5
        assert (np.abs(wrong - y) / scale).max() > TOL, column
