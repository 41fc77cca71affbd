"""The field-test simulator's physics, log writer and CLI (sightline.simulate)."""

from __future__ import annotations

import copy
import gzip
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from sightline import geodesy
from sightline import quaternion as quat
from sightline.commands import simulate as simulate_cmd
from sightline.errors import ConfigError
from sightline.intersect import intersect_ls
from sightline.magnetic import earth_field
from sightline.sessions.discovery import load_session
from sightline.simulate import (
    load_scenario,
    simulate_recording,
    simulate_session,
    validate_scenario,
)
from sightline.simulate.scenario import recording_params
from sightline.simulate.sensorfusion import java_float_text

SITE = {"lat": 42.4890544777778, "lon": -71.8867415611111, "alt_m": 611.0}
DATE = "2018-08-20"

#: model overrides that switch every sensor error and log quirk off
IDEAL = {
    "accelerometer": {
        "noise_density_mg_rthz": 0.0,
        "bias_sigma_mg": 0.0,
        "bias_change_sigma_mg": 0.0,
        "resolution_mps2": 0.0,
    },
    "gyroscope": {
        "noise_density_dph_rthz": 0.0,
        "bias_sigma_dps": 0.0,
        "bias_instability_dph": 0.0,
        "resolution_rad_s": 0.0,
    },
    "magnetometer": {
        "hard_iron_uT": [0.0, 0.0, 0.0],
        "soft_iron": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "hard_iron_change_sigma_uT": 0.0,
        "noise_uT": 0.0,
        "disturbance_sigma_uT": 0.0,
        "resolution_uT": 0.0,
    },
    "tripod": {"jitter_sigma_deg": 0.0, "mount_tilt_sigma_deg": 0.0, "touch_sigma_deg": 0.0},
    "log": {"nan_fraction": 0.0, "dup_stamp_prob": 0.0, "dup_line_prob": 0.0},
}


def scenario(
    recordings: dict, kind: str = "field_test", model: dict | None = None, **extra
) -> dict:
    spec = {
        "session": "tiny",
        "kind": kind,
        "description": "SIMULATED tiny test session",
        "date": DATE,
        "site": SITE,
        "target_height_m": 1.524,
        "recordings": recordings,
        **extra,
    }
    if model is not None:
        spec["model"] = model
    return validate_scenario(spec)


def tripod(seed: int, ft: float, bearing: float, axis=(0, 0, -1), motion="tripod", dur=4.0):
    return {
        "seed": seed,
        "log": f"obs{seed}.txt.gz",
        "motion": motion,
        "pointing_axis": list(axis),
        "distance_ft": ft,
        "bearing_deg": bearing,
        "duration_s": dur,
    }


def read_log(path: Path) -> dict[str, np.ndarray]:
    opener = gzip.open if path.suffix == ".gz" else open
    rows: dict[str, list] = {}
    with opener(path, "rt") as fh:
        for line in fh:
            f = line.rstrip("\n").split("\t")
            rows.setdefault(f[1], []).append([float(x) for x in [f[0], *f[2:]]])
    return {k: np.array(v) for k, v in rows.items()}


def origin() -> tuple[float, float, float]:
    return SITE["lat"], SITE["lon"], SITE["alt_m"] + 1.524


def run_recording(spec: dict, rec_name: str):
    p = recording_params(spec, rec_name)
    return simulate_recording(spec["recordings"][rec_name], p, origin(), DATE, 1.524)


def test_java_float_text_forms():
    assert java_float_text(4.02e-4) == "4.02E-4"
    assert java_float_text(9.80665) == "9.80665"
    assert java_float_text(-0.004) == "-0.004"
    assert java_float_text(1.0) == "1.0"
    assert java_float_text(0.0) == "0.0"
    assert java_float_text(1.0e7) == "1.0E7"
    assert java_float_text(123.5) == "123.5"
    assert java_float_text(float("nan")) == "NaN"
    assert java_float_text(42.489054477777, double=True) == "42.489054477777"
    # float text round-trips to the same float32
    for v in np.random.default_rng(0).normal(0, 30, 200):
        assert np.float32(float(java_float_text(v))) == np.float32(v)


