"""Hand guiding without a force/torque sensor, in MuJoCo: the Panda-like arm's tool follows the
admittance M_a v' + D_a v = band(F_hat) (usde.Guide, translation and rotation) under the wrench
estimated from the joint torque (usde.Controller's GMO residual, `wrench_at`), the joint reference
turned out by the damped least-squares inverse kinematics and tracked by controller (23).

A hand pushes the tool (forces and a moment through `xfrc_applied`, smooth profiles); the tool's
velocity (MuJoCo's, at the tool point) is compared with the admittance law's response to the true
push (the same law, dead band and speed limit, fed MuJoCo's force). Then nobody pushes: the tool
must stay (drift). Then the hand pushes the tool into a rigid box: the tool must come to rest
against it (stability).

    pip install ".[mujoco]"
    python examples/mujoco/hand_guiding.py --out out/hand-guiding [--model exact|identified]

Writes guiding.json and guiding.png. tests/python/test_hand_guiding.py runs it and checks the
figures against the goals (the law within 10 %, drift under 1 mm/s, at rest against the wall).
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys

import mujoco
import numpy as np

import usde

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import tool_wrench as tw  # noqa: E402

PERIOD = tw.PERIOD
GOAL = {"law_error": 0.10, "drift_mm_s": 1.0}
# [rad/s]: K = BANDWIDTH M_jj(0), 2.5 times the default (K / M_jj x period = 0.1): the wrist's
# small inertia otherwise tracks the turning tool 16 % off the law (6.9 % at this gain).
BANDWIDTH = 100.0


def profile():
    """Five pushes, one after the other: towards the base, sideways, up, a moment about the
    vertical, and back out (the arm's reach is about 15 cm further out: there the inverse
    kinematics' damping stops the tool, as it should, and the law no longer holds)."""
    z = np.zeros(3)
    return [
        tw.Push(0.5, 0.3, 0.6, np.array([-12.0, 0.0, 0.0]), z),
        tw.Push(2.2, 0.3, 0.6, np.array([0.0, 12.0, 0.0]), z),
        tw.Push(3.9, 0.3, 0.6, np.array([0.0, 0.0, 10.0]), z),
        tw.Push(5.6, 0.3, 0.6, z, np.array([0.0, 0.0, 1.2])),
        tw.Push(7.3, 0.3, 0.6, np.array([12.0, 0.0, 0.0]), z),
    ]


def run(model, robot, arm, pushes, duration, wall=None, guide_options=None, condition=tw.CONDITIONS["exact"]):
    """The guided loop for `duration` [s] under the hand's `pushes` (the plant with the joint
    friction and the encoders of `condition` when it has a drive's nuisances); with `wall` (a direction),
    the rigid box stands 3 cm from the tool that way. Returns per tick `t`, the tool's linear
    velocity `v` and angular `w` (MuJoCo's), the tool point `p`, the estimate `F_hat`, the hand
    `F`, the contact force on the tool `contact`, and the law's twist `law` (the same admittance
    fed the hand's force plus the contact's)."""
    data = mujoco.MjData(model)
    n = model.nv
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.link)
    tool_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "tool")
    tool = np.array(robot.tool)
    home = np.array(robot.home)
    data.qpos[:] = home
    data.mocap_pos[:] = tw.cp.FAR
    mujoco.mj_forward(model, data)
    if wall is not None:
        box = model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "box")]
        normal = np.asarray(wall, float) / np.linalg.norm(wall)
        data.mocap_pos[box] = tw.tool_point(data, body, tool) + normal * (tw.TOOL_RADIUS + 0.03 + tw.cp.OBSTACLES["box"][0][0])
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.column_stack([normal, *tw.orthonormal(normal)]).reshape(-1))
        data.mocap_quat[box] = quat
        mujoco.mj_forward(model, data)
    options = guide_options or {}
    saved = model.dof_damping.copy(), model.dof_frictionloss.copy()
    if condition.nuisance:
        model.dof_damping[:] = tw.ip.DAMPING[:n]
        model.dof_frictionloss[:] = tw.ip.FRICTIONLOSS[:n]
    gains = BANDWIDTH * np.diag(arm.mass_matrix(np.zeros(n)))
    ctl = usde.Controller(arm, "gmo", k=tw.K_FILTER, K=gains, eta=[tw.ETA] * n, period=PERIOD,
                          error_limits=[math.inf] * n, velocity_limits=[math.inf] * n)
    ctl.wrench_at(robot.link, robot.tool, frame="world")
    guide = usde.Guide(arm, home, robot.link, robot.tool, **options)
    law = usde.Guide(arm, home, robot.link, robot.tool, **options)
    steps = round(duration / PERIOD)
    out = {k: np.zeros((steps, 3)) for k in ("v", "w", "p", "contact")}
    out.update({k: np.zeros((steps, 6)) for k in ("F_hat", "F", "law")})
    out["t"] = np.zeros(steps)
    jp, jr = np.zeros((3, n)), np.zeros((3, n))
    for i in range(steps):
        t = data.time
        q, qd = np.array(data.qpos), np.array(data.qvel)
        if condition.nuisance:
            q = np.round(q / (2 * math.pi) * tw.ip.COUNTS) * (2 * math.pi) / tw.ip.COUNTS
        q_d, qd_d, qdd_d = guide.reference()
        tau = ctl.step(q, qd, q_d, qd_d, qdd_d, dt=PERIOD)
        if ctl.status_code != "ok":
            raise RuntimeError(f"the loop stopped at t = {t:.3f} s: {ctl.status}")
        w = ctl.wrench
        guide.step(w, PERIOD)
        p_tool = tw.tool_point(data, body, tool)
        mujoco.mj_jac(model, data, jp, jr, p_tool, body)
        out["t"][i], out["p"][i] = t, p_tool
        out["v"][i], out["w"][i] = jp @ qd, jr @ qd
        out["F_hat"][i] = np.concatenate([w["force"], w["torque"]])
        f, m = tw.push_at(pushes, t)
        cf, cm = tw.contact_wrench(model, data, tool_geom, p_tool) if data.ncon else (np.zeros(3), np.zeros(3))
        out["F"][i] = np.concatenate([f, m])
        out["contact"][i] = cf
        law.step(np.concatenate([f + cf, m + cm]), PERIOD)
        out["law"][i] = law.twist
        data.qfrc_applied[:] = tau
        for _ in range(tw.SUBSTEPS):
            tw.apply_at_tool(data, body, tool, *tw.push_at(pushes, data.time))
            mujoco.mj_step(model, data)
    model.dof_damping[:], model.dof_frictionloss[:] = saved
    return out


