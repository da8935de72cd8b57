"""Collision detection measured on real contacts: the Panda-like arm (models/panda-like.urdf, with
capsules as collision geometry) in MuJoCo at 1 kHz, moving through obstacles placed on its path (a
rigid box, a soft pad, a table edge), and in long contact-free motion. Every estimator's residual
(GMO, MUDE, USDE, NDO, at the same filter constant k = 0.02 s; the NDO's sigma = 1/k) is checked
against a band per joint by usde's detector, with three threshold schemes (libfranka's static
thresholds, one calibrated from a contact-free log, one scheduled on the motion), under nuisance
factors (link-mass error, unmodelled friction, encoder quantization, velocity from differences,
a jittering period, torque noise), with the nominal model and with the model `usde identify`
finds from a contact-free log.

The truth is MuJoCo's: its contact forces mapped through its contact Jacobians onto the joints
(the contact rows of MuJoCo's constraint Jacobian `efc_J` times their forces `efc_force`, arm
bodies only: the obstacles are fixed mocap bodies), the onset at the first plant step with a
contact force.

Figures of merit, per condition, model, estimator and scheme: detection delay (from the onset to
the sample that confirms the contact; median, p95, max), false alarms per hour of contact-free
motion, misses, isolation accuracy (the detector's link, the last joint whose residual exceeds,
against the most distal arm body touching at the onset) and the error of the estimated external
torque during contact.

The loop runs usde.Controller (the GMO with controller (23), the model's computed torque less
the estimate) and, per tick beside it, usde.Detector on the GMO's residual with the band
calibrated on the contact-free log; every estimator then reads the same signals the drive logged
(usde.detect on the log of arrays, the same detector and estimators, tested equal per tick).

    pip install ".[mujoco]"
    python examples/mujoco/collision_panda.py --out out/collision-panda            # short: minutes
    python examples/mujoco/collision_panda.py --out out/collision-panda --full     # the hour

Writes collision.md, collision.json and collision.png into --out. tests/python/test_collision.py
runs a short form and checks the truth and the figures.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import multiprocessing
import pathlib
import re
import sys
import time

import mujoco
import numpy as np

import usde
import usde.mujoco as umj

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import identify_panda as ip  # noqa: E402

N = 7
PERIOD = 1e-3
SUBSTEPS = 2
TORQUE_LIMITS = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]  # [N m]: the Panda's
K_FILTER = 0.02  # [s]: every estimator's filter constant (the GMO's K_O = 1/k)
BANDWIDTH = 10.0  # [rad/s]: the feedback K = BANDWIDTH M_ii(0) of the loop
SIGMA = 1.0 / K_FILTER  # the NDO's, at the same bandwidth
# "ndo": sigma set so that the NDO's slowest mode at the start pose, sigma min Re eig(X M^-1), is
# 1/k, the others' bandwidth (its modes spread over three decades on this arm); "ndo-1/k": sigma =
# 1/k, as on the SCARA, which leaves its slowest modes several times slower.
ESTIMATORS = ("gmo", "mude", "usde", "ndo", "ndo-1/k")
LABELS = {"gmo": "GMO", "mude": "MUDE", "usde": "USDE", "ndo": "NDO", "ndo-1/k": "NDO sigma=1/k"}
SCHEMES = ("static", "calibrated", "scheduled")
LIBFRANKA = [20.0, 20.0, 18.0, 18.0, 16.0, 14.0, 12.0]  # [N m]: libfranka's default thresholds
MARGIN = 1.5
MIN_DURATION = 0.003  # [s]
# A contact ends once every residual stays below RELEASE times its band: above 1/MARGIN, the most
# a calibrated band lets contact-free motion reach, or model error in motion holds it on.
RELEASE = 0.8
SETTLE = 1.0  # [s]
GRACE = 0.3  # [s]: a detection up to this long after a contact ends still belongs to it
GOAL = {"median_ms": 10.0, "p95_ms": 20.0, "false_alarms_per_hour": 0.0}

# Collision geometry: a capsule (or sphere) per body, in the body's frame: (from, to, radius).
CAPSULES = {
    "link_1": ((0, 0, -0.2), (0, 0, 0), 0.06),
    "link_2": ((0, 0, 0), (0, -0.316, 0), 0.06),
    "link_3": ((0, 0, 0), (0.0825, 0, 0), 0.055),
    "link_4": ((0, 0, 0), (-0.0825, 0.384, 0), 0.055),
    "link_5": ((0, 0, 0), (0, 0, 0), 0.06),
    "link_6": ((0, 0, 0), (0.088, 0, 0), 0.05),
    "link_7": ((0, 0, 0), (0, 0, 0.107), 0.05),
}
ARM_BODIES = [f"link_{j}" for j in range(1, N + 1)]  # link_j moves with joint j (0-based j - 1)
HIT_BODIES = ["link_2", "link_4", "link_6", "link_7"]  # the ones that sweep space

# The obstacles: (half sizes along the approach, across, across; solref; solimp).
OBSTACLES = {
    "box": ((0.04, 0.08, 0.08), (0.004, 1.0), (0.95, 0.99, 0.001)),
    "pad": ((0.03, 0.10, 0.10), (0.05, 0.7), (0.2, 0.9, 0.03)),
    "table": ((0.30, 0.40, 0.015), (0.004, 1.0), (0.95, 0.99, 0.001)),
}
FAR = np.array([0.0, 0.0, -10.0])  # where an obstacle not in use waits


@dataclasses.dataclass(frozen=True)
class Condition:
    """A nuisance factor, or several: what differs from the ideal drive."""
    mass: float = 1.0  # the model's link masses and inertias times this
    friction: bool = False  # the plant has joint friction the model lacks
    quantize: bool = False  # encoders of ip.COUNTS counts per turn
    differences: bool = False  # velocity from position differences (a 2 ms filter), not measured
    jitter: bool = False  # the period jitters over 0.7 to 1.3 ms
    noise: float = 0.0  # torque measurement noise [N m] (standard deviation)


CONDITIONS = {
    "ideal": Condition(),
    "mass +10%": Condition(mass=1.1),
    "mass -10%": Condition(mass=0.9),
    "mass +20%": Condition(mass=1.2),
    "mass -20%": Condition(mass=0.8),
    "friction": Condition(friction=True),
    "quantized": Condition(quantize=True),
    "differences": Condition(quantize=True, differences=True),
    "jitter": Condition(jitter=True),
    "torque noise": Condition(noise=0.05),
    "all (mass +10%)": Condition(mass=1.1, friction=True, quantize=True, jitter=True, noise=0.05),
    "all (mass -10%)": Condition(mass=0.9, friction=True, quantize=True, jitter=True, noise=0.05),
}
IDENTIFIED = ("all (mass +10%)", "all (mass -10%)")  # conditions also run with the identified model


def scene() -> mujoco.MjModel:
    """The Panda-like arm as MuJoCo loads its URDF (usde.mujoco.spec: the same bodies and inertias
    as usde's model), with a capsule per body (massless: the explicit inertials stay the bodies')
    and the three obstacles as mocap bodies, parked far away. Arm geoms collide with obstacles
    only (contype 1, conaffinity 2 against 2, 1)."""
    s = umj.spec(ip.URDF)
    for body, (a, b, r) in CAPSULES.items():
        g = s.body(body).add_geom()
        g.name, g.mass, g.contype, g.conaffinity = f"{body}_geom", 0.0, 1, 2
        if a == b:
            g.type, g.pos, g.size = mujoco.mjtGeom.mjGEOM_SPHERE, a, [r, 0, 0]
        else:
            g.type, g.fromto, g.size = mujoco.mjtGeom.mjGEOM_CAPSULE, [*a, *b], [r, 0, 0]
    add_obstacles(s, OBSTACLES)
    s.option.timestep = PERIOD / SUBSTEPS
    s.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    s.option.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    return s.compile()


def add_obstacles(s: mujoco.MjSpec, names) -> None:
    """The obstacles `names` (keys of OBSTACLES) into the spec `s` as mocap boxes parked far
    away, colliding with the arm's geoms only (contype 2, conaffinity 1)."""
    for name in names:
        half, solref, solimp = OBSTACLES[name]
        body = s.worldbody.add_body()
        body.name, body.mocap, body.pos = name, True, FAR
        g = body.add_geom()
        g.name, g.type, g.size = f"{name}_geom", mujoco.mjtGeom.mjGEOM_BOX, half
        g.contype, g.conaffinity = 2, 1
        g.solref, g.solimp = solref, [*solimp, 0.5, 2.0]
        g.friction = [0.5, 0.005, 0.0001]


