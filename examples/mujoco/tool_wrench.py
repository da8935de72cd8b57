"""The tool wrench without a force/torque sensor, measured against MuJoCo's truth: the arm moves
in MuJoCo at 1 kHz under usde.Controller (the GMO with controller (23)), and every tick the
controller's wrench at the tool (`Controller.wrench_at`, the damped least squares of
`usde_core::wrench` on the GMO's external torque) is compared with what MuJoCo applies there.

Pushes are forces (and, one in three, moments) put on the tool through `xfrc_applied`: slow ones
(0.5 to 3 s ramps up, a hold, as long down; 2 to 50 N in every direction) and taps (50 ms half
sines), while the arm moves. Contacts are real: a rigid box and a soft pad (MuJoCo obstacles)
pressed against a sphere at the tool; their truth is MuJoCo's contact forces at its contact
points, summed about the tool point. Conditions: the exact model; the model 10 % off (every mass
and inertia); the 10 % off model under quantized encoders, a jittering period, torque noise and
joint friction the model lacks, with that model and with the model `usde identify` finds from a
contact-free log of it. Arms: the Panda-like arm (7 joints) and example-robot-data's UR5 (6).

Sensitivity: a threshold on the estimated force's magnitude, calibrated on one push-free run of
the same motion (its largest value times MARGIN), is held against another push-free run (false
alarms) and against pushes of each force and ramp time (detection rate, delay from the push's
start to the third sample above it).

    pip install ".[mujoco]"
    python examples/mujoco/tool_wrench.py --out out/tool-wrench            # short: a minute
    python examples/mujoco/tool_wrench.py --out out/tool-wrench --full     # the figures

Then hand guiding on the estimate (hand_guiding.py, into --out/hand-guiding; the identified model
in the full form). Writes wrench.md, wrench.json, wrench.png and sensitivity.png into --out.
tests/python/test_tool_wrench.py runs the short form and checks the truth and the figures.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata
import json
import math
import pathlib
import sys
import time

import mujoco
import numpy as np

import usde
import usde.mujoco as umj

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import collision_panda as cp  # noqa: E402
import identify_panda as ip  # noqa: E402

PERIOD = 1e-3
SUBSTEPS = 2
K_FILTER = 0.02  # [s]: the GMO's filter constant (K_O = 1/k)
ETA = 10.0  # [1/s]: the position loop's corner (stiffness K eta; K the default 40 M_jj(0))
TOOL_RADIUS = 0.02  # [m]: the sphere at the tool that the obstacles touch
MARGIN = 1.25  # the detection threshold over the calibration run's largest |F_hat|
CONFIRM = 3  # samples above the threshold that confirm a push
GOAL = {"force_rms_N": 3.5, "torque_rms_Nm": 0.2, "smallest_N": 5.0, "delay_10N_ms": 50.0}


def robots_dir() -> pathlib.Path:
    return pathlib.Path(importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots"))


@dataclasses.dataclass(frozen=True)
class Robot:
    name: str
    urdf: pathlib.Path
    link: str  # the link the tool is on (a MuJoCo body of that name)
    tool: tuple  # the tool centre point in the link's frame [m]
    home: tuple  # the pose the motion is about [rad]
    amplitude: float  # of the motion [rad]


def robots() -> dict[str, Robot]:
    """The arms of the study: the Panda-like arm, and the UR5 when example-robot-data (PyPI) is
    installed."""
    out = {"panda": Robot("Panda-like (7 joints)", ip.URDF, "flange", (0.0, 0.0, 0.1),
                          tuple(ip.OFFSET), 0.15)}
    try:
        ur5 = robots_dir() / "ur_description/urdf/ur5_robot.urdf"
    except importlib.metadata.PackageNotFoundError:
        return out
    out["ur5"] = Robot("UR5 (6 joints)", ur5, "tool0", (0.0, 0.0, 0.1),
                       (0.0, -1.3, 1.6, -1.9, -1.57, 0.0), 0.15)
    return out


@dataclasses.dataclass(frozen=True)
class Condition:
    mass: float = 1.0  # the model's masses and inertias times this
    nuisance: bool = False  # quantized encoders, a jittering period, torque noise, friction
    identified: bool = False  # the model is `usde identify`'s from a contact-free log


CONDITIONS = {
    "exact": Condition(),
    "10% off": Condition(mass=1.1),
    "10% off, drive": Condition(mass=1.1, nuisance=True),
    "identified, drive": Condition(mass=1.1, nuisance=True, identified=True),
}
NOISE = 0.05  # [N m]: torque noise (standard deviation) in the drive conditions


def scene(robot: Robot) -> mujoco.MjModel:
    """The robot as usde.mujoco loads its URDF (the same rigid bodies), with a massless sphere at
    the tool and the box and the pad (collision_panda's) as mocap obstacles parked far away."""
    s = umj.spec(robot.urdf)
    g = s.body(robot.link).add_geom()
    g.name, g.type, g.size, g.pos = "tool", mujoco.mjtGeom.mjGEOM_SPHERE, [TOOL_RADIUS, 0, 0], robot.tool
    g.mass, g.contype, g.conaffinity = 0.0, 1, 2
    cp.add_obstacles(s, ("box", "pad"))
    s.option.timestep = PERIOD / SUBSTEPS
    s.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    return s.compile()


@dataclasses.dataclass
class Push:
    start: float
    rise: float  # [s]; a tap is a half sine of 2 x rise
    hold: float
    force: np.ndarray  # [N], world
    moment: np.ndarray  # [N m], world
    tap: bool = False

    @property
    def end(self) -> float:
        return self.start + (2 * self.rise if self.tap else 2 * self.rise + self.hold)

    def scale(self, t: float) -> float:
        u = t - self.start
        if u <= 0 or t >= self.end:
            return 0.0
        if self.tap:
            return math.sin(math.pi * u / (2 * self.rise))
        if u < self.rise:
            return 0.5 - 0.5 * math.cos(math.pi * u / self.rise)
        if u < self.rise + self.hold:
            return 1.0
        return 0.5 + 0.5 * math.cos(math.pi * (u - self.rise - self.hold) / self.rise)


@dataclasses.dataclass
class Press:
    """An obstacle pressed against the tool: from `start`, it moves from just clear of the tool
    along -`normal` by `depth` over `rise`, holds, and back."""
    start: float
    rise: float
    hold: float
    kind: str
    normal: np.ndarray  # from the tool towards the obstacle, world
    depth: float  # [m] past the first touch

    @property
    def end(self) -> float:
        return self.start + 2 * self.rise + self.hold


def push_at(pushes, t):
    """The force and moment of `pushes` at time t (world)."""
    f, m = np.zeros(3), np.zeros(3)
    for p in pushes:
        k = p.scale(t)
        if k:
            f, m = f + k * p.force, m + k * p.moment
    return f, m


def apply_at_tool(data, body, tool, f, m):
    """A force f at the tool point and a moment m, as `xfrc_applied` takes them: at the body's
    centre of mass, f and m + (p_tool - com) x f."""
    data.xfrc_applied[body, :3] = f
    data.xfrc_applied[body, 3:] = m + cross(tool_point(data, body, tool) - data.xipos[body], f)


def direction(rng) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def pushes(rng, count, gap=0.5, forces=(2.0, 50.0), rises=(0.5, 3.0), taps=0.25, moments=1 / 3):
    """`count` pushes one after the other, `gap` [s] apart: log-uniform force, uniform ramp,
    a share of taps and of pushes carrying a moment up to 2 N m."""
    out, t = [], 1.0
    for _ in range(count):
        f = math.exp(rng.uniform(math.log(forces[0]), math.log(forces[1])))
        tap = rng.uniform() < taps
        rise = 0.025 if tap else rng.uniform(*rises)
        m = direction(rng) * rng.uniform(0.2, 2.0) if rng.uniform() < moments else np.zeros(3)
        p = Push(t, rise, 0.0 if tap else 0.5, direction(rng) * f, m, tap)
        out.append(p)
        t = p.end + gap
    return out, t


def reference_of(robot: Robot, seed: int):
    """A slow motion about the home pose: a sum of two sines per joint (0.1 to 0.4 Hz)."""
    rng = np.random.default_rng(seed)
    home = np.array(robot.home)
    n = len(home)
    w = rng.uniform(0.6, 2.5, (2, n))
    phase = rng.uniform(0, 2 * math.pi, (2, n))
    a = robot.amplitude / 2

    def at(t):
        s = np.sin(w * t + phase)
        c = np.cos(w * t + phase)
        return home + a * s.sum(0), a * (w * c).sum(0), -a * (w * w * s).sum(0)

    return at


def still(robot: Robot):
    home = np.array(robot.home)
    z = np.zeros(len(home))
    return lambda t: (home, z, z)


def cross(a, b):
    """a x b of 3-vectors (numpy's cross is slow on one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def tool_point(data, body, tool):
    """The tool centre point `tool` of `body`, in the world."""
    return data.xpos[body] + data.xmat[body].reshape(3, 3) @ tool


def contact_wrench(model, data, tool_geom, point):
    """The contact forces on the tool sphere, summed: force [N] and moment about `point` [N m],
    in the world's axes. MuJoCo's contact frame's first axis is the normal from geom1 to geom2,
    and `mj_contactForce` gives the force geom1 puts on geom2 in that frame."""
    f6 = np.zeros(6)
    force, moment = np.zeros(3), np.zeros(3)
    for i, c in enumerate(data.contact[:data.ncon]):
        if tool_geom not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        world = c.frame.reshape(3, 3).T @ f6[:3]
        on_tool = world if c.geom2 == tool_geom else -world
        force += on_tool
        moment += cross(c.pos - point, on_tool)
    return force, moment


def run(model, robot: Robot, arm, condition: Condition, reference, duration, seed,
        pushes=(), presses=(), keep_contact_torque=False):
    """Closes the loop for `duration` [s]; returns per tick `t`, the estimate `F_hat` (force then
    moment at the tool, world) and the truth `F` (the same, the period's mean over its plant
    steps), the drive's log (`q`, `dq`, `tau` as measured) and, with `keep_contact_torque`,
    MuJoCo's contact torque on the joints and the tool Jacobian (to check the truth)."""
    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    n = model.nv
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.link)
    tool_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "tool")
    tool = np.array(robot.tool)
    mocap = {k: model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, k)] for k in ("box", "pad")}
    half = {k: cp.OBSTACLES[k][0][0] for k in ("box", "pad")}
    saved = model.dof_damping.copy(), model.dof_frictionloss.copy()
    if condition.nuisance:
        model.dof_damping[:] = ip.DAMPING[:n]
        model.dof_frictionloss[:] = ip.FRICTIONLOSS[:n]
    ctl = usde.Controller(arm, "gmo", k=K_FILTER, eta=[ETA] * n, period=PERIOD,
                          error_limits=[math.inf] * n, velocity_limits=[math.inf] * n)
    ctl.wrench_at(robot.link, robot.tool)
    rows = int(duration / (PERIOD * (0.7 if condition.nuisance else 1.0))) + 2
    out = {k: np.zeros((rows, 6)) for k in ("F_hat", "F")}
    out.update({k: np.zeros((rows, n)) for k in ("q", "dq", "tau", "contact_torque")})
    out["jacobian"] = np.zeros((rows, 6, n)) if keep_contact_torque else None
    out["t"] = np.zeros(rows)
    data.qpos[:] = reference(0.0)[0]
    data.mocap_pos[:] = cp.FAR
    mujoco.mj_forward(model, data)
    pushes, presses = sorted(pushes, key=lambda p: p.start), list(presses)
    anchor = {}
    i, t, last = 0, 0.0, None
    jp, jr = np.zeros((3, n)), np.zeros((3, n))
    while t < duration and i < rows:
        q, qd = np.array(data.qpos), np.array(data.qvel)
        if condition.nuisance:
            q = np.round(q / (2 * math.pi) * ip.COUNTS) * (2 * math.pi) / ip.COUNTS
        q_d, qd_d, qdd_d = reference(t)
        tau = ctl.step(q, qd, q_d, qd_d, qdd_d, dt=last)
        if ctl.status_code != "ok":
            raise RuntimeError(f"the loop stopped at t = {t:.3f} s: {ctl.status}")
        w = ctl.wrench
        out["t"][i], out["q"][i], out["dq"][i] = t, q, qd
        out["tau"][i] = tau + rng.normal(0, NOISE, n) if condition.nuisance else tau
        out["F_hat"][i] = np.concatenate([w["force"], w["torque"]])
        h = PERIOD * (1 + 0.3 * math.sin(1.7 * i)) if condition.nuisance else PERIOD
        model.opt.timestep = h / SUBSTEPS
        data.qfrc_applied[:] = tau
        truth = np.zeros(6)
        for s in range(SUBSTEPS):
            now = data.time
            p_tool = tool_point(data, body, tool)
            while pushes and pushes[0].end <= now:
                pushes.pop(0)
            f, m = push_at(pushes[:2], now)
            apply_at_tool(data, body, tool, f, m)
            for pr in presses:
                kind = pr.kind
                if pr.start <= now < pr.end:
                    if kind not in anchor:
                        anchor[kind] = p_tool + pr.normal * (TOOL_RADIUS + half[kind])
                    u = now - pr.start
                    x = min(u / pr.rise, 1.0, max((pr.end - now) / pr.rise, 0.0))
                    depth = pr.depth * (0.5 - 0.5 * math.cos(math.pi * x))
                    data.mocap_pos[mocap[kind]] = anchor[kind] - pr.normal * (depth - 0.002)
                    rot = np.column_stack([pr.normal, *orthonormal(pr.normal)])
                    quat = np.zeros(4)
                    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
                    data.mocap_quat[mocap[kind]] = quat
                elif now >= pr.end and kind in anchor:
                    data.mocap_pos[mocap[kind]] = cp.FAR
                    del anchor[kind]
            mujoco.mj_step(model, data)
            # The push applied over this step, and the contacts at its end.
            truth[:3] += f
            truth[3:] += m
            if data.ncon:
                cf, cm = contact_wrench(model, data, tool_geom, tool_point(data, body, tool))
                truth[:3] += cf
                truth[3:] += cm
            if keep_contact_torque and data.ncon:
                joints = cp.contact_torque(model, data)
                if joints is not None:
                    out["contact_torque"][i] += joints
        out["F"][i] = truth / SUBSTEPS
        out["contact_torque"][i] /= SUBSTEPS
        if keep_contact_torque:
            mujoco.mj_jac(model, data, jp, jr, tool_point(data, body, tool), body)
            out["jacobian"][i] = np.vstack([jp, jr])
        t += h
        last = h
        i += 1
    model.dof_damping[:], model.dof_frictionloss[:] = saved
    model.opt.timestep = PERIOD / SUBSTEPS
    data.xfrc_applied[:] = 0
    return {k: (v[:i] if v is not None else None) for k, v in out.items()}