def test_static_phone_accelerometer_norm_is_g(tmp_path):
    lying = {
        "seed": 3,
        "log": "still.txt",
        "motion": "lying",
        "duration_s": 3.0,
        "heading_deg": 30.0,
    }
    spec = scenario({"main": lying}, kind="gyro_stationary", model=copy.deepcopy(IDEAL))
    data, truth, _ = run_recording(spec, "main")
    path = tmp_path / "still.txt"
    path.write_bytes(data)
    acc = read_log(path)["ACC"][:, 1:]
    g = truth["gravity_mps2"]
    assert 9.79 < g < 9.82
    assert np.allclose(np.linalg.norm(acc, axis=1), g, rtol=2e-6)
    # lying on its back: the reaction to gravity is along +z (formats.md), tilt ~0.3 deg
    assert np.all(acc[:, 2] > 0.999 * g)
    # a tripod-mounted (upright) phone: same norm, along +y
    spec2 = scenario(
        {"A": tripod(5, 100, 180), "B": tripod(6, 98, 270)}, model=copy.deepcopy(IDEAL)
    )
    data, truth, _ = run_recording(spec2, "A")
    path.write_bytes(data)
    acc = read_log(path)["ACC"][:, 1:]
    assert np.allclose(np.linalg.norm(acc, axis=1), g, rtol=2e-6)
    assert np.all(acc[:, 1] > 0.999 * g)


def test_static_phone_with_default_errors_reads_g_plus_bias(tmp_path):
    lying = {"seed": 4, "log": "still.txt", "motion": "lying", "duration_s": 5.0}
    spec = scenario({"main": lying}, kind="gyro_stationary")
    data, truth, _ = run_recording(spec, "main")
    path = tmp_path / "still.txt"
    path.write_bytes(data)
    d = read_log(path)
    acc = d["ACC"][:, 1:]
    mean = np.nanmean(acc, axis=0)
    bias = np.array(truth["biases"]["accelerometer_mps2"])
    assert np.isnan(acc[:, 0]).mean() < 0.1
    # mean specific force = gravity reaction (+z, tilt <1 deg) + bias, within noise / sqrt(N)
    assert np.linalg.norm(mean - bias - [0.0, 0.0, truth["gravity_mps2"]]) < 0.2
    gyr = np.nanmean(d["GYR"][:, 1:], axis=0)
    assert np.allclose(gyr, truth["biases"]["gyroscope_rad_s"], atol=1.5e-3)


@pytest.mark.parametrize(
    ("axis", "motion", "bearing"),
    [
        ((0, 0, -1), "tripod", 180.0),
        ((0, 1, 0), "flat_tripod", 135.0),
        ((0, 0, -1), "tripod", 270.0),
    ],
)
def test_ecompass_heading_is_true_azimuth_minus_declination(tmp_path, axis, motion, bearing):
    spec = scenario(
        {"A": tripod(11, 94, bearing, axis, motion), "B": tripod(12, 98, 270)},
        model=copy.deepcopy(IDEAL),
    )
    data, truth, _ = run_recording(spec, "A")
    path = tmp_path / "a.txt"
    path.write_bytes(data)
    d = read_log(path)
    acc, mag = np.mean(d["ACC"][:, 1:], axis=0), np.mean(d["MAG"][:, 1:], axis=0)
    up = acc / np.linalg.norm(acc)  # device-frame up (specific force at rest)
    east = np.cross(mag, up)
    east /= np.linalg.norm(east)
    north = np.cross(up, east)  # magnetic north in device axes
    a = np.asarray(axis, float)
    heading = np.degrees(np.arctan2(a @ east, a @ north))
    decl = earth_field(*origin(), DATE).declination_deg
    assert abs(truth["aim"]["azimuth_deg"] - bearing) < 1e-9
    assert abs(geodesy.wrap_deg(heading - (bearing - decl))) < 1e-3