def scaled_urdf(path: pathlib.Path, factor: float, source: pathlib.Path = ip.URDF) -> pathlib.Path:
    """The URDF `source` (the Panda-like arm's by default) with every link's mass and inertia
    times `factor` (a payload or CAD error), written to `path`."""
    def scale(m):
        block = re.sub(r'<mass value="([^"]+)"', lambda x: f'<mass value="{float(x.group(1)) * factor!r}"', m.group(0))
        return re.sub(r'(i[xyz]{2})="([^"]+)"', lambda x: f'{x.group(1)}="{float(x.group(2)) * factor!r}"', block)
    path.write_text(re.sub(r"<inertial>.*?</inertial>", scale, source.read_text(), flags=re.S))
    return path


def min_jerk(a, b, duration):
    """The minimum-jerk move from `a` to `b` over `duration` [s]: q, q', q'' at time t."""
    def at(t):
        s = min(max(t / duration, 0.0), 1.0)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
        return a + (b - a) * p, (b - a) * dp, (b - a) * ddp
    return at


MOVE, HOLD = 1.2, 0.4  # [s]
EPISODE = 3 * MOVE + 2 * HOLD  # to the start pose A, hold, A -> B, hold, B -> A


@dataclasses.dataclass
class Plan:
    """A reference and when each obstacle stands where."""
    reference: object  # t -> (q_d, qd_d, qdd_d)
    duration: float
    obstacles: list  # (t_on, t_off, kind, centre, quat)
    start: np.ndarray


