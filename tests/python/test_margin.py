"""The calibration recipe of docs/detect.md, tried as a new user would (issue 31): calibrate on
contact-free logs of a kind of motion, then run the detector on other contact-free logs of the
same kind, where every contact is a false alarm. MuJoCo is the plant (examples/mujoco/
margin_panda.py, collision_panda.py's arm, loop and motion), in the condition where the band is
narrowest (the ideal drive: the residual is the model's and the filter's alone)."""

import pathlib
import sys

import pytest

pytest.importorskip("mujoco")

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "mujoco"))
import margin_panda  # noqa: E402


def test_the_documented_recipe_gives_no_false_alarm_where_a_margin_of_one_and_a_half_did():
    result = margin_panda.study("ideal", calibration_logs=(1, 2), held_out=5, margins=(1.5, 2.0))
    for scheme in ("scheduled", "calibrated"):
        # The recipe: two contact-free logs, margin 2. Measured 0 in 149 s (2026-12-24).
        alarms, seconds = result[(scheme, 2, 2.0)]
        assert alarms == 0 and seconds > 140, (scheme, alarms, seconds)
    # What a new user met before (7 in 29 s on a log of their own): one log at margin 1.5.
    # Measured 8 in 149 s with the largest-residual band, 1 with the scheduled one.
    alarms, _ = result[("calibrated", 1, 1.5)]
    assert alarms >= 3, alarms
