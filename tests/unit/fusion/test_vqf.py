"""VQF as a pipeline method (fusion.method vqf_offline / vqf) on synthetic motion."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from sightline.errors import LogError
from sightline.fusion import angle_deg, fuse
from sightline.fusion.pointing import orientation_columns
from sightline.fusion.synthetic import simulate
from sightline.fusion.vqf import sample_period_s, turn_to_true_north


@pytest.fixture(scope="module")
def fusion_cfg(repo_root):
    return yaml.safe_load((repo_root / "config" / "config.yaml").read_text())["fusion"]


@pytest.mark.parametrize("method", ["vqf_offline", "vqf"])
def test_vqf_methods_track_known_motion_in_true_north(fusion_cfg, method):
    rec = simulate("wobble", duration_s=60.0, fs_hz=100.0, seed=4)
    res = fuse(
        rec.t_s, rec.gyr, rec.acc, rec.mag, {**fusion_cfg, "method": method}, rec.declination_deg
    )
    err = angle_deg(res.q, rec.q_true)
    assert np.median(err[1000:]) < 2.0, np.median(err[1000:])
    # no covariance of its own: NaN, so the pose stage uses pose.default_sigma_*_deg
    assert np.isnan(res.cov).all() and res.info["method"] == method
    cols = orientation_columns(rec.t_s, res.q, res.cov, [0.0, 0.0, -1.0])
    assert np.isnan(cols["sigma_azimuth_deg"]).all() and np.isfinite(cols["azimuth_deg"]).all()
    # the declination is applied: without it the heading is off by it
    wrong = fuse(rec.t_s, rec.gyr, rec.acc, rec.mag, {**fusion_cfg, "method": method}, 0.0)
    off = np.median(angle_deg(wrong.q, rec.q_true)[1000:])
    assert abs(off - abs(rec.declination_deg)) < 2.0


def test_vqf_needs_a_gyroscope_and_a_uniform_grid(fusion_cfg):
    rec = simulate("static", duration_s=5.0, fs_hz=50.0)
    with pytest.raises(LogError, match="gyroscope"):
        fuse(rec.t_s, None, rec.acc, rec.mag, {**fusion_cfg, "method": "vqf"}, 0.0)
    t = rec.t_s.copy()
    t[10:] += 0.05
    with pytest.raises(LogError, match="uniform"):
        sample_period_s(t)


def test_turn_to_true_north_is_clockwise():
    q = np.array([[1.0, 0.0, 0.0, 0.0]])  # device y -> magnetic north
    from sightline.quaternion import rotate

    y = rotate(turn_to_true_north(q, 10.0), np.array([0.0, 1.0, 0.0]))[0]
    az = np.degrees(np.arctan2(y[0], y[1]))
    assert abs(az - 10.0) < 1e-9