def random_move(rng):
    a = ip.OFFSET + rng.uniform(-0.4, 0.4, N) * np.array([1.5, 0.6, 1, 0.6, 1, 0.6, 1])
    b = a + rng.choice([-1, 1], N) * rng.uniform(0.25, 0.6, N) * np.array([1.5, 0.6, 1, 0.8, 1, 0.8, 1])
    return a, b


def place(model, kinematics, rng, a, b):
    """An obstacle kind and pose that the move a -> b runs into: a point on a chosen body's
    capsule at a chosen moment of the move, the obstacle's face where that point's surface will
    be, facing its motion. None when the draw does not fit (a point that barely moves)."""
    kind = str(rng.choice(list(OBSTACLES)))
    body = str(rng.choice(HIT_BODIES))
    frm, to, radius = CAPSULES[body]
    local = np.array(frm) + rng.uniform(0.4, 1.0) * (np.array(to) - np.array(frm))
    move = min_jerk(a, b, MOVE)
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)

    def point(t):
        kinematics.qpos[:] = move(t)[0]
        mujoco.mj_kinematics(model, kinematics)
        return kinematics.xpos[bid] + kinematics.xmat[bid].reshape(3, 3) @ local

    t_c = rng.uniform(0.55, 0.85) * MOVE
    p, v = point(t_c), (point(t_c + 1e-3) - point(t_c - 1e-3)) / 2e-3
    if np.linalg.norm(v) < 0.15:
        return None
    x = v / np.linalg.norm(v)
    z = np.array([0.0, 0.0, 1.0]) - x[2] * x
    if np.linalg.norm(z) < 0.3:
        z = np.array([1.0, 0.0, 0.0]) - x[0] * x
    z /= np.linalg.norm(z)
    rot = np.column_stack([x, np.cross(z, x), z])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    return kind, p + x * (radius + OBSTACLES[kind][0][0]), quat


def touches(model, data, mocap, kind, centre, quat, q):
    """Whether the obstacle so placed touches the arm at pose q."""
    data.qpos[:] = q
    data.mocap_pos[:] = FAR
    data.mocap_pos[mocap[kind]] = centre
    data.mocap_quat[mocap[kind]] = quat
    mujoco.mj_forward(model, data)
    return data.ncon > 0


def mocap_ids(model):
    return {name: model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)]
            for name in OBSTACLES}