def orthonormal(x):
    a = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(a, x)
    y /= np.linalg.norm(y)
    return y, np.cross(x, y)


def presses_of(rng, start, count, gap=0.6):
    out, t = [], start
    for k in range(count):
        kind = ("box", "pad")[k % 2]
        n = direction(rng)
        n[2] = -abs(n[2]) * 0.5  # from below and the sides: the arm presses down on it less
        n /= np.linalg.norm(n)
        rise = rng.uniform(0.5, 1.5)
        p = Press(t, rise, 0.5, kind, n, rng.uniform(0.0005, 0.003) if kind == "box" else rng.uniform(0.005, 0.015))
        out.append(p)
        t = p.end + gap
    return out, t


def model_for(robot, condition, folder, seed, identification_s):
    """The controllers' model for a condition: the URDF, scaled, or identified from a
    contact-free exciting log of the scaled one under the condition's drive."""
    folder.mkdir(parents=True, exist_ok=True)
    nominal = robot.urdf if condition.mass == 1.0 else cp.scaled_urdf(
        folder / f"{robot_key(robot)}-nominal.urdf", condition.mass, robot.urdf)
    if not condition.identified:
        return usde.Arm.from_urdf(nominal)
    model = scene(robot)
    excite = ip.fourier(seed, np.array(robot.home))
    r = run(model, robot, usde.Arm.from_urdf(nominal), condition, excite, identification_s, seed)
    n = model.nv
    path = folder / f"{robot_key(robot)}-identification.csv"
    header = ["t"] + [f"q{j}" for j in range(1, n + 1)] + [f"dq{j}" for j in range(1, n + 1)] \
        + [f"tau{j}" for j in range(1, n + 1)]
    np.savetxt(path, np.hstack([r["t"][:, None], r["q"], r["dq"], r["tau"]]), delimiter=",",
               header=",".join(header), comments="")
    identified = folder / f"{robot_key(robot)}-identified.urdf"
    identified.write_text(usde.identify(nominal, [path])["urdf"])
    return usde.Arm.from_urdf(identified)