def test_oracle_intersection_is_the_target(tmp_path):
    recs = {
        "A": tripod(21, 92, 210, dur=10.0),
        "B": {**tripod(22, 98, 270, motion="hand"), "duration_s": 8.0},
        "C": tripod(23, 94, 135, axis=(0, 1, 0), motion="flat_tripod"),
    }
    spec = scenario(recs)
    truth_path = tmp_path / "truth.json"
    simulate_session(spec, tmp_path / "tiny", truth_path)
    truth = json.loads(truth_path.read_text())
    pts = np.array([o["position"]["enu_m"] for o in truth["observers"].values()])
    az = np.array([o["aim"]["azimuth_deg"] for o in truth["observers"].values()])
    el = np.array([o["aim"]["elevation_deg"] for o in truth["observers"].values()])
    sol = intersect_ls(pts, geodesy.azel_to_enu(az, el))
    assert np.linalg.norm(sol.point_m - truth["target"]["enu_m"]) < 1e-6
    assert truth["oracle"]["error_m"] < 1e-6
    # geodetic: the same point
    llh = geodesy.enu_to_geodetic(sol.point_m, *origin())
    assert (
        geodesy.haversine_m(llh[0], llh[1], truth["target"]["lat_deg"], truth["target"]["lon_deg"])
        < 1e-6
    )
    # positions from the surveyed geometry: A 92 ft from the target, looking 210 deg
    assert np.hypot(*pts[0][:2]) == pytest.approx(92 * 0.3048, abs=1e-9)
    # the realised mean pointing of the jittered tripod (between the start/stop taps) is the aim
    a = truth["observers"]["A"]
    assert abs(geodesy.wrap_deg(a["pointing_mean"]["azimuth_deg"] - 210.0)) < 0.05
    assert a["pointing_mean"]["aimed_from_s"] == pytest.approx(1.5, abs=0.01)
    # the hand-held observer's pointing wanders by about the configured sway
    series = truth["observers"]["B"]["series"]
    t = np.array(series["t_s"])
    ok = (t > 4.0) & (t < 5.0)
    wander = geodesy.wrap_deg(np.array(series["azimuth_deg"])[ok] - 270.0)
    assert 0.05 < np.abs(wander).max() < 4.0


def _walk_speeds(m) -> np.ndarray:
    """Horizontal speed (m/s) of a simulated motion's nominal path, per sample."""
    v = np.diff(m.pos_enu_m[:, :2], axis=0) / np.diff(m.t_s)[:, None]
    return np.linalg.norm(v, axis=1)


def test_a_log_too_short_for_the_trip_turns_the_walker_back_early_never_faster():
    walker = {**tripod(33, 100, 180, motion="hand"), "motion": "walk", "duration_s": 20.0}
    walker["toward"] = {"distance_m": 1000.0, "bearing_deg": 270}
    spec = scenario({"A": walker, "B": tripod(34, 1000 / 0.3048, 270, dur=20.0)})
    _, _, m = run_recording(spec, "A")
    speed = recording_params(spec, "A")["walk"]["speed_mps"]
    # smooth starts and stops: the peak is 1.5 times the mean speed (plus the hand's sway)
    assert _walk_speeds(m).max() < 1.5 * speed + 0.3
    start = m.pos_enu_m[0, :2]
    reach = np.linalg.norm(m.pos_enu_m[:, :2] - start, axis=1).max()
    assert reach == pytest.approx(speed * (20.0 - 3 * 4.0) / 2, rel=0.1)
    assert np.linalg.norm(m.pos_enu_m[-1, :2] - start) < 0.2  # came back


def test_walk_moves_toward_the_other_observer_and_back():
    walker = {**tripod(31, 100, 180, motion="hand"), "motion": "walk", "duration_s": 125.0}
    walker["toward"] = {"distance_ft": 98, "bearing_deg": 270}
    spec = scenario({"A": walker, "B": tripod(32, 98, 270, dur=125.0)})
    _, truth, m = run_recording(spec, "A")
    start = m.pos_enu_m[0, :2]
    far = m.pos_enu_m[np.argmax(np.linalg.norm(m.pos_enu_m[:, :2] - start, axis=1)), :2]
    b = geodesy.surveyed_position_enu(98 * 0.3048, 270.0)
    assert np.linalg.norm(far - start) == pytest.approx(0.75 * np.linalg.norm(b - start), rel=0.05)
    assert np.linalg.norm(m.pos_enu_m[-1, :2] - start) < 0.2  # came back
    # aimed at the target throughout (NaN only while raising / lowering the phone)
    aimed = np.isfinite(m.aim_enu[:, 0])
    axis_enu = quat.rotate(m.q[aimed], np.broadcast_to([0.0, 0.0, -1.0], (int(aimed.sum()), 3)))
    cosang = np.sum(axis_enu * m.aim_enu[aimed], axis=1)
    assert np.degrees(np.arccos(np.clip(cosang, -1, 1))).max() < 8.0