def plan(model, rng, count, contact):
    """`count` episodes, one after the other without a jump: from the last pose to a start pose
    A, a hold, a move to B and back; with `contact`, an obstacle the move runs into stands there
    from the hold at A to the end of the episode."""
    kin = mujoco.MjData(model)
    mocap = mocap_ids(model)
    pieces, obstacles = [], []
    here = ip.OFFSET.copy()
    first = None
    while len(pieces) < count:
        a, b = random_move(rng)
        placed = None
        if contact:
            placed = place(model, kin, rng, a, b)
            if placed is None or touches(model, kin, mocap, *placed, a) or touches(model, kin, mocap, *placed, here):
                continue
        t0 = len(pieces) * EPISODE
        if first is None:
            first = a.copy()
            here = a.copy()
        pieces.append((min_jerk(here, a, MOVE), min_jerk(a, b, MOVE), min_jerk(b, a, MOVE), a, b))
        if placed is not None:
            obstacles.append((t0 + MOVE, t0 + EPISODE, *placed))
        here = a

    def reference(t):
        k = min(int(t // EPISODE), count - 1)
        to_a, out, back, a, b = pieces[k]
        u = t - k * EPISODE
        if u < MOVE:
            return to_a(u)
        if u < MOVE + HOLD:
            return a.copy(), np.zeros(N), np.zeros(N)
        if u < 2 * MOVE + HOLD:
            return out(u - MOVE - HOLD)
        if u < 2 * MOVE + 2 * HOLD:
            return b.copy(), np.zeros(N), np.zeros(N)
        return back(u - 2 * MOVE - 2 * HOLD)

    return Plan(reference, count * EPISODE, obstacles, first)


def fourier_plan(seed, seconds):
    """identify_panda's exciting Fourier series (contact-free), for identification."""
    reference = ip.fourier(seed)
    return Plan(reference, seconds, [], reference(0.0)[0])


def contact_torque(model, data):
    """MuJoCo's contact forces on the joints: the contact rows of its constraint Jacobian times
    their forces, `J_c^T f_c` (the obstacles are mocap bodies: every contact acts on the arm).
    Contacts are the last constraint types (mjCNSTR_CONTACT_FRICTIONLESS and after)."""
    rows = data.efc_type[:data.nefc] >= int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS)
    if not rows.any():
        return None
    jac = data.efc_J.reshape(data.nefc, model.nv)[rows]
    return jac.T @ data.efc_force[:data.nefc][rows]


def run(model, condition, arm, p, seed, band=None):
    """Closes the loop along the plan `p` from rest at its start: the GMO with controller (23) on
    the controllers' model `arm` and, when `band` is given, usde.Detector on its residual per
    tick. Returns the log the drive writes (t, q and dq as measured, tau as measured) and the
    truth per sample: `external`, the contact torque over the period after the sample (the mean
    over its plant steps of J_c^T f_c), `first`, the time of the period's first plant step with a
    contact force (NaN if none), and `link`, the most distal arm joint whose body touched (-1);
    with `band`, `ticks`: the times the per-tick detector confirmed a contact."""
    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    saved = model.dof_damping.copy(), model.dof_frictionloss.copy()
    if condition.friction:
        model.dof_damping[:] = ip.DAMPING
        model.dof_frictionloss[:] = ip.FRICTIONLOSS
    mocap = mocap_ids(model)
    body_joint = np.full(model.nbody, -1)
    for j, name in enumerate(ARM_BODIES):
        body_joint[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)] = j
    geom_joint = body_joint[model.geom_bodyid]
    # K = 10 M_ii(0): the default bandwidth when the figures in README and collision.md were
    # made (it is 40 rad/s since issue 31), kept so that they still come out.
    gains = BANDWIDTH * np.diag(arm.mass_matrix(np.zeros(N)))
    ctl = usde.Controller(arm, "gmo", k=K_FILTER, K=gains, period=PERIOD,
                          velocity_filter=0.002 if condition.differences else None,
                          torque_limits=TORQUE_LIMITS, error_limits=[math.inf] * N,
                          velocity_limits=[math.inf] * N)
    detector = None if band is None else usde.Detector(band["base"], band["velocity"], band["torque"],
                                                       min_duration=MIN_DURATION, release=RELEASE)
    rows = int(p.duration / (PERIOD * (0.7 if condition.jitter else 1.0))) + 2
    cols = {k: np.zeros((rows, N)) for k in ("q", "dq", "tau", "external")}
    cols["t"] = np.zeros(rows)
    cols["first"] = np.full(rows, np.nan)
    cols["link"] = np.full(rows, -1)
    ticks = []
    data.qpos[:] = p.start
    data.mocap_pos[:] = FAR
    mujoco.mj_forward(model, data)
    schedule = sorted(p.obstacles, key=lambda o: o[0])
    standing = None
    i, t, last = 0, 0.0, None
    while t < p.duration and i < rows:
        if standing is not None and t >= standing[1]:
            data.mocap_pos[mocap[standing[2]]] = FAR
            standing = None
        if standing is None and schedule and t >= schedule[0][0]:
            standing = schedule.pop(0)
            data.mocap_pos[mocap[standing[2]]] = standing[3]
            data.mocap_quat[mocap[standing[2]]] = standing[4]
        q, qd = np.array(data.qpos), np.array(data.qvel)
        if condition.quantize:
            q = np.round(q / (2 * math.pi) * ip.COUNTS) * (2 * math.pi) / ip.COUNTS
        q_d, qd_d, qdd_d = p.reference(t)
        tau = ctl.step(q, None if condition.differences else qd, q_d, qd_d, qdd_d, dt=last)
        if ctl.status_code != "ok":
            raise RuntimeError(f"the loop stopped at t = {t:.3f} s: {ctl.status}")
        cols["t"][i], cols["q"][i], cols["dq"][i] = t, q, qd
        cols["tau"][i] = tau + rng.normal(0, condition.noise, N) if condition.noise else tau
        if detector is not None and detector.step(t, ctl.estimate, qd=qd, tau=tau)["started"]:
            ticks.append(t)
        h = PERIOD * (1 + 0.3 * math.sin(1.7 * i)) if condition.jitter else PERIOD
        model.opt.timestep = h / SUBSTEPS
        data.qfrc_applied[:] = tau
        external = np.zeros(N)
        for s in range(SUBSTEPS):
            mujoco.mj_step(model, data)
            if data.ncon:
                f = contact_torque(model, data)
                if f is not None and np.any(f != 0.0):
                    external += f
                    if np.isnan(cols["first"][i]):
                        cols["first"][i] = t + (s + 1) * h / SUBSTEPS
                    for c in data.contact[:data.ncon]:
                        cols["link"][i] = max(cols["link"][i], geom_joint[c.geom1], geom_joint[c.geom2])
        cols["external"][i] = external / SUBSTEPS
        t += h
        last = h
        i += 1
    model.dof_damping[:], model.dof_frictionloss[:] = saved
    model.opt.timestep = PERIOD / SUBSTEPS
    out = {k: v[:i] for k, v in cols.items()}
    if condition.differences:
        del out["dq"]
    out["ticks"] = np.array(ticks)
    return out