def figures(free, rest, wall):
    """The law's error during the pushes (RMS of |v - v_law| over the peak |v_law|, linear and
    angular), the drift with nobody pushing, and the wall's outcome."""
    pushing = np.linalg.norm(free["F"], axis=1) > 0
    law_v, law_w = free["law"][:, :3], free["law"][:, 3:]
    err_v = np.sqrt(np.mean(np.sum((free["v"] - law_v)[pushing] ** 2, 1))) / np.max(np.linalg.norm(law_v, axis=1))
    err_w = np.sqrt(np.mean(np.sum((free["w"] - law_w)[pushing] ** 2, 1))) / np.max(np.linalg.norm(law_w, axis=1))
    last = rest["t"] >= rest["t"][-1] - 2.0
    drift = np.linalg.norm(rest["p"][last][-1] - rest["p"][last][0]) / 2.0
    speed = np.max(np.linalg.norm(rest["v"][last], axis=1))
    settled = wall["t"] >= wall["t"][-1] - 1.0
    contact = np.linalg.norm(wall["contact"], axis=1)
    return {
        "law_error_linear": float(err_v), "law_error_angular": float(err_w),
        "peak_speed_m_s": float(np.max(np.linalg.norm(free["v"], axis=1))),
        "drift_mm_s": float(drift * 1e3), "rest_peak_speed_mm_s": float(speed * 1e3),
        "wall_contact_N_mean": float(np.mean(contact[settled])),
        "wall_contact_N_spread": float(np.ptp(contact[settled])),
        "wall_speed_mm_s": float(np.max(np.linalg.norm(wall["v"][settled], axis=1)) * 1e3),
        "wall_peak_contact_N": float(np.max(contact)),
    }


def plot(free, wall, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5))
    t = free["t"]
    for k, c in enumerate("xyz"):
        axes[0].plot(t, free["F"][:, k], color=f"C{k}", lw=2, alpha=0.4)
        axes[0].plot(t, free["F_hat"][:, k], color=f"C{k}", lw=1, label=f"f{c}")
        axes[1].plot(t, free["law"][:, k] * 1e3, color=f"C{k}", lw=2, alpha=0.4)
        axes[1].plot(t, free["v"][:, k] * 1e3, color=f"C{k}", lw=1, label=f"v{c}")
    axes[1].plot(t, free["law"][:, 5] * 1e3, color="C3", lw=2, alpha=0.4)
    axes[1].plot(t, free["w"][:, 2] * 1e3, color="C3", lw=1, label="wz [mrad/s]")
    axes[0].set_ylabel("force [N]\n(thick: the hand; thin: estimated)")
    axes[1].set_ylabel("tool speed [mm/s]\n(thick: the law; thin: MuJoCo)")
    axes[0].legend(ncol=3, fontsize=8), axes[1].legend(ncol=4, fontsize=8)
    axes[1].set_xlabel("time [s]")
    tw_ = wall["t"]
    axes[2].plot(tw_, np.linalg.norm(wall["F"][:, :3], axis=1), color="0.4", lw=2, label="hand |f| [N]")
    axes[2].plot(tw_, np.linalg.norm(wall["contact"], axis=1), color="C3", label="wall |f| [N]")
    axes[2].plot(tw_, np.linalg.norm(wall["v"], axis=1) * 1e3, color="C0", label="tool speed [mm/s]")
    axes[2].set_xlabel("time [s] (pushed into a rigid box 3 cm away)")
    axes[2].legend(fontsize=8)
    fig.suptitle("Hand guiding on the estimated wrench (Panda-like arm in MuJoCo, no force sensor)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/hand-guiding"))
    p.add_argument("--model", choices=("exact", "identified"), default="exact",
                   help="the controllers' model: the URDF, or identified from a 10 %% off one")
    a = p.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    robot = tw.robots()["panda"]
    condition = tw.CONDITIONS["identified, drive"] if a.model == "identified" else tw.CONDITIONS["exact"]
    arm = tw.model_for(robot, condition, a.out, 99, 30.0)
    model = tw.scene(robot)
    pushes = profile()
    free = run(model, robot, arm, pushes, 9.5, condition=condition)
    rest = run(model, robot, arm, [], 3.0, condition=condition)
    push = [tw.Push(0.3, 0.3, 5.0, np.array([20.0, 0.0, 0.0]), np.zeros(3))]
    wall = run(model, robot, arm, push, 4.0, wall=[1.0, 0.0, 0.0], condition=condition)
    result = {"model": a.model, "goal": GOAL, **figures(free, rest, wall)}
    (a.out / "guiding.json").write_text(json.dumps(result, indent=1))
    plot(free, wall, a.out / "guiding.png")
    for k, v in result.items():
        print(f"{k:24s} {v}")
    return result


if __name__ == "__main__":
    main()