def robot_key(robot):
    return next(k for k, v in robots().items() if v.name == robot.name)


def errors(r, windows, settle=0.0):
    """RMS of |F_hat - F| (force, N) and of the moment's (N m) over the samples inside
    `windows` (start, end), and the norm of their mean (the bias)."""
    t = r["t"]
    inside = np.zeros(len(t), bool)
    for a, b in windows:
        inside |= (t >= a + settle) & (t < b)
    e = (r["F_hat"] - r["F"])[inside]
    if not len(e):
        return None
    return {
        "samples": int(inside.sum()),
        "force_rms_N": float(np.sqrt(np.mean(np.sum(e[:, :3] ** 2, 1)))),
        "torque_rms_Nm": float(np.sqrt(np.mean(np.sum(e[:, 3:] ** 2, 1)))),
        "force_bias_N": float(np.linalg.norm(e[:, :3].mean(0))),
        "torque_bias_Nm": float(np.linalg.norm(e[:, 3:].mean(0))),
        "force_peak_N": float(np.max(np.linalg.norm(e[:, :3], axis=1))),
    }


@dataclasses.dataclass(frozen=True)
class Size:
    pushes: int
    presses: int
    free: float  # [s] of push-free motion for each of calibration and false alarms
    per_cell: int  # pushes per force and ramp in the sensitivity grid
    identification: float  # [s]
    forces: tuple
    ramps: tuple