def log_of(r):
    """The drive's log as usde.detect takes it."""
    return {k: r[k] for k in ("t", "q", "dq", "tau") if k in r}


def events(r, merge=0.05):
    """The true contacts: runs of periods with a contact force, merged across gaps under `merge`
    seconds. Each: onset (the first plant step with a force), end, and the most distal arm joint
    whose body touched in its first 20 ms."""
    touch = ~np.isnan(r["first"])
    idx = np.flatnonzero(touch)
    out = []
    for i in idx:
        if out and r["t"][i] - out[-1]["end"] <= merge:
            out[-1]["end"] = r["t"][i] + PERIOD
            out[-1]["rows"].append(i)
        else:
            out.append({"onset": float(r["first"][i]), "end": float(r["t"][i] + PERIOD), "rows": [i]})
    for e in out:
        early = [i for i in e["rows"] if r["t"][i] <= e["onset"] + 0.02]
        e["link"] = int(max(r["link"][i] for i in early))
    return out


def filtered(x, t, k=K_FILTER):
    """`x` through the estimators' filter 1/(k s + 1) (exact for `x` held over each interval):
    what an estimator with the right model returns (Lemma 2)."""
    y = np.zeros_like(x)
    for n in range(1, len(t)):
        a = math.exp(-(t[n] - t[n - 1]) / k)
        y[n] = a * y[n - 1] + (1 - a) * x[n - 1]
    return y


def ndo_sigma(arm):
    """The NDO's sigma whose slowest mode at the start pose ip.OFFSET is 1/k: L = sigma X M^-1."""
    x = np.tril(np.ones((N, N)))
    slowest = np.linalg.eigvals(x @ np.linalg.inv(arm.mass_matrix(ip.OFFSET))).real.min()
    return 1.0 / (K_FILTER * slowest)


def estimator(name, arm):
    """The kind and the NDO's sigma of an entry of ESTIMATORS."""
    if name == "ndo":
        return "ndo", ndo_sigma(arm)
    if name == "ndo-1/k":
        return "ndo", SIGMA
    return name, SIGMA


def detection_options(condition, scheme, calibration, sigma=SIGMA):
    base = dict(k=K_FILTER, sigma=sigma, min_duration=MIN_DURATION, release=RELEASE, settle=SETTLE,
                velocity_filter=0.002 if condition.differences else None)
    if scheme == "static":
        return dict(base, threshold=LIBFRANKA)
    return dict(base, calibrate=calibration, scheduled=scheme == "scheduled", margin=MARGIN)


def score(condition, arm, name, scheme, calibration, contact, free):
    """One estimator and threshold scheme on the contact run and the contact-free runs."""
    kind, sigma = estimator(name, arm)
    opts = detection_options(condition, scheme, calibration, sigma)
    found = usde.detect(arm, log_of(contact), kind, **opts)
    truth = events(contact)
    delays, isolated, used = [], 0, set()
    for e in truth:
        match = next((j for j, c in enumerate(found["contacts"])
                      if j not in used and c["end"] >= e["onset"] and c["onset"] <= e["end"] + GRACE), None)
        if match is None:
            continue
        used.add(match)
        c = found["contacts"][match]
        delays.append(max(c["detected"] - e["onset"], 0.0))
        isolated += c["link"] == e["link"]
    # The external torque's error in contact, against the filtered truth (Lemma 2's target).
    t = found["t"]
    offset = contact["t"].size - t.size
    truth_f = filtered(contact["external"], contact["t"])[offset:]
    # external[i] acts after row i: the residual at row i + 1 answers to it.
    rows = np.flatnonzero(~np.isnan(contact["first"][offset:-1])) + 1
    err = found["residual"][rows] - truth_f[rows - 1] if rows.size else np.zeros((0, N))
    alarms, seconds = 0, 0.0
    # The contact-free runs against the same band, calibrated once above (the same band as
    # calibrating again, at a fraction of the cost).
    once = {key: v for key, v in opts.items() if key not in ("threshold", "calibrate", "scheduled", "margin")}
    for log in free:
        f = usde.detect(arm, log_of(log), kind, band=found["band"], **once)
        alarms += len(f["contacts"])
        seconds += f["t"][-1] - f["t"][0]
    d = np.array(delays) * 1e3
    return {
        "estimator": name, "sigma": sigma, "scheme": scheme, "contacts": len(truth), "detected": len(delays),
        "misses": len(truth) - len(delays),
        "spurious": len(found["contacts"]) - len(used),
        "delay_ms": {"median": float(np.median(d)) if d.size else None,
                     "p95": float(np.percentile(d, 95)) if d.size else None,
                     "max": float(d.max()) if d.size else None},
        "isolation": isolated / len(delays) if delays else None,
        "false_alarms": alarms, "free_hours": seconds / 3600,
        "false_alarms_per_hour": alarms / (seconds / 3600) if seconds else None,
        "external_error_rms": float(np.sqrt(np.mean(err**2))) if err.size else None,
        "external_rms": float(np.sqrt(np.mean(truth_f[rows - 1] ** 2))) if rows.size else None,
        "band": found["band"],
    }


