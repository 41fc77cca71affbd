"""Calibrate and fuse adapters end to end on synthetic validated streams (no Snakemake)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import polars as pl
import pytest
import yaml

from sightline.adapters import calibration as calibrate_adapter
from sightline.adapters import fusion as fuse_adapter
from sightline.fusion.synthetic import simulate
from sightline.provenance import read_provenance
from sightline.quaternion import from_ypr_deg

ARTIFACT_COLUMNS = [
    "t_s", "qw", "qx", "qy", "qz", "roll_deg", "pitch_deg", "yaw_deg", "azimuth_deg",
    "elevation_deg", "sigma_azimuth_deg", "sigma_elevation_deg",
    "acc_used", "mag_used", "gyro_used",
]  # fmt: skip


@pytest.fixture(scope="module")
def config(repo_root):
    return yaml.safe_load((repo_root / "config" / "config.yaml").read_text())


def write_stream(path, t, values, names):
    frame = {"line": np.arange(len(t), dtype=np.int64), "t_raw": t * 1000.0, "t_s": t}
    frame.update({n: values[:, i] for i, n in enumerate(names)})
    pl.DataFrame(frame).write_parquet(path)


def observer_files(tmp_path, with_gyro: bool):
    # phone upright, back camera looking at azimuth 60 deg true, held still
    q0 = from_ypr_deg(0.0, 90.0, -60.0)
    rec = simulate("static", duration_s=20.0, fs_hz=100.0, q0=q0, seed=21)
    v = tmp_path / "validated"
    v.mkdir(parents=True, exist_ok=True)
    write_stream(v / "acc.parquet", rec.t_s, rec.acc, ["ax_mps2", "ay_mps2", "az_mps2"])
    gyr_t = rec.t_s if with_gyro else rec.t_s[:0]
    gyr = rec.gyr if with_gyro else rec.gyr[:0]
    write_stream(v / "gyr.parquet", gyr_t, gyr, ["gx_rad_s", "gy_rad_s", "gz_rad_s"])
    mag = rec.mag.copy()
    mag[::50] = np.nan  # NaN rows are kept by validate; calibrate fills them
    write_stream(v / "mag.parquet", rec.t_s, mag, ["mx_uT", "my_uT", "mz_uT"])
    gps = pl.DataFrame(
        {
            "line": [1, 2], "t_raw": [0.0, 1000.0], "t_s": [0.0, 1.0],
            "lat_deg": [42.489, 42.489], "lon_deg": [-71.887, -71.887], "alt_m": [610.0, 611.0],
            "accuracy_m": [None, None], "provider": [None, None],
        },
        schema_overrides={"accuracy_m": pl.Float64, "provider": pl.String},
    )  # fmt: skip
    gps.write_parquet(v / "gps.parquet")
    (tmp_path / "validation.json").write_text(json.dumps({"gyroscope_present": with_gyro}))
    return rec


@pytest.mark.parametrize("with_gyro", [True, False])
def test_calibrate_then_fuse_writes_the_contract(tmp_path, config, with_gyro):
    rec = observer_files(tmp_path, with_gyro)
    v = tmp_path / "validated"
    wc = SimpleNamespace(session="s1", observer="A")
    cal_in = SimpleNamespace(
        acc=str(v / "acc.parquet"), gyr=str(v / "gyr.parquet"), mag=str(v / "mag.parquet"),
        validation=str(tmp_path / "validation.json"), mag_cal=[], gyro_cal=[],
    )  # fmt: skip
    cal_out = SimpleNamespace(
        calibrated=str(tmp_path / "calibrated.parquet"),
        applied=str(tmp_path / "calibration_applied.json"),
    )
    named = {"magnetometer": None, "gyroscope": None, "problems": []}
    calibrate_adapter.run_calibrate(
        cal_in, cal_out, SimpleNamespace(calibration=config["calibration"], named=named), wc,
        [str(tmp_path / "calibrate.log")],
    )  # fmt: skip
    applied = json.loads((tmp_path / "calibration_applied.json").read_text())
    assert applied["gyro_present"] is with_gyro
    assert applied["nan_filled"]["mag"] == 41 * 3  # values replaced (41 rows x 3 axes)
    assert "names no magnetometer calibration" in applied["magnetometer"]["note"]
    assert read_provenance(cal_out.calibrated)["stage"] == "calibrate"
    fuse_in = SimpleNamespace(
        calibrated=cal_out.calibrated, applied=cal_out.applied, gps=str(v / "gps.parquet")
    )
    fuse_out = SimpleNamespace(
        orientation=str(tmp_path / "orientation.parquet"), info=str(tmp_path / "fusion.json")
    )
    params = SimpleNamespace(
        fusion=config["fusion"], pointing_axis=[0, 0, -1], declination_deg=rec.declination_deg,
        date="2018-08-20", session_file="raw/s1/session.yaml",
    )  # fmt: skip
    fuse_adapter.run(fuse_in, fuse_out, params, wc, [str(tmp_path / "fuse.log")])
    ori = pl.read_parquet(fuse_out.orientation)
    assert ori.columns == ARTIFACT_COLUMNS
    assert ori["gyro_used"].all() is with_gyro
    mid = ori.filter((pl.col("t_s") > 2) & (pl.col("t_s") < 18))
    assert abs(mid["azimuth_deg"].mean() - 60.0) < 0.5 and abs(mid["elevation_deg"].mean()) < 0.5
    assert (mid["sigma_azimuth_deg"] > 0).all() and (mid["sigma_azimuth_deg"] < 3).all()
    info = json.loads((tmp_path / "fusion.json").read_text())
    assert info["declination_source"] == "session.yaml declination_deg"
    assert (info["note"] is None) is with_gyro
    prov = read_provenance(fuse_out.orientation)
    assert prov["params"]["gyro_used"] is with_gyro and prov["stage"] == "fuse"
    first = (tmp_path / "orientation.parquet").read_bytes(), (tmp_path / "fusion.json").read_bytes()
    fuse_adapter.run(fuse_in, fuse_out, params, wc, [str(tmp_path / "fuse.log")])
    again = (tmp_path / "orientation.parquet").read_bytes(), (tmp_path / "fusion.json").read_bytes()
    assert first == again  # same inputs, byte-identical artifacts


def test_calibrate_stops_on_a_wrong_calibration_session(tmp_path, config):
    observer_files(tmp_path, True)
    v = tmp_path / "validated"
    cal_in = SimpleNamespace(
        acc=str(v / "acc.parquet"), gyr=str(v / "gyr.parquet"), mag=str(v / "mag.parquet"),
        validation=str(tmp_path / "validation.json"), mag_cal=[], gyro_cal=[],
    )  # fmt: skip
    out = SimpleNamespace(calibrated=str(tmp_path / "c.parquet"), applied=str(tmp_path / "a.json"))
    problem = "raw/s1/session.yaml: key 'calibration.magnetometer': no session folder raw/nope"
    named = {"magnetometer": None, "gyroscope": None, "problems": [problem]}
    with pytest.raises(Exception, match="calibration.magnetometer"):
        calibrate_adapter.run_calibrate(
            cal_in, out, SimpleNamespace(calibration=config["calibration"], named=named),
            SimpleNamespace(session="s1", observer="A"), [str(tmp_path / "c.log")],
        )  # fmt: skip
