"""Hand guiding on the estimated wrench (usde.Guide on Controller.wrench) in MuJoCo
(examples/mujoco/hand_guiding.py): the tool moves as the admittance law does under the hand's
true push, stays put with nobody pushing, and comes to rest against a rigid box; with the exact
model, and with the model `usde identify` finds from a 10 % off one on a plant with friction.
And the binding: parameters refused by name, a dict or six values taken, a NaN stops the tool.
"""

import math
import pathlib
import sys

import numpy as np
import pytest

import usde

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "mujoco"))
import hand_guiding as hg  # noqa: E402

HOME = [0.0, 0.3, 0.0, -1.6, 0.0, 1.6, 0.0]


@pytest.mark.parametrize("model", ["exact", "identified"])
def test_the_tool_follows_the_law_stays_put_and_rests_on_a_wall(model, tmp_path):
    r = hg.main(["--out", str(tmp_path), "--model", model])
    assert r["law_error_linear"] <= hg.GOAL["law_error"], r
    assert r["law_error_angular"] <= hg.GOAL["law_error"], r
    assert r["peak_speed_m_s"] > 0.1, "the hand did not move the tool"
    assert r["drift_mm_s"] < hg.GOAL["drift_mm_s"], r
    # Against the box: at rest (under 2 mm/s over the last second), the wall holding the hand's
    # 20 N (less the dead band), not ringing.
    assert r["wall_speed_mm_s"] < 2.0, r
    assert 12.0 < r["wall_contact_N_mean"] < 28.0, r
    assert r["wall_contact_N_spread"] < 10.0, r
    assert (tmp_path / "guiding.png").read_bytes()[:4] == b"\x89PNG"


def test_the_binding_checks_and_stops():
    arm = usde.Arm.from_urdf(ROOT / "models/panda-like.urdf")
    for kwargs, name in [({"mass": (0.0, 0.1)}, "mass"), ({"damping": (50.0, -2.0)}, "rotational damping"),
                         ({"max_speed": (math.nan, 0.5)}, "max_speed"), ({"dead_band": (3.0,)}, "dead_band"),
                         ({"ik_damping": (0.05, 0.0)}, "epsilon")]:
        with pytest.raises(usde.Error, match=name):
            usde.Guide(arm, HOME, "flange", **kwargs)
    with pytest.raises(usde.Error, match="link"):
        usde.Guide(arm, HOME, "no_such_link")
    g = usde.Guide(arm, HOME, "flange", [0, 0, 0.1])
    q, qd, _ = g.step({"force": [10.0, 0, 0], "torque": [0, 0, 0]})
    assert np.abs(qd).max() > 0 and g.twist[0] > 0
    q2, qd2, _ = g.step([10.0, 0, 0, 0, 0, 0])
    assert np.any(q2 != q)
    q3, qd3, _ = g.step([math.nan, 0, 0, 0, 0, 0])
    assert np.array_equal(q3, q2) and not qd3.any() and not g.twist.any()
    with pytest.raises(usde.Error, match="torque"):
        g.step({"force": [1.0, 0, 0]})
    g.hold(HOME)
    assert np.array_equal(g.reference()[0], HOME)