SHORT = Size(pushes=6, presses=2, free=10.0, per_cell=1, identification=20.0,
             forces=(3.0, 10.0), ramps=(0.05, 1.0))
FULL = Size(pushes=60, presses=12, free=3600.0, per_cell=100, identification=60.0,
            forces=(2.0, 3.0, 5.0, 7.0, 10.0, 20.0), ramps=(0.05, 0.5, 1.0, 3.0))


def accuracy(robot, condition, arm, size, seed):
    """Pushes while moving, then presses while holding still: the error per kind."""
    model = scene(robot)
    rng = np.random.default_rng(seed)
    schedule, duration = pushes(rng, size.pushes)
    r = run(model, robot, arm, condition, reference_of(robot, seed), duration, seed + 1, pushes=schedule)
    slow = [(p.start, p.end) for p in schedule if not p.tap]
    taps = [(p.start, p.end) for p in schedule if p.tap]
    free = [(a.end + 0.2, b.start) for a, b in zip(schedule, schedule[1:])]
    out = {"pushes": errors(r, slow), "taps": errors(r, taps), "between": errors(r, free)}
    if size.presses and robot_key(robot) == "panda":
        plan, duration = presses_of(rng, 0.5, size.presses)
        c = run(model, robot, arm, condition, still(robot), duration, seed + 2, presses=plan)
        touching = np.linalg.norm(c["F"][:, :3], axis=1) > 0.5
        out["contacts"] = errors(c, [(c["t"][i], c["t"][i] + PERIOD) for i in np.flatnonzero(touching)])
        out["contact_peak_N"] = float(np.max(np.linalg.norm(c["F"][:, :3], axis=1)))
    return out, r


