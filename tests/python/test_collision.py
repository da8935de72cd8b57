"""The collision benchmark (examples/mujoco/collision_panda.py) in its short form, and its truth
against MuJoCo computed another way.

MuJoCo is the plant: the Panda-like arm with capsules runs into a rigid box, a soft pad and a
table edge at 1 kHz, and moves free of contact; every estimator's residual goes through usde's
detector. Checked here: the scene has the URDF's dynamics (the capsules add no mass); the truth,
MuJoCo's constraint Jacobian times its forces over the contact rows, equals the contact forces
`mj_contactForce` gives mapped through the body Jacobians `mj_jac` at the contact points; the
per-tick detector in the loop confirms the contacts `usde.detect` finds on the log; and the figures
of the short form hold what they show (every contact found within the goal's delays with calibrated
bands in the ideal condition, the GMO, MUDE and USDE estimating the same filtered external torque,
the identified model cutting the external torque's error).
"""

import json
import math
import pathlib
import sys

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import usde  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "mujoco"))
import collision_panda as cp  # noqa: E402


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    out = tmp_path_factory.mktemp("collision")
    summary = cp.main(["--out", str(out)])
    return summary, out


def test_the_scene_has_the_urdfs_dynamics():
    model = cp.scene()
    data = mujoco.MjData(model)
    arm = usde.Arm.from_urdf(cp.ip.URDF)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, qd = rng.uniform(-2, 2, cp.N), rng.uniform(-2, 2, cp.N)
        data.qpos[:], data.qvel[:] = q, qd
        mujoco.mj_forward(model, data)
        m = np.zeros((cp.N, cp.N))
        mujoco.mj_fullM(model, data, m)
        assert np.abs(m - arm.mass_matrix(q)).max() < 1e-9
        bias = arm.coriolis(q, qd) @ qd + arm.gravity(q)
        assert np.abs(data.qfrc_bias - bias).max() < 1e-8


def contact_torque_from_contact_forces(model, data):
    """The same truth another way: each contact's force from mj_contactForce (contact frame, the
    normal first, acting on geom2 and its opposite on geom1), in world coordinates, through the
    translational Jacobian of the arm body at the contact point (mj_jac)."""
    tau = np.zeros(model.nv)
    f6 = np.zeros(6)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for i in range(data.ncon):
        c = data.contact[i]
        mujoco.mj_contactForce(model, data, i, f6)
        frame = c.frame.reshape(3, 3)
        force = frame.T @ f6[:3]
        torque = frame.T @ f6[3:]
        for geom, sign in ((c.geom1, -1.0), (c.geom2, 1.0)):
            body = model.geom_bodyid[geom]
            if model.body_mocapid[body] >= 0 or body == 0:
                continue
            mujoco.mj_jac(model, data, jacp, jacr, c.pos, body)
            tau += sign * (jacp.T @ force + jacr.T @ torque)
    return tau


def test_the_truth_is_the_contact_forces_through_the_contact_jacobians():
    """At every plant step of a contact the benchmark's truth equals the independent sum, to
    1e-9 of its size; and MuJoCo's own constraint force is that truth (no joint limit or dry
    friction acts in the ideal condition)."""
    model = cp.scene()
    p = cp.plan(model, np.random.default_rng(2), 3, True)
    data = mujoco.MjData(model)
    data.qpos[:] = p.start
    mocap = cp.mocap_ids(model)
    arm = usde.Arm.from_urdf(cp.ip.URDF)
    ctl = usde.Controller(arm, "gmo", k=cp.K_FILTER, torque_limits=cp.TORQUE_LIMITS,
                          error_limits=[math.inf] * cp.N, velocity_limits=[math.inf] * cp.N)
    mujoco.mj_forward(model, data)
    checked, largest = 0, 0.0
    for i in range(round(p.duration / cp.PERIOD)):
        t = i * cp.PERIOD
        data.mocap_pos[:] = cp.FAR
        for t_on, t_off, kind, centre, quat in p.obstacles:
            if t_on <= t < t_off:
                data.mocap_pos[mocap[kind]], data.mocap_quat[mocap[kind]] = centre, quat
        data.qfrc_applied[:] = ctl.step(np.array(data.qpos), np.array(data.qvel), *p.reference(t))
        for _ in range(cp.SUBSTEPS):
            mujoco.mj_step(model, data)
            # The forces at the state the step started from: recompute them at the new state.
            mujoco.mj_forward(model, data)
            ours = cp.contact_torque(model, data)
            if ours is None or data.ncon == 0:
                continue
            theirs = contact_torque_from_contact_forces(model, data)
            scale = max(np.abs(theirs).max(), 1e-6)
            assert np.abs(ours - theirs).max() <= 1e-9 * scale + 1e-12, (t, ours, theirs)
            assert np.abs(data.qfrc_constraint - ours).max() <= 1e-9 * scale + 1e-12
            checked += 1
            largest = max(largest, np.abs(ours).max())
    assert checked > 100 and largest > 5.0, (checked, largest)