@dataclasses.dataclass(frozen=True)
class Size:
    """How long each part runs."""
    calibration: float  # [s] of contact-free motion to calibrate on
    contacts: int  # episodes with an obstacle
    free: float  # [s] of contact-free motion to count false alarms on
    chunk: float  # [s]: the contact-free motion is run in pieces this long
    identification: float  # [s] of the exciting log for usde.identify


SHORT = Size(calibration=40.0, contacts=12, free=60.0, chunk=60.0, identification=30.0)
FULL = Size(calibration=300.0, contacts=100, free=3600.0, chunk=300.0, identification=60.0)


def identified_urdf(model, condition, nominal, seed, seconds, folder):
    """`usde identify` on a contact-free exciting log of this condition, from the nominal URDF."""
    r = run(model, condition, usde.Arm.from_urdf(nominal), fourier_plan(seed, seconds), seed)
    path = folder / "identification.csv"
    cols = [r["t"][:, None], r["q"]] + ([r["dq"]] if "dq" in r else []) + [r["tau"]]
    header = ["t"] + [f"q{j}" for j in range(1, N + 1)] + \
        ([f"dq{j}" for j in range(1, N + 1)] if "dq" in r else []) + [f"tau{j}" for j in range(1, N + 1)]
    np.savetxt(path, np.hstack(cols), delimiter=",", header=",".join(header), comments="")
    out = folder / "identified.urdf"
    out.write_text(usde.identify(nominal, [path])["urdf"])
    return out


def study(name, size, folder, seed=0, identify=None):
    """One condition: calibration, contact and contact-free runs, every estimator and scheme with
    the nominal model (and the identified one when `identify`)."""
    condition = CONDITIONS[name]
    folder.mkdir(parents=True, exist_ok=True)
    model = scene()
    nominal = scaled_urdf(folder / "nominal.urdf", condition.mass) if condition.mass != 1.0 else ip.URDF
    arm = usde.Arm.from_urdf(nominal)
    rng = np.random.default_rng(seed)
    started = time.time()
    calibration = log_of(run(model, condition, arm, plan(model, rng, math.ceil(size.calibration / EPISODE), False),
                             seed + 1))
    band = usde.detect(arm, calibration, "gmo", **detection_options(condition, "scheduled", calibration))["band"]
    contact = run(model, condition, arm, plan(model, rng, size.contacts, True), seed + 2, band=band)
    free = [run(model, condition, arm, plan(model, rng, math.ceil(size.chunk / EPISODE), False), seed + 3 + c)
            for c in range(math.ceil(size.free / size.chunk))]
    simulated = time.time() - started
    # The per-tick detector in the loop against usde.detect on the log (same estimator and band).
    offline = usde.detect(arm, log_of(contact), "gmo", **detection_options(condition, "scheduled", calibration))
    models = {"nominal": arm}
    if identify or (identify is None and name in IDENTIFIED):
        models["identified"] = usde.Arm.from_urdf(
            identified_urdf(model, condition, nominal, seed + 99, size.identification, folder))
    rows = []
    for model_name, estimator_arm in models.items():
        for est in ESTIMATORS:
            for scheme in SCHEMES:
                row = score(condition, estimator_arm, est, scheme, calibration, contact, free)
                rows.append({"condition": name, "model": model_name, **row})
    return {
        "condition": name, "factors": dataclasses.asdict(condition), "rows": rows,
        "example": example(condition, arm, calibration, contact),
        "per_tick": {"detected": [float(x) for x in contact["ticks"]],
                     "offline": [float(c["detected"]) for c in offline["contacts"]]},
        "events": [{k: v for k, v in e.items() if k != "rows"} for e in events(contact)],
        "simulated_s": float(sum(r["t"][-1] for r in free) + contact["t"][-1] + calibration["t"][-1]),
        "wall_s": simulated,
    }