def test_gps_offset_and_spread_follow_the_model(tmp_path):
    rec = {"seed": 41, "log": "m.txt", "motion": "lying", "duration_s": 61.0, "streams": ["GPS"]}
    rec["model"] = {
        "gps": {"bias_enu_m": [2.0506, -2.0506, 0.0], "sigma_enu_m": [0.735, 0.258, 1.0]}
    }
    spec = scenario({"main": rec}, kind="gps_static", target_height_m=0.0)
    p = recording_params(spec, "main")
    data, truth, _ = simulate_recording(
        rec, p, (SITE["lat"], SITE["lon"], SITE["alt_m"]), DATE, 0.0
    )
    path = tmp_path / "m.txt"
    path.write_bytes(data)
    gps = read_log(path)["GPS"]
    assert set(read_log(path)) == {"GPS"}
    assert 55 <= gps.shape[0] <= 61
    assert np.all(np.diff(gps[:, 0]) > 900)  # ~1 Hz
    enu = geodesy.geodetic_to_enu(
        gps[:, 1], gps[:, 2], gps[:, 3], SITE["lat"], SITE["lon"], SITE["alt_m"]
    )
    mean = enu.mean(axis=0)
    offset = np.hypot(mean[0], mean[1])
    assert offset == pytest.approx(2.9, abs=0.6)
    assert 90 < np.degrees(np.arctan2(mean[0], mean[1])) % 360 < 180  # south-east
    assert truth["gps"]["bias_enu_m"][:2] == [2.0506, -2.0506]


def test_log_realism_quirks(tmp_path):
    rec = tripod(51, 100, 180, dur=30.0)
    rec["model"] = {"log": {"dup_stamp_prob": 0.01, "dup_line_prob": 0.005}}
    spec = scenario({"A": rec, "B": tripod(52, 98, 270)})
    data, truth, _ = run_recording(spec, "A")
    text = data.decode()
    lines = text.splitlines()
    stamps = np.array([int(s.split("\t")[0]) for s in lines])
    tags = np.array([s.split("\t")[1] for s in lines])
    assert stamps[0] > 3_600_000  # boot-time milliseconds, not Unix time
    assert stamps[0] < 1e11
    assert np.sum(np.diff(stamps) < 0) > 0  # not strictly time-ordered across tags
    for tag in ("ACC", "GYR", "MAG"):
        st = stamps[tags == tag]
        assert np.all(np.diff(st) >= 0)  # but in order within a tag
        assert np.sum(np.diff(st) == 0) > 0  # repeated stamps occur
        rate = (st.size - 1) / ((st[-1] - st[0]) / 1000.0)
        assert 90 < rate < 102
        nan = np.mean([("NaN" in s) for s in np.array(lines)[tags == tag]])
        assert 0.005 < nan < 0.05
    assert len(lines) > len(set(lines))  # exact duplicate lines occur
    assert "E-" in text  # Java exponent text for small values
    assert 0 < truth["log_stats"]["duplicate_lines"] <= len(lines) - len(set(lines))


def test_truncated_last_line():
    rec = tripod(61, 100, 180, dur=2.0)
    rec["model"] = {"log": {"truncate_last_line": True}}
    spec = scenario({"A": rec, "B": tripod(62, 98, 270)})
    data, _, _ = run_recording(spec, "A")
    assert not data.endswith(b"\n")


