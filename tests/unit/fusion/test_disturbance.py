"""The magnetic disturbance of a recording against the model (sightline.fusion.disturbance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sightline.fusion.disturbance import disturbance_deg, field_disturbance
from sightline.fusion.synthetic import EARTH_FIELD_ENU_UT, simulate

F = float(np.linalg.norm(EARTH_FIELD_ENU_UT))
INC = math.degrees(math.atan2(-EARTH_FIELD_ENU_UT[2], math.hypot(*EARTH_FIELD_ENU_UT[:2])))


def test_the_model_field_itself_is_undisturbed():
    rec = simulate("wobble", duration_s=30.0, fs_hz=100.0, seed=3)
    d = field_disturbance(rec.t_s, rec.q_true, rec.mag, F, INC)
    assert d["norm_dev_rms_uT"] < 0.1 and d["dip_dev_rms_deg"] < 0.1
    assert d["disturbance_deg"] < 0.2


def test_a_field_off_the_model_is_disturbed_by_the_formula():
    rec = simulate("wobble", duration_s=30.0, fs_hz=100.0, sigma_mag_uT=0.0, seed=3)
    d = field_disturbance(rec.t_s, rec.q_true, rec.mag * 0.9, F, INC)  # 10 % weaker
    assert d["norm_dev_rms_uT"] == pytest.approx(0.1 * F, rel=1e-3)
    assert d["dip_dev_rms_deg"] < 1e-6
    expected = math.degrees(0.1 / (math.sqrt(2) * math.cos(math.radians(INC))))
    assert d["disturbance_deg"] == pytest.approx(expected, rel=1e-3)
    assert disturbance_deg(0.0, 2.0, F, INC) == pytest.approx(
        2.0 / (math.sqrt(2) * math.cos(math.radians(INC)))
    )
    # iron in the room for a third of the recording: larger than the undisturbed recording
    iron = simulate(
        "wobble",
        duration_s=30.0,
        fs_hz=100.0,
        seed=3,
        disturbance_uT=(10.0, 0.0, 10.0),
        disturbance_span_s=(10.0, 20.0),
    )
    d2 = field_disturbance(iron.t_s, iron.q_true, iron.mag, F, INC)
    assert d2["disturbance_deg"] > 5.0