def sensitivity(robot, condition, arm, size, seed):
    """The threshold from one push-free run, false alarms on another, and per force and ramp
    the detection rate and the delay to the CONFIRM-th sample above the threshold."""
    model = scene(robot)
    motion = reference_of(robot, seed)
    calibration = run(model, robot, arm, condition, motion, size.free, seed + 10)
    threshold = MARGIN * float(np.max(np.linalg.norm(calibration["F_hat"][:, :3], axis=1)))
    free = run(model, robot, arm, condition, reference_of(robot, seed + 1), size.free, seed + 11)
    above = np.linalg.norm(free["F_hat"][:, :3], axis=1) > threshold
    false_alarms = int(np.sum(np.diff(np.concatenate([[0], confirmed(above)]).astype(int)) == 1))
    rng = np.random.default_rng(seed + 12)
    cells = []
    for ramp in size.ramps:
        for force in size.forces:
            schedule, t = [], 1.0
            for _ in range(size.per_cell):
                p = Push(t, ramp, 0.3, direction(rng) * force, np.zeros(3))
                schedule.append(p)
                t = p.end + 0.6
            r = run(model, robot, arm, condition, reference_of(robot, seed + 2), t, seed + 13, pushes=schedule)
            hit = confirmed(np.linalg.norm(r["F_hat"][:, :3], axis=1) > threshold)
            delays = []
            for p in schedule:
                idx = np.flatnonzero(hit & (r["t"] >= p.start) & (r["t"] < p.end + 0.3))
                delays.append(float(r["t"][idx[0]] - p.start) if len(idx) else math.nan)
            d = np.array(delays)
            found = d[~np.isnan(d)]
            cells.append({"force_N": force, "ramp_s": ramp, "pushes": len(d),
                          "detected": float(len(found) / len(d)),
                          "delay_ms_median": float(np.median(found) * 1e3) if len(found) else None,
                          "delay_ms_max": float(np.max(found) * 1e3) if len(found) else None})
    return {"threshold_N": threshold, "free_s": float(free["t"][-1]), "false_alarms": false_alarms,
            "cells": cells}


