"""`usde.detect` finds what `usde detect` finds, on a log where the drive pushes against a
contact (the vertical 2R with friction in its URDF, the shoulder turning at 1 rad/s, no gravity)."""

import json
import pathlib
import re
import subprocess

import numpy as np
import pytest

import usde
from oracle import BIN

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("detect")
    text = (ROOT / "models" / "vertical-2r.urdf").read_text()
    text, n = re.subn(r'(<limit lower="-3.14" upper="3.14" effort="50" velocity="5"/>)',
                      r'\1\n    <dynamics damping="0.5" friction="0.8"/>', text, count=1)
    assert n == 1
    urdf = tmp / "arm.urdf"
    urdf.write_text(text)
    friction = 0.5 + 0.8 * np.tanh(1 / 0.01)
    t = np.arange(4001) * 1e-3
    rng = np.random.default_rng(3)

    def write(name, push1, push2):
        tau1 = friction + push1 + rng.normal(0, 0.05, t.size)
        tau2 = push2 + rng.normal(0, 0.05, t.size)
        rows = np.column_stack([t, t, 0 * t, 1 + 0 * t, 0 * t, tau1, tau2])
        path = tmp / name
        np.savetxt(path, rows, delimiter=",", header="t,q1,q2,dq1,dq2,tau1,tau2", comments="")
        return path

    free = write("free.csv", 0 * t, 0 * t)
    hit = write("hit.csv", np.where((t >= 1.5) & (t < 1.7), 2.0, 0.0), np.where((t >= 2.5) & (t < 2.6), -1.5, 0.0))
    return urdf, free, hit