def example(condition, arm, calibration, contact, before=0.05, after=0.25):
    """The first true contact as each estimator's residual sees it (the scheduled band), on the
    joint it loads most: for the figure."""
    e = events(contact)[0]
    t = contact["t"]
    window = (t >= e["onset"] - before) & (t <= e["onset"] + after)
    joint = int(np.argmax(np.abs(contact["external"][window]).max(axis=0)))
    out = {"onset": e["onset"], "joint": joint, "t": t[window].tolist(),
           "truth": contact["external"][window, joint].tolist(),
           "truth_filtered": filtered(contact["external"], t)[window, joint].tolist(), "residuals": {}}
    for name in ESTIMATORS:
        kind, sigma = estimator(name, arm)
        f = usde.detect(arm, log_of(contact), kind, **detection_options(condition, "scheduled", calibration, sigma))
        w = (f["t"] >= e["onset"] - before) & (f["t"] <= e["onset"] + after)
        hit = next((c for c in f["contacts"] if c["end"] >= e["onset"]), None)
        out["residuals"][name] = {"t": f["t"][w].tolist(), "r": f["residual"][w, joint].tolist(),
                                  "band": f["bands"][w, joint].tolist(),
                                  "detected": None if hit is None else hit["detected"]}
    return out


def fmt(x, digits=1):
    return "-" if x is None else f"{x:.{digits}f}"


def table(results, schemes=SCHEMES, models=("nominal", "identified")):
    """Every row as Markdown."""
    out = ["| condition | model | estimator | thresholds | detected | delay median / p95 / max [ms] "
           "| false alarms per hour | isolation | external torque error [N m] |",
           "|---|---|---|---|---|---|---|---|---|"]
    for res in results:
        for r in res["rows"]:
            if r["scheme"] not in schemes or r["model"] not in models:
                continue
            d = r["delay_ms"]
            out.append(
                f"| {r['condition']} | {r['model']} | {LABELS[r['estimator']]} | {r['scheme']} "
                f"| {r['detected']}/{r['contacts']} | {fmt(d['median'])} / {fmt(d['p95'])} / {fmt(d['max'])} "
                f"| {fmt(r['false_alarms_per_hour'], 0)} ({r['false_alarms']} in {60 * r['free_hours']:.0f} min) "
                f"| {fmt(None if r['isolation'] is None else 100 * r['isolation'], 0)} % "
                f"| {fmt(r['external_error_rms'], 2)} of {fmt(r['external_rms'], 1)} |")
    return "\n".join(out) + "\n"