def test_the_short_benchmark_measures_what_it_reports(short):
    summary, out = short
    results = {r["condition"]: r for r in summary["results"]}
    assert list(results) == list(cp.CONDITIONS)
    rows = [r for x in summary["results"] for r in x["rows"]]
    expected = len(cp.CONDITIONS) + len(cp.IDENTIFIED)
    assert len(rows) == expected * len(cp.ESTIMATORS) * len(cp.SCHEMES)
    for name, res in results.items():
        # Each episode with an obstacle is a contact (a rebound may merge into one).
        assert len(res["events"]) >= cp.SHORT.contacts - 2, (name, len(res["events"]))
        assert res["events"][0]["link"] >= 1
        # The per-tick detector in the loop confirms what usde.detect confirms on the log; the
        # two see the same torque unless the log's is noisy.
        ticks, offline = res["per_tick"]["detected"], res["per_tick"]["offline"]
        if not cp.CONDITIONS[name].noise:
            assert ticks == offline, name
    ideal = {(r["estimator"], r["scheme"]): r for r in results["ideal"]["rows"]}
    for est in ("gmo", "mude", "usde", "ndo"):
        for scheme in ("calibrated", "scheduled"):
            r = ideal[(est, scheme)]
            assert r["misses"] == 0 and r["delay_ms"]["median"] <= 10 and r["delay_ms"]["p95"] <= 20, r
    # libfranka's static thresholds, tens of N m above the ideal residual, confirm later.
    assert ideal[("gmo", "static")]["delay_ms"]["median"] > ideal[("gmo", "calibrated")]["delay_ms"]["median"]
    # The GMO, MUDE and USDE all estimate the filtered external torque (Lemma 2): the same error,
    # a few per cent of the truth with the right model.
    for name, res in results.items():
        by = {(r["model"], r["estimator"]): r for r in res["rows"] if r["scheme"] == "scheduled"}
        for model in {m for m, _ in by}:
            errors = [by[(model, e)]["external_error_rms"] for e in ("gmo", "mude", "usde")]
            assert max(errors) <= 1.3 * min(errors), (name, model, errors)
    assert ideal[("usde", "scheduled")]["external_error_rms"] < 0.05 * ideal[("usde", "scheduled")]["external_rms"]
    # The identified model (usde identify on a contact-free log) cuts the error the mass error and
    # the friction cause.
    for name in cp.IDENTIFIED:
        by = {(r["model"], r["estimator"]): r for r in results[name]["rows"] if r["scheme"] == "scheduled"}
        for est in ("gmo", "mude", "usde"):
            assert by[("identified", est)]["external_error_rms"] < 0.5 * by[("nominal", est)]["external_error_rms"]
    # The outputs.
    saved = json.loads((out / "collision.json").read_text())
    assert len(saved["results"]) == len(cp.CONDITIONS)
    text = (out / "collision.md").read_text()
    compact, full = text.split("## Every estimator, scheme and condition")
    assert full.count("\n| ") == len(rows) + 1
    assert compact.count("\n| ") == expected + 1
    assert (out / "collision.png").stat().st_size > 20_000


def test_every_condition_has_a_folder_of_its_own():
    # Conditions run in parallel processes, each writing its nominal URDF and logs into its
    # folder: "mass +10%" and "mass -10%" once shared one, and wrote over each other.
    folders = [cp.slug(name) for name in cp.CONDITIONS]
    assert len(set(folders)) == len(folders), folders
    assert cp.slug("all (mass +10%)") == "all-mass-plus-10-pct"