def test_python_detects_as_the_command_does(logs, tmp_path):
    urdf, free, hit = logs
    arm = usde.Arm.from_urdf(urdf, gravity=[0, 0, 0], friction="use")
    ours = usde.detect(arm, hit, calibrate=free, scheduled=True, margin=1.5)
    out = tmp_path / "out"
    run = subprocess.run([BIN, "detect", "--arm", str(urdf), "--gravity", "0,0,0", "--urdf-friction", "use", "--log", str(hit),
                          "--calibrate", str(free), "--scheduled", "--margin", "1.5", "--out", str(out)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    theirs = json.loads((out / "detect.json").read_text())
    assert len(ours["contacts"]) == len(theirs["contacts"]) == 2, ours["contacts"]
    for a, b in zip(ours["contacts"], theirs["contacts"]):
        for key in ["onset", "detected", "end", "link"]:
            assert a[key] == b[key], key
        assert np.array_equal(a["peak"], b["peak"])
    assert ours["band"] == theirs["band"]
    assert [c["link"] for c in ours["contacts"]] == [0, 1]
    # Options that would be ignored, or that no contact could meet, are refused by name.
    with pytest.raises(usde.Error, match="`scheduled` calibrates a band"):
        usde.detect(arm, hit, threshold=5.0, scheduled=True)
    with pytest.raises(usde.Error, match="`scheduled` calibrates a band"):
        usde.detect(arm, hit, band=ours["band"], scheduled=True)
    with pytest.raises(usde.Error, match="`min_duration`: 1e300 s is longer than"):
        usde.detect(arm, hit, threshold=5.0, min_duration=1e300)
    # The USDE's external torque eps_hat + H_f (eq. 4) finds the same two contacts.
    lumped = usde.detect(arm, hit, "usde", calibrate=free, scheduled=True, margin=1.5)
    assert [c["link"] for c in lumped["contacts"]] == [0, 1], lumped["contacts"]
    for a, b in zip(lumped["contacts"], ours["contacts"]):
        assert abs(a["onset"] - b["onset"]) < 0.01
    # Onset within 20 ms of the push, in the noise of 0.05 N m.
    assert 1.5 <= ours["contacts"][0]["onset"] < 1.52 and 2.5 <= ours["contacts"][1]["onset"] < 2.52
    r, b = ours["residual"], ours["bands"]
    assert r.shape == b.shape == (ours["t"].size, 2) and np.all(b > 0)
    # Static thresholds, one for every joint or one each; no contact on the contact-free log.
    assert len(usde.detect(arm, hit, threshold=0.8)["contacts"]) == 2
    assert len(usde.detect(arm, hit, threshold=[0.8, 5.0])["contacts"]) == 1
    assert usde.detect(arm, free, calibrate=free)["contacts"] == []


def test_bad_requests_are_named(logs):
    urdf, free, hit = logs
    arm = usde.Arm.from_urdf(urdf, gravity=[0, 0, 0], friction="use")
    with pytest.raises(ValueError, match="give one of `threshold`"):
        usde.detect(arm, hit)
    with pytest.raises(ValueError, match="give one of `threshold`"):
        usde.detect(arm, hit, threshold=1.0, calibrate=free)
    band = usde.detect(arm, free, calibrate=free)["band"]
    with pytest.raises(ValueError, match="give one of `threshold`"):
        usde.detect(arm, hit, calibrate=free, band=band)
    with pytest.raises(ValueError, match="`band` has no \"torque\""):
        usde.detect(arm, hit, band={"base": band["base"], "velocity": band["velocity"]})
    with pytest.raises(ValueError, match=r'band\["base"\]` needs 2 entries'):
        usde.detect(arm, hit, band=dict(band, base=[1.0]))
    with pytest.raises(ValueError, match="`band` must be a dict"):
        usde.detect(arm, hit, band=[1.0, 1.0])
    with pytest.raises(ValueError, match="band.base"):
        usde.detect(arm, hit, band=dict(band, base=[float("nan"), 1.0]))
    with pytest.raises(ValueError, match="`kind`: pd estimates nothing a collision could show in"):
        usde.detect(arm, hit, "pd", threshold=1.0)
    with pytest.raises(ValueError, match="release"):
        usde.detect(arm, hit, threshold=1.0, release=0.0)
    with pytest.raises(ValueError, match="band.base"):
        usde.detect(arm, hit, threshold=[1.0, -1.0])
    with pytest.warns(UserWarning, match=r"^release 0.6 is at most 1/margin = 0.667"):
        usde.detect(arm, hit, calibrate=free, release=0.6)


def test_a_band_calibrated_once_scores_as_calibrating_again(logs):
    urdf, free, hit = logs
    arm = usde.Arm.from_urdf(urdf, gravity=[0, 0, 0], friction="use")
    for kind in ("gmo", "usde"):
        again = usde.detect(arm, hit, kind, calibrate=free, scheduled=True, margin=1.5)
        once = usde.detect(arm, hit, kind, band=again["band"])
        assert once["contacts"] and len(once["contacts"]) == len(again["contacts"]), kind
        for a, b in zip(once["contacts"], again["contacts"]):
            assert a.keys() == b.keys()
            assert all(np.array_equal(a[key], b[key]) for key in a), (kind, a, b)
        assert np.array_equal(once["bands"], again["bands"]), kind
        assert all(np.array_equal(once["band"][key], again["band"][key]) for key in ("base", "velocity", "torque"))


def test_the_per_tick_detector_finds_what_detect_finds(logs):
    urdf, free, hit = logs
    arm = usde.Arm.from_urdf(urdf, gravity=[0, 0, 0], friction="use")
    found = usde.detect(arm, hit, calibrate=free, scheduled=True)
    rows = np.loadtxt(hit, delimiter=",", skiprows=1)
    rows = rows[rows[:, 0] >= found["t"][0]]
    assert np.array_equal(rows[:, 0], found["t"])
    band = found["band"]
    detector = usde.Detector(band["base"], band["velocity"], band["torque"])
    assert detector.dof == 2
    contacts, started = [], []
    for i, t in enumerate(found["t"]):
        d = detector.step(t, found["residual"][i], qd=rows[i, 3:5], tau=rows[i, 5:7])
        assert d["in_contact"] == found["in_contact"][i]
        if d["started"]:
            started.append(t)
        if d["ended"] is not None:
            contacts.append(d["ended"])
    last = detector.finish()
    if last is not None:
        contacts.append(last)
    assert len(contacts) == len(found["contacts"]) == 2
    for a, b in zip(contacts, found["contacts"]):
        for key in ["onset", "detected", "end", "link", "joints"]:
            assert a[key] == b[key], key
        assert np.array_equal(a["peak"], b["peak"]) and np.array_equal(a["external"], b["external"])
    assert started == [c["detected"] for c in found["contacts"]]
    detector.reset()
    assert detector.finish() is None
    with pytest.raises(ValueError, match="release"):
        usde.Detector([1.0, 1.0], release=2.0)
    with pytest.raises(ValueError, match="`r` needs 2 entries"):
        usde.Detector([1.0, 1.0]).step(0.0, [1.0])


def test_a_log_of_arrays_gives_what_its_file_gives(logs):
    urdf, free, hit = logs
    arm = usde.Arm.from_urdf(urdf, gravity=[0, 0, 0], friction="use")

    def arrays(path):
        rows = np.loadtxt(path, delimiter=",", skiprows=1)
        return {"t": rows[:, 0], "q": rows[:, 1:3], "dq": rows[:, 3:5], "tau": rows[:, 5:7]}

    from_files = usde.detect(arm, hit, calibrate=free, scheduled=True)
    from_arrays = usde.detect(arm, arrays(hit), calibrate=arrays(free), scheduled=True)
    assert from_arrays["band"] == from_files["band"]
    assert np.array_equal(from_arrays["residual"], from_files["residual"])
    assert [c["onset"] for c in from_arrays["contacts"]] == [c["onset"] for c in from_files["contacts"]]
    e = usde.estimate(arm, arrays(hit), "mude")
    assert np.array_equal(e["estimate"], usde.estimate(arm, hit, "mude")["estimate"])
    # Without velocities, with a velocity filter; and bad arrays named.
    no_dq = {k: v for k, v in arrays(hit).items() if k != "dq"}
    assert usde.estimate(arm, no_dq, "gmo", velocity_filter=0.005)["estimate"].shape == (4001, 2)
    with pytest.raises(usde.LogError, match=r"`q` is 4001 x 3, expected 4001 x 2"):
        usde.estimate(arm, {**arrays(hit), "q": np.zeros((4001, 3))}, "gmo")
    with pytest.raises(usde.LogError, match="unknown key \"qdd\""):
        usde.estimate(arm, {**arrays(hit), "qdd": np.zeros((4001, 2))}, "gmo")
    with pytest.raises(usde.LogError, match="no `tau`"):
        usde.estimate(arm, {"t": arrays(hit)["t"], "q": arrays(hit)["q"]}, "gmo")
    with pytest.raises(ValueError, match="describe a file"):
        usde.estimate(arm, arrays(hit), "gmo", columns="t=t")