def compact(results, scheme="scheduled"):
    """One row per condition and model, one column per estimator: delays median / p95 / max [ms],
    then false alarms per hour, misses and isolation."""
    head = "| condition | model | " + " | ".join(LABELS[e] for e in ESTIMATORS) + " |"
    out = [head, "|---|---|" + "---|" * len(ESTIMATORS)]
    for res in results:
        for model in ("nominal", "identified"):
            by = {r["estimator"]: r for r in res["rows"] if r["model"] == model and r["scheme"] == scheme}
            if not by:
                continue
            cells = []
            for e in ESTIMATORS:
                r, d = by[e], by[e]["delay_ms"]
                iso = "-" if r["isolation"] is None else f"{100 * r['isolation']:.0f} %"
                cells.append(f"{fmt(d['median'])} / {fmt(d['p95'])} / {fmt(d['max'])}; "
                             f"{fmt(r['false_alarms_per_hour'], 0)}; {r['misses']}; {iso}")
            out.append(f"| {res['condition']} | {model} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def goal_met(r):
    d = r["delay_ms"]
    return (r["misses"] == 0 and d["median"] is not None and d["median"] <= GOAL["median_ms"]
            and d["p95"] <= GOAL["p95_ms"] and r["false_alarms"] == 0)


def figure(results, path, condition="all (mass +10%)"):
    """Left: the first contact of `condition` in each estimator's residual, against MuJoCo's
    contact torque. Right: delays per estimator and scheme, every condition with the nominal
    model pooled."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    res = next((r for r in results if r["condition"] == condition), results[0])
    ex = res["example"]
    colors = {"gmo": "tab:blue", "mude": "tab:orange", "usde": "tab:green", "ndo": "tab:red", "ndo-1/k": "tab:purple"}
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [1.3, 1]})
    ms = lambda t: (np.asarray(t) - ex["onset"]) * 1e3  # noqa: E731
    ax[0].plot(ms(ex["t"]), ex["truth"], color="black", lw=2.5, label="MuJoCo's contact torque J_c^T f_c")
    ax[0].plot(ms(ex["t"]), ex["truth_filtered"], color="grey", lw=1.5, ls=":", label="its 1/(ks+1) (Lemma 2's target)")
    for name, r in ex["residuals"].items():
        ax[0].plot(ms(r["t"]), r["r"], color=colors[name], lw=1.2, label=f"{LABELS[name]} residual")
        if r["detected"] is not None:
            ax[0].axvline(ms(r["detected"]), color=colors[name], lw=0.8, ls="--")
    band = ex["residuals"]["gmo"]
    ax[0].fill_between(ms(band["t"]), -np.asarray(band["band"]), band["band"], color="tab:blue", alpha=0.15,
                       label="GMO's scheduled band")
    ax[0].set_xlabel("time from the first contact [ms] (dashed: each detection)")
    ax[0].set_ylabel(f"joint {ex['joint'] + 1} [N m]")
    ax[0].set_title(f"a contact ({condition}), every estimator at k = {K_FILTER} s")
    ax[0].legend(fontsize=7, loc="best")
    data, labels = [], []
    for name in ESTIMATORS:
        for scheme in SCHEMES:
            # Each condition's delays are not kept per contact: its median, p95 and max are.
            pooled = [r["delay_ms"]["p95"] for x in results for r in x["rows"]
                      if r["model"] == "nominal" and r["estimator"] == name and r["scheme"] == scheme
                      and r["delay_ms"]["p95"] is not None]
            data.append(pooled)
            labels.append(f"{LABELS[name]}, {scheme}")
    ax[1].boxplot(data, orientation="horizontal", tick_labels=labels)
    ax[1].axvline(GOAL["p95_ms"], color="tab:red", lw=1, ls="--", label=f"goal: p95 <= {GOAL['p95_ms']:g} ms")
    ax[1].set_xlabel("p95 detection delay over the conditions [ms]")
    ax[1].set_title("delay, nominal model, every condition")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def slug(name):
    """A condition's folder: its name in letters, digits and dashes, the sign of a change kept
    ("mass +10%" and "mass -10%" run side by side and must not share one)."""
    words = name.lower().replace("+", " plus ").replace("-", " minus ").replace("%", " pct ")
    return re.sub(r"[^a-z0-9]+", "-", words).strip("-")


def _study(job):
    name, size, folder, seed = job
    started = time.time()
    result = study(name, size, folder / slug(name), seed)
    print(f"  {name}: {result['simulated_s']:.0f} s simulated in {time.time() - started:.0f} s", flush=True)
    return result


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/collision-panda"))
    p.add_argument("--full", action="store_true",
                   help="an hour of contact-free motion and 100 contacts per condition (about 50 min on 2 cores)")
    p.add_argument("--conditions", default=",".join(CONDITIONS),
                   help="a comma-separated subset of: " + ", ".join(CONDITIONS))
    p.add_argument("--jobs", type=int, default=2, help="conditions run in parallel")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    names = [n.strip() for n in a.conditions.split(",") if n.strip()]
    unknown = [n for n in names if n not in CONDITIONS]
    if unknown:
        p.error(f"unknown condition(s) {unknown}: choose from {list(CONDITIONS)}")
    size = FULL if a.full else SHORT
    a.out.mkdir(parents=True, exist_ok=True)
    jobs = [(n, size, a.out, a.seed + 1000 * i) for i, n in enumerate(names)]
    print(f"{len(jobs)} conditions, {size.contacts} contacts and {size.free:.0f} s of contact-free motion each, "
          f"{a.jobs} at a time", flush=True)
    if a.jobs > 1 and len(jobs) > 1:
        with multiprocessing.get_context("spawn").Pool(a.jobs) as pool:
            results = pool.map(_study, jobs, chunksize=1)
    else:
        results = [_study(j) for j in jobs]
    summary = {"size": dataclasses.asdict(size), "goal": GOAL, "k": K_FILTER, "sigma": SIGMA, "margin": MARGIN,
               "min_duration": MIN_DURATION, "static_thresholds": LIBFRANKA, "results": results}
    (a.out / "collision.json").write_text(json.dumps(summary, indent=1))
    met = [f"{r['condition']} / {r['model']} / {LABELS[r['estimator']]} / {r['scheme']}"
           for x in results for r in x["rows"] if goal_met(r)]
    md = [f"# Collision detection in MuJoCo: the Panda-like arm, {size.contacts} contacts and "
          f"{size.free / 60:.0f} min of contact-free motion per condition", "",
          f"Every estimator at k = {K_FILTER} s (the NDO's sigma so that its slowest mode is 1/k, "
          f"and sigma = {SIGMA:g}/s), minimum duration "
          f"{MIN_DURATION * 1e3:g} ms, calibrated bands x{MARGIN} on {size.calibration:.0f} s of contact-free motion, "
          f"static thresholds libfranka's {LIBFRANKA} N m. External torque error: RMS during contact against "
          "MuJoCo's contact torque through the estimators' filter, of the RMS of that torque.", "",
          f"## The scheduled band, every estimator", "",
          "Each cell: detection delay median / p95 / max [ms]; false alarms per hour of contact-free motion; "
          "contacts missed; isolation to the right link.", "",
          compact(results), "",
          "## Every estimator, scheme and condition", "",
          table(results), "",
          f"Goal (median <= {GOAL['median_ms']:g} ms, p95 <= {GOAL['p95_ms']:g} ms, no miss, no false alarm): "
          + (", ".join(met) if met else "met by none") + "."]
    (a.out / "collision.md").write_text("\n".join(md) + "\n")
    figure(results, a.out / "collision.png")
    print(f"wrote {a.out}/collision.md, collision.json and collision.png")
    return summary


if __name__ == "__main__":
    main()