def write_scenario(path: Path, spec: dict) -> Path:
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def run_cli(argv: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser()
    simulate_cmd.add_arguments(parser)
    return simulate_cmd.run(parser.parse_args(argv))


def test_cli_regeneration_is_byte_identical_and_session_validates(tmp_path):
    spec = scenario(
        {
            "A": tripod(71, 100, 180, dur=3.0),
            "B": {**tripod(72, 98, 270, motion="hand"), "duration_s": 4.0},
        },
        paper_ref="deg90_tripod",
        pairing="elapsed",
        window_s=[0.5, 2.5],
        calibration={"magnetometer": "mag_sweep_clean"},
    )
    path = write_scenario(tmp_path / "tiny.yaml", spec)
    outs = []
    for run in ("one", "two"):
        out = tmp_path / run / "tiny"
        assert run_cli([str(path), str(out), "--truth", str(tmp_path / run / "tiny.json")]) == 0
        outs.append(out)
    files = sorted(p.name for p in outs[0].iterdir())
    assert files == ["obs71.txt.gz", "obs72.txt.gz", "session.yaml"]
    for name in files:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes()
    assert (tmp_path / "one/tiny.json").read_bytes() == (tmp_path / "two/tiny.json").read_bytes()
    gz = (outs[0] / "obs71.txt.gz").read_bytes()
    assert gz[4:8] == b"\0\0\0\0"  # gzip mtime 0
    assert gz[3] & 0x08 == 0  # no file name in the header
    session = load_session(outs[0])
    assert session.ok, session.error
    assert session.spec["simulated"] is True
    assert session.spec["paper_ref"] == "deg90_tripod"
    assert "declination_deg" not in session.spec
    assert session.spec["observers"]["A"]["surveyed"] == {"distance_m": 30.48, "bearing_deg": 180.0}
    # the truth file stays outside the session folder by default
    assert run_cli([str(path), str(tmp_path / "three" / "tiny")]) == 0
    assert (tmp_path / "three" / "tiny.truth.json").is_file()
    assert not list((tmp_path / "three" / "tiny").glob("*.json"))


def test_calibration_session_yaml_validates(tmp_path):
    rec = {"seed": 81, "log": "marker.txt", "motion": "lying", "duration_s": 3.0}
    spec = scenario({"main": rec}, kind="gps_static", target_height_m=0.0, declination=-14.3)
    simulate_session(spec, tmp_path / "cal", tmp_path / "cal.json")
    session = load_session(tmp_path / "cal")
    assert session.ok, session.error
    assert session.spec["truth"] == {"lat": SITE["lat"], "lon": SITE["lon"]}
    assert session.spec["declination_deg"] == -14.3


def test_scenario_errors_name_the_key(tmp_path):
    good = {"A": tripod(1, 100, 180), "B": tripod(2, 98, 270)}
    with pytest.raises(ConfigError, match="accelerometer.*unknown key 'noise'"):
        scenario(good, model={"accelerometer": {"noise": 1.0}})
    with pytest.raises(ConfigError, match="recordings.A.motion"):
        scenario({"A": {**tripod(1, 100, 180), "motion": "jog"}, "B": tripod(2, 98, 270)})
    with pytest.raises(ConfigError, match="two or more observers"):
        scenario({"A": tripod(1, 100, 180)})
    bad = tmp_path / "bad.yaml"
    bad.write_text("session: x\nkind: field_test\ndate: 2018-08-20\n")
    with pytest.raises(ConfigError, match="quoted string"):
        load_scenario(bad)


def test_speaker_interference_stretches_the_sweep(tmp_path):
    def sweep(seed, interference):
        rec = {
            "seed": seed,
            "log": "s.txt",
            "motion": "sweep",
            "duration_s": 60.0,
            "streams": ["MAG"],
        }
        rec["model"] = {"magnetometer": {"interference": interference}}
        spec = scenario({"main": rec}, kind="magnetometer_sweep", target_height_m=0.0)
        data, truth, _ = run_recording(spec, "main")
        (tmp_path / "s.txt").write_bytes(data)
        m = read_log(tmp_path / "s.txt")["MAG"][:, 1:]
        return np.ptp(m[np.isfinite(m).all(axis=1)], axis=0), truth

    clean, t_clean = sweep(91, "none")
    speaker, t_speaker = sweep(91, "speaker")
    intensity = earth_field(*origin(), DATE).intensity_uT
    assert np.all(clean > 0.9 * 2 * intensity * 0.98) and np.all(clean < 2 * intensity * 1.05)
    ratio = speaker / clean
    assert ratio == pytest.approx([1.8458, 1.7382, 1.2466], rel=0.1)
    assert (
        t_speaker["biases"]["magnetometer_hard_iron_uT"][0]
        < t_clean["biases"]["magnetometer_hard_iron_uT"][0] - 10
    )
