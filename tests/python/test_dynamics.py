"""`usde dynamics` against Pinocchio (PyPI `pin`), the independent dynamics oracle.

On every shipped URDF and on seeded random chains (random axes, origins, masses, inertias and
joint types, 1 to 10 moving joints, some fixed joints), the mass matrix M, the Christoffel
Coriolis matrix C, the gravity torque g, Mdot and the inverse-dynamics torque tau must agree with
Pinocchio's to a relative error below 1e-9: max |ours - theirs| over the magnitude of the
quantity, max |theirs|, floored at the scale the arm gives it (|M| |q'| for C and Mdot, |M| |q''|
for tau, |M| * 9.81 for g), so that a term that is zero by symmetry (C of a single joint, g of a
horizontal arm) is compared at that scale instead of at rounding noise.
"""

import math
import pathlib
import random

import numpy as np
import pinocchio as pin
import pytest

from oracle import compare_with, pinocchio_terms, relative, usde_dynamics

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "models").glob("*.urdf"))


def compare(urdf, seed):
    return compare_with(urdf, pin.buildModelFromUrdf(str(urdf)), seed)


@pytest.mark.parametrize("urdf", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_urdf_matches_pinocchio(urdf):
    compare(urdf, seed=1)


def random_rotation(rng):
    return [rng.uniform(-math.pi, math.pi) for _ in range(3)]


def random_inertia(rng):
    a = np.array([[rng.uniform(-0.3, 0.3) for _ in range(3)] for _ in range(3)])
    i = a @ a.T + np.eye(3) * 0.01
    return i


def random_chain_urdf(seed):
    """A random serial chain: 1 to 10 moving joints (revolute, continuous, prismatic, with
    arbitrary axes) and fixed joints in between, every link with a random inertial."""
    rng = random.Random(seed)
    moving = rng.randint(1, 10)
    parts = ['<?xml version="1.0"?>', f'<robot name="random-{seed}">', '  <link name="l0"/>']
    link, n_moving, k = "l0", 0, 0
    while n_moving < moving:
        k += 1
        kind = rng.choice(["revolute", "continuous", "prismatic", "revolute", "fixed"])
        if kind != "fixed":
            n_moving += 1
        child = f"l{k}"
        xyz = " ".join(repr(rng.uniform(-0.5, 0.5)) for _ in range(3))
        rpy = " ".join(repr(x) for x in random_rotation(rng))
        if rng.random() < 0.5:  # along a coordinate axis, either sign, as in most URDFs
            axis = np.zeros(3)
            axis[rng.randrange(3)] = rng.choice([-1.0, 1.0])
        else:
            axis = np.array([rng.uniform(-1, 1) for _ in range(3)])
            axis /= np.linalg.norm(axis)
        body = [f'  <joint name="j{k}" type="{kind}">',
                f'    <parent link="{link}"/>', f'    <child link="{child}"/>',
                f'    <origin xyz="{xyz}" rpy="{rpy}"/>']
        if kind != "fixed":
            body.append('    <axis xyz="{}"/>'.format(" ".join(repr(float(x)) for x in axis)))
        if kind in ("revolute", "prismatic"):
            body.append('    <limit lower="-3" upper="3" effort="10" velocity="1"/>')
        body.append("  </joint>")
        i = random_inertia(rng)
        cxyz = " ".join(repr(rng.uniform(-0.3, 0.3)) for _ in range(3))
        crpy = " ".join(repr(x) for x in random_rotation(rng))
        body += [f'  <link name="{child}">', "    <inertial>",
                 f'      <origin xyz="{cxyz}" rpy="{crpy}"/>',
                 f'      <mass value="{rng.uniform(0.2, 5.0)!r}"/>',
                 f'      <inertia ixx="{float(i[0,0])!r}" ixy="{float(i[0,1])!r}" ixz="{float(i[0,2])!r}" '
                 f'iyy="{float(i[1,1])!r}" iyz="{float(i[1,2])!r}" izz="{float(i[2,2])!r}"/>',
                 "    </inertial>", "  </link>"]
        parts += body
        link = child
    parts.append("</robot>")
    return "\n".join(parts) + "\n", moving


@pytest.mark.parametrize("seed", range(40))
def test_random_chain_matches_pinocchio(seed, tmp_path):
    text, _ = random_chain_urdf(seed)
    path = tmp_path / f"random-{seed}.urdf"
    path.write_text(text)
    compare(path, seed=seed)


def test_random_chains_cover_every_size():
    sizes = {random_chain_urdf(seed)[1] for seed in range(40)}
    assert sizes == set(range(1, 11)), sizes


def test_mdot_is_the_time_derivative_of_pinocchios_m():
    # Independent of C: central differences of Pinocchio's M along q'.
    urdf = ROOT / "models" / "panda-like.urdf"
    model = pin.buildModelFromUrdf(str(urdf))
    rng = np.random.default_rng(5)
    q, v = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
    h = 1e-6
    mp = pinocchio_terms(model, q + h * v, v, v)["M"]
    mm = pinocchio_terms(model, q - h * v, v, v)["M"]
    ours = usde_dynamics(urdf, q, v, v)[0]["Mdot"]
    assert relative(ours, (mp - mm) / (2 * h)) < 1e-7
    assert relative(ours, (mp - mm) / (2 * h)) > 0  # a real comparison, not of zeros


def test_a_urdf_rotor_inertia_is_pinocchios_armature(tmp_path):
    # A Drake <transmission> rotor inertia I with gear ratio G adds I G^2 to M's diagonal and to
    # the inverse dynamics, as Pinocchio's Model.armature does (and MuJoCo's, test_identify).
    urdf = ROOT / "models" / "puma560.urdf"
    model = pin.buildModelFromUrdf(str(urdf))
    armature = np.array([0.3, 0.2, 0.1, 0.02, 0.01, 0.005])
    blocks = "".join(
        f'<transmission name="t{j}"><joint name="{model.names[j + 1]}"/><actuator name="m{j}">'
        f'<drake:rotor_inertia value="{float(a) / 4!r}"/><drake:gear_ratio value="2"/></actuator></transmission>'
        for j, a in enumerate(armature))
    text = urdf.read_text().replace("</robot>", blocks + "</robot>").replace(
        "<robot ", '<robot xmlns:drake="http://drake.mit.edu" ', 1)
    with_rotors = tmp_path / "puma-rotors.urdf"
    with_rotors.write_text(text)
    model.armature[:] = armature
    rng = np.random.default_rng(9)
    for _ in range(3):
        q, v, a = (rng.uniform(-2, 2, 6) for _ in range(3))
        ours = usde_dynamics(with_rotors, q, v, a)[0]
        theirs = pinocchio_terms(model, q, v, a)
        assert relative(ours["M"], theirs["M"]) < 1e-12
        assert relative(ours["tau"], theirs["tau"]) < 1e-12
        plain = usde_dynamics(urdf, q, v, a)[0]
        assert np.allclose(ours["M"] - plain["M"], np.diag(armature), rtol=0, atol=1e-14)