def confirmed(above):
    """Samples at which `above` has held for CONFIRM samples in a row."""
    run_length = np.zeros(len(above), int)
    count = 0
    for i, a in enumerate(above):
        count = count + 1 if a else 0
        run_length[i] = count
    return run_length >= CONFIRM


def figure(trace, path):
    """The estimated force against MuJoCo's along the identified model's run."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    t = trace["t"]
    for k, (ax, label) in enumerate(zip(axes, ("x", "y", "z"))):
        ax.plot(t, trace["F"][:, k], color="0.3", lw=2, label="MuJoCo (applied)")
        ax.plot(t, trace["F_hat"][:, k], color="tab:red", lw=1, label="usde (no sensor)")
        ax.set_ylabel(f"force {label} [N]")
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("The tool force from the joint torque, while the arm moves (Panda-like, identified model)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sensitivity_figure(cells, path):
    """Detection rate and median delay against force, one line per ramp time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for ramp in sorted({c["ramp_s"] for c in cells}):
        row = [c for c in cells if c["ramp_s"] == ramp]
        f = [c["force_N"] for c in row]
        a.plot(f, [100 * c["detected"] for c in row], "o-", label=f"ramp {ramp:g} s")
        b.plot(f, [c["delay_ms_median"] if c["delay_ms_median"] is not None else np.nan for c in row], "o-",
               label=f"ramp {ramp:g} s")
    forces = sorted({c["force_N"] for c in cells})
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xticks(forces, [f"{f:g}" for f in forces])
        ax.minorticks_off()
        ax.set_xlabel("force at the tool [N]")
    a.set_ylabel("pushes detected [%]")
    b.set_ylabel("median delay [ms] (from the push's start)")
    a.axhline(99, color="0.5", ls=":")
    b.axhline(GOAL["delay_10N_ms"], color="0.5", ls=":")
    a.legend()
    fig.suptitle("Sensitivity: the threshold from push-free motion, no false alarm on more of it")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fmt(x, digits=2):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def report(results, size_name):
    lines = [f"# The tool wrench against MuJoCo ({size_name})", ""]
    lines += ["RMS error (and bias) of the estimated wrench at the tool during slow pushes, taps,",
              "contacts and between pushes; goal with the identified model: "
              f"{GOAL['force_rms_N']} N and {GOAL['torque_rms_Nm']} N m RMS.", "",
              "| robot | condition | pushes: force RMS [N] (bias) | torque RMS [N m] (bias) | taps: force RMS [N] "
              "| contacts: force RMS [N] | no push: force RMS [N] |", "|---|---|---|---|---|---|---|"]
    for key, per in results["accuracy"].items():
        for name, a in per.items():
            p, tap, between, c = a["pushes"], a["taps"], a["between"], a.get("contacts")
            lines.append(
                f"| {key} | {name} | {fmt(p['force_rms_N'])} ({fmt(p['force_bias_N'])}) | "
                f"{fmt(p['torque_rms_Nm'], 3)} ({fmt(p['torque_bias_Nm'], 3)}) | "
                f"{fmt(tap['force_rms_N']) if tap else '-'} | {fmt(c['force_rms_N']) if c else '-'} | "
                f"{fmt(between['force_rms_N']) if between else '-'} |")
    s = results["sensitivity"]
    lines += ["", f"## Sensitivity ({s['robot']}, {s['condition']})", "",
              f"Threshold {s['threshold_N']:.2f} N on |F_hat| (the largest in {s['free_s']:.0f} s of push-free motion "
              f"times {MARGIN}); {s['false_alarms']} false alarms in another {s['free_s']:.0f} s.", "",
              "| ramp [s] | force [N] | pushes | detected [%] | delay median [ms] | delay max [ms] |",
              "|---|---|---|---|---|---|"]
    for c in s["cells"]:
        lines.append(f"| {c['ramp_s']:g} | {c['force_N']:g} | {c['pushes']} | {100 * c['detected']:.0f} | "
                     f"{fmt(c['delay_ms_median'], 0)} | {fmt(c['delay_ms_max'], 0)} |")
    g = results.get("guiding")
    if g:
        lines += ["", f"## Hand guiding (panda, {g['model']} model)", "",
                  f"The tool's velocity against the admittance law's response to the true push: "
                  f"{100 * g['law_error_linear']:.1f} % RMS in translation, {100 * g['law_error_angular']:.1f} % in "
                  f"rotation (goal 10 %); nobody pushing: {g['drift_mm_s']:.3f} mm/s of drift (goal 1 mm/s); pushed "
                  f"into a rigid box: {g['wall_speed_mm_s']:.2f} mm/s at most over the last second, the wall holding "
                  f"{g['wall_contact_N_mean']:.1f} N (spread {g['wall_contact_N_spread']:.1f} N)."]
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/tool-wrench"))
    p.add_argument("--full", action="store_true", help="the full study (an hour of push-free motion)")
    p.add_argument("--robots", default="panda,ur5")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--replot", action="store_true", help="redraw sensitivity.png from --out's wrench.json")
    a = p.parse_args(argv)
    if a.replot:
        sensitivity_figure(json.loads((a.out / "wrench.json").read_text())["sensitivity"]["cells"],
                           a.out / "sensitivity.png")
        return None
    size = FULL if a.full else SHORT
    a.out.mkdir(parents=True, exist_ok=True)
    started = time.time()
    results = {"size": "full" if a.full else "short", "accuracy": {}}
    arms = {}
    trace = None
    known = robots()
    for key in a.robots.split(","):
        if key not in known:
            p.error(f"--robots: {key!r} is not one of {sorted(known)}"
                    + (" (the UR5 needs example-robot-data: pip install example-robot-data)" if key == "ur5" else ""))
        robot = known[key]
        results["accuracy"][key] = {}
        for name, condition in CONDITIONS.items():
            if condition.identified and key != "panda" and not a.full:
                continue
            arm = model_for(robot, condition, a.out, a.seed + 99, size.identification)
            arms[(key, name)] = arm
            acc, r = accuracy(robot, condition, arm, size, a.seed)
            results["accuracy"][key][name] = acc
            if key == "panda" and condition.identified:
                trace = r
            print(f"{key:6s} {name:18s} pushes {fmt(acc['pushes']['force_rms_N'])} N, "
                  f"{fmt(acc['pushes']['torque_rms_Nm'], 3)} N m RMS  ({time.time() - started:.0f} s)", flush=True)
    key, name = ("panda", "identified, drive") if ("panda", "identified, drive") in arms else next(iter(arms))
    s = sensitivity(robots()[key], CONDITIONS[name], arms[(key, name)], size, a.seed)
    s.update({"robot": key, "condition": name})
    results["sensitivity"] = s
    # Item 5: hand guiding on the estimate (examples/mujoco/hand_guiding.py), with the identified
    # model in the full form, the exact one in the short.
    import hand_guiding as hg
    results["guiding"] = hg.main(["--out", str(a.out / "hand-guiding"),
                                  "--model", "identified" if a.full else "exact"])
    results["wall_s"] = time.time() - started
    (a.out / "wrench.json").write_text(json.dumps(results, indent=1))
    (a.out / "wrench.md").write_text(report(results, results["size"]))
    if trace is not None:
        figure(trace, a.out / "wrench.png")
    sensitivity_figure(s["cells"], a.out / "sensitivity.png")
    print((a.out / "wrench.md").read_text())
    return results


if __name__ == "__main__":
    main()
