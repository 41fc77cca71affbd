"""Field-test metrics, GPS-on-a-marker statistics, the summary table and the stage adapters."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace as NS

import numpy as np
import polars as pl
import pytest
import yaml

from sightline import quaternion as quat
from sightline.adapters.field import intersect as fa_intersect
from sightline.adapters.field import pair as fa_pair
from sightline.adapters.field import pose as fa_pose
from sightline.adapters.field import reports as fa_reports
from sightline.field.gps_static import compass_direction, gps_static_stats
from sightline.field.metrics import cep_column, circular_mean_deg, observer_stats, solution_stats
from sightline.field.session import paper_entry
from sightline.field.tables import session_metrics, summary_table
from sightline.geodesy import (
    azel_to_enu,
    enu_to_azel,
    enu_to_geodetic,
    geodetic_to_enu,
    surveyed_position_enu,
)
from sightline.provenance import read_provenance
from sightline.records import relative
from sightline.settings.field import Metrics

TARGET = (42.4890544777778, -71.8867415611111, 611.0)


def _sols(e, n, included=None, cov=1.0):
    k = len(e)
    inc = np.ones(k, bool) if included is None else np.asarray(included)
    return pl.DataFrame(
        {
            "e_m": np.asarray(e, float),
            "n_m": np.asarray(n, float),
            "u_m": np.zeros(k),
            "cov_ee_m2": np.full(k, cov),
            "cov_nn_m2": np.full(k, 4 * cov),
            "angle_deg": np.full(k, 90.0),
            "dt_max_s": np.zeros(k),
            "included": inc,
            "behind_observer": ~inc,
            "near_parallel": np.zeros(k, bool),
            "finite": np.ones(k, bool),
        }
    )


def test_cep_column_names():
    assert [cep_column(x) for x in (0.5, 0.95, 0.999)] == ["cep50_m", "cep95_m", "cep99p9_m"]


def test_solution_stats_of_a_known_cloud(rng):
    e = 3.0 + rng.normal(0, 0.4, 5000)
    n = -4.0 + rng.normal(0, 1.2, 5000)
    inc = np.ones(5000, bool)
    inc[:10] = False
    e[:10] = 1e3  # excluded outliers must not count
    st = solution_stats(_sols(e, n, inc), TARGET, TARGET, [0.5, 0.95])
    assert st["n_epochs"] == 4990 and st["n_behind_observer"] == 10
    assert st["sigma_lon_m"] == pytest.approx(0.4, rel=0.05)
    assert st["sigma_lat_m"] == pytest.approx(1.2, rel=0.05)
    assert st["abs_error_m"] == pytest.approx(5.0, abs=0.05)  # Haversine of (3, -4) m
    assert st["error_e_m"] == pytest.approx(3.0, abs=0.03)
    assert st["error_n_m"] == pytest.approx(-4.0, abs=0.05)
    back = geodetic_to_enu(st["mean_lat_deg"], st["mean_lon_deg"], TARGET[2], *TARGET).ravel()
    np.testing.assert_allclose(back[:2], [3.0, -4.0], atol=0.05)
    r = np.hypot(e[10:], n[10:])
    assert st["cep50_m"] == pytest.approx(np.median(r), rel=1e-9)
    assert st["cep95_m"] == pytest.approx(np.quantile(r, 0.95), rel=1e-9)
    assert st["pred_sigma_lon_m"] == pytest.approx(1.0) and st["pred_sigma_lat_m"] == 2.0
    assert st["ellipse_a_m"] == pytest.approx(1.2, rel=0.05)
    assert st["ellipse_azimuth_deg"] == pytest.approx(0.0, abs=3.0) or st[
        "ellipse_azimuth_deg"
    ] == pytest.approx(180.0, abs=3.0)
    no_truth = solution_stats(_sols(e, n, inc), TARGET, None, [0.5])
    assert math.isnan(no_truth["abs_error_m"]) and no_truth["cep_about"] == "mean"
    empty = solution_stats(_sols(e[:3], n[:3], [False] * 3), TARGET, TARGET, [0.5])
    assert empty["n_epochs"] == 0 and math.isnan(empty["sigma_lat_m"])


def test_circular_mean_wraps():
    assert circular_mean_deg(np.array([359.0, 1.0, 3.0])) == pytest.approx(1.0)


def test_observer_stats_angle_error_and_distance(rng):
    surveyed = {"distance_m": 30.0, "bearing_deg": 180.0}
    true_en = surveyed_position_enu(30.0, 180.0)  # 30 m north of the target
    bias = np.array([3.0, 6.0])
    en = true_en + bias + rng.normal(0, 0.5, (60, 2))
    geo = enu_to_geodetic(np.column_stack([en, np.zeros(60)]), *TARGET)
    fixes = pl.DataFrame(
        {"t_s": np.arange(60.0), "lat_deg": geo[:, 0], "lon_deg": geo[:, 1], "alt_m": geo[:, 2]}
    )
    pose = pl.DataFrame(
        {
            "azimuth_deg": 182.0 + rng.normal(0, 0.3, 500),
            "elevation_deg": np.full(500, 1.0),
            "sigma_azimuth_deg": np.full(500, 0.5),
        }
    )
    st = observer_stats(fixes, pose, TARGET, TARGET, surveyed)
    assert st["n_fixes"] == 60
    assert st["gps_sigma_lat_m"] == pytest.approx(0.5, rel=0.25)
    assert st["gps_dist_m"] == pytest.approx(np.hypot(3.0, 36.0), abs=0.2)
    assert st["surveyed_dist_m"] == 30.0
    bearing = math.degrees(math.atan2(-3.0, -36.0)) % 360  # mean GPS point -> target
    assert st["bearing_gps_deg"] == pytest.approx(bearing, abs=0.3)
    assert st["angle_error_gps_deg"] == pytest.approx(182.0 - bearing, abs=0.3)
    assert st["angle_error_surveyed_deg"] == pytest.approx(2.0, abs=0.05)
    assert st["gps_offset_e_m"] == pytest.approx(3.0, abs=0.2)
    assert st["gps_offset_n_m"] == pytest.approx(6.0, abs=0.2)
    assert st["mean_elevation_deg"] == pytest.approx(1.0)


def test_gps_static_southeast_offset(rng):
    assert [compass_direction(a) for a in (0, 44, 135, 200, 300, 350)] == [
        "north",
        "northeast",
        "southeast",
        "south",
        "northwest",
        "north",
    ]
    off = 2.9 * np.array([np.sin(np.radians(135)), np.cos(np.radians(135))])
    en = off + rng.normal(0, 1, (400, 2)) * np.array([0.735, 0.258])
    geo = enu_to_geodetic(np.column_stack([en, np.zeros(400)]), *TARGET)
    gps = pl.DataFrame(
        {
            "t_s": np.arange(400) * 0.15,
            "lat_deg": geo[:, 0],
            "lon_deg": geo[:, 1],
            "alt_m": geo[:, 2],
            "accuracy_m": np.full(400, 4.0),
        }
    )
    st = gps_static_stats(gps, TARGET[0], TARGET[1], [0.5, 0.95])
    assert st["direction"] == "southeast"
    assert st["mean_offset_m"] == pytest.approx(2.9, abs=0.1)
    assert st["sigma_lat_m"] == pytest.approx(0.258, rel=0.1)
    assert st["sigma_lon_m"] == pytest.approx(0.735, rel=0.1)
    assert st["mean_accuracy_m"] == 4.0 and st["n_fixes"] == 400


def test_paper_entry_follows_same_as(paper_values):
    portrait = paper_entry(paper_values, "deg90_portrait")
    assert portrait == paper_entry(paper_values, "deg90_tripod")
    assert portrait["sigma"] == [0.389, 0.401] and portrait["haversine_error_m"] == 3.8
    assert paper_entry(paper_values, None) is None
    assert paper_entry(paper_values, "no_such_test") is None


def _metrics_frame(session, methods, observers=("A", "B")):
    sid = "+".join(observers)
    rows = []
    for m in methods:
        for pos in ("gps", "surveyed"):
            rows.append(
                {
                    "session": session,
                    "set_id": sid,
                    "method": m,
                    "positions": pos,
                    "n_epochs": 10,
                    "n_solutions": 12,
                    "sigma_lat_m": 1.0,
                    "sigma_lon_m": 2.0,
                    "abs_error_m": 3.0 if pos == "gps" else 0.5,
                    "cep50_m": 1.0,
                    "cep95_m": 2.0,
                    "pred_sigma_lat_m": 1.1,
                    "pred_sigma_lon_m": 2.1,
                    "angle_deg": 90.0,
                }
            )
    return pl.DataFrame(rows)


def test_summary_table_one_row_per_session_and_method(paper_values):
    metrics = {
        "zeta": _metrics_frame("zeta", ["ls3d", "2d"]),
        "alpha": _metrics_frame("alpha", ["2d", "ls3d", "ls3d_weighted"]),
    }
    obs = {"zeta": ["A", "B"], "alpha": ["A", "B"]}
    refs = {"zeta": "deg90_portrait", "alpha": None}
    failed = {"broken": {"failed_stage": "check_session", "error": "raw/broken/session.yaml: x"}}
    df = summary_table(metrics, obs, refs, paper_values, failed)
    assert df.select("session", "method").rows() == [
        ("alpha", "2d"),
        ("alpha", "ls3d"),
        ("alpha", "ls3d_weighted"),
        ("broken", None),
        ("zeta", "2d"),
        ("zeta", "ls3d"),
    ]
    for col in (
        "session",
        "method",
        "n_epochs",
        "sigma_lat_m",
        "sigma_lon_m",
        "abs_error_m",
        "paper_sigma_lat_m",
        "paper_sigma_lon_m",
        "paper_abs_error_m",
        "paper_ref",
    ):
        assert col in df.columns
    z = df.filter(pl.col("session") == "zeta").row(0, named=True)
    assert (z["paper_sigma_lat_m"], z["paper_sigma_lon_m"], z["paper_abs_error_m"]) == (
        0.389,
        0.401,
        3.8,
    )
    assert z["surveyed_abs_error_m"] == 0.5 and z["n_excluded"] == 2
    b = df.filter(pl.col("session") == "broken").row(0, named=True)
    assert b["status"] == "failed" and "session.yaml" in b["error"]
    assert b["failed_stage"] == "check_session"


# --------------------------------------------------------------------------------------------
# the adapters end to end on synthetic upstream artifacts (no snakemake)
# --------------------------------------------------------------------------------------------


def _observer_files(folder: Path, distance_m, bearing_deg, gps_bias, seed, seconds=20.0):
    """orientation.parquet and validated/gps.parquet of a phone on a tripod (camera aimed)."""
    rng = np.random.default_rng(seed)
    en = surveyed_position_enu(distance_m, bearing_deg)
    t = np.arange(0, seconds, 0.02)
    az = bearing_deg + rng.normal(0, 0.4, len(t))
    d = azel_to_enu(az, np.zeros_like(az))
    z_col = -d  # the back camera (-z) looks along d, the top edge (+y) up
    y_col = np.broadcast_to([0.0, 0.0, 1.0], d.shape)
    q = quat.from_matrix(np.stack([np.cross(y_col, z_col), y_col, z_col], axis=-1))
    a, e = enu_to_azel(quat.rotate(q, np.array([0.0, 0.0, -1.0])))
    ori = pl.DataFrame(
        {
            "t_s": t,
            "qw": q[:, 0],
            "qx": q[:, 1],
            "qy": q[:, 2],
            "qz": q[:, 3],
            "azimuth_deg": a,
            "elevation_deg": e,
            "sigma_azimuth_deg": np.full(len(t), 0.4),
            "sigma_elevation_deg": np.full(len(t), 0.4),
        }
    )
    tg = np.arange(0, seconds, 1.0) + 0.3
    pos = np.column_stack(
        [en + gps_bias + rng.normal(0, 0.3, (len(tg), 2)), rng.normal(0, 1, len(tg))]
    )
    geo = enu_to_geodetic(pos, *TARGET)
    gps = pl.DataFrame(
        {
            "line": np.arange(len(tg)),
            "t_raw": tg * 1e3,
            "t_s": tg,
            "lat_deg": geo[:, 0],
            "lon_deg": geo[:, 1],
            "alt_m": geo[:, 2],
            "accuracy_m": np.full(len(tg), 3.0),
            "provider": ["gps"] * len(tg),
        }
    )
    (folder / "validated").mkdir(parents=True, exist_ok=True)
    ori.write_parquet(folder / "orientation.parquet")
    gps.write_parquet(folder / "validated" / "gps.parquet")


def test_adapters_chain_pose_to_summary(tmp_path, repo_root):
    cfg = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())
    inter, rep = tmp_path / "intermediate" / "s1", tmp_path / "reports" / "field_tests"
    geometry = {"A": (30.48, 180.0, (1.0, 3.0)), "B": (29.87, 270.0, (0.5, -1.0))}
    for i, (o, (dist, b, bias)) in enumerate(geometry.items()):
        _observer_files(inter / o, dist, b, np.array(bias), seed=i)
    w = NS(session="s1")
    gps_files = [str(inter / o / "validated/gps.parquet") for o in geometry]
    poses = [str(inter / o / "pose.parquet") for o in geometry]
    for o in geometry:
        fa_pose.run_pose(
            {
                "orientation": str(inter / o / "orientation.parquet"),
                "gps": str(inter / o / "validated/gps.parquet"),
                "gps_all": gps_files,
            },
            [str(inter / o / "pose.parquet")],
            {"pose": cfg["pose"]},
            NS(session="s1", observer=o),
            [str(inter / o / "pose.log")],
        )
    sess = {
        "session": "s1",
        "observers": ["A", "B"],
        "mode": "elapsed",
        "tolerance_s": None,
        "window_s": [2, 18],
        "clock_offset_s": {"A": 0, "B": 0},
        "target": {"lat": TARGET[0], "lon": TARGET[1], "alt_m": TARGET[2]},
        "surveyed": {o: {"distance_m": v[0], "bearing_deg": v[1]} for o, v in geometry.items()},
        "paper_ref": "deg90_tripod",
        "description": "synthetic",
    }
    pair_out = NS(pairs=str(inter / "pairs.parquet"), report=str(inter / "pairing.json"))
    fa_pair.run_pair(
        {"poses": poses, "validation": []},
        pair_out,
        {"pairing": cfg["pairing"], "session": sess},
        w,
        [str(inter / "pair.log")],
    )
    isect_out = NS(intersections=str(inter / "i.parquet"), counts=str(inter / "counts.json"))
    fa_intersect.run_intersect(
        {"pairs": pair_out.pairs, "poses": poses},
        isect_out,
        {"intersection": cfg["intersection"], "session": sess},
        w,
        [str(inter / "intersect.log")],
    )
    out = NS(
        **{
            k: str(rep / "s1" / v)
            for k, v in {
                "metrics_csv": "metrics.csv",
                "metrics_html": "metrics.html",
                "observers_csv": "observers.csv",
                "comparison_csv": "comparison.csv",
                "figure": "intersections.png",
                "geojson": "target.geojson",
            }.items()
        }
    )
    paper = str(repo_root / "data" / "paper_values.yaml")
    fa_reports.run_metrics(
        {
            "intersections": isect_out.intersections,
            "pairs": pair_out.pairs,
            "poses": poses,
            "gps": gps_files,
            "paper_values": paper,
        },
        out,
        {"metrics": cfg["metrics"], "intersection": cfg["intersection"], "session": sess},
        w,
        [str(inter / "m.log")],
    )
    summ = NS(
        csv=str(rep / "summary.csv"),
        html=str(rep / "summary.html"),
        overview=str(rep / "overview.png"),
    )
    fa_reports.run_summary(
        {"metrics": [out.metrics_csv], "observers": [out.observers_csv], "paper_values": paper},
        summ,
        {
            "sessions": ["s1"],
            "observers": {"s1": ["A", "B"]},
            "paper_refs": {"s1": "deg90_tripod"},
            "failed": {},
        },
        [str(rep / "s.log")],
    )

    pose = pl.read_parquet(poses[0])
    assert pose["t_s"][1] - pose["t_s"][0] == pytest.approx(1 / cfg["pose"]["output_rate_hz"])
    prov = read_provenance(poses[0])
    assert (
        prov["stage"] == "pose" and prov["params"]["interpolation"] == cfg["pose"]["interpolation"]
    )
    # recorded relative to the working directory (sightline.records.relative)
    expected = {str(inter / "A/orientation.parquet"), *gps_files}
    assert set(prov["inputs"]) == {relative(p) for p in expected}
    # the typed sections record the same plain mapping the rule passed
    assert prov["params"] == {**cfg["pose"], "origin": prov["params"]["origin"]}
    recorded = read_provenance(isect_out.intersections)["params"]
    assert {k: recorded[k] for k in cfg["intersection"]} == cfg["intersection"]
    recorded = read_provenance(pair_out.pairs)["params"]
    assert recorded["tolerance_s"] == cfg["pairing"]["tolerance_s"]
    metrics = pl.read_csv(out.metrics_csv)
    assert metrics.height == 6  # 3 methods x (gps, surveyed)
    m2d = metrics.filter((pl.col("method") == "2d") & (pl.col("positions") == "gps")).row(
        0, named=True
    )
    assert m2d["n_epochs"] == 161  # 2..18 s at 10 Hz
    # 0.4 deg pointing noise at 30 m: ~0.2 m scatter; GPS biases move the mean ~1-3 m
    assert 0.1 < m2d["sigma_lat_m"] < 0.5 and 0.1 < m2d["sigma_lon_m"] < 0.5
    assert 0.5 < m2d["abs_error_m"] < 4.0
    ms = metrics.filter((pl.col("method") == "2d") & (pl.col("positions") == "surveyed")).row(
        0, named=True
    )
    assert ms["abs_error_m"] < 0.2
    assert "A_gps_sigma_lat_m" in metrics.columns and "B_angle_error_gps_deg" in metrics.columns
    comp = pl.read_csv(out.comparison_csv)
    assert comp["report"][-3] == "3.8" and comp.height == 10
    summary = pl.read_csv(summ.csv)
    assert summary["method"].to_list() == ["2d", "ls3d", "ls3d_weighted"]
    assert summary["paper_abs_error_m"].to_list() == [3.8] * 3
    for f in (out.metrics_html, out.figure, summ.html, summ.overview):
        assert Path(f).stat().st_size > 1000
    assert "intersections.png" in Path(out.metrics_html).read_text()
    # deterministic: a second run writes the same bytes
    first = Path(isect_out.intersections).read_bytes(), Path(out.figure).read_bytes()
    fa_intersect.run_intersect(
        {"pairs": pair_out.pairs, "poses": poses},
        isect_out,
        {"intersection": cfg["intersection"], "session": sess},
        w,
        [str(inter / "intersect.log")],
    )
    fa_reports.run_metrics(
        {
            "intersections": isect_out.intersections,
            "pairs": pair_out.pairs,
            "poses": poses,
            "gps": gps_files,
            "paper_values": paper,
        },
        out,
        {"metrics": cfg["metrics"], "intersection": cfg["intersection"], "session": sess},
        w,
        [str(inter / "m.log")],
    )
    assert (Path(isect_out.intersections).read_bytes(), Path(out.figure).read_bytes()) == first

    # the estimate, the 95 % ellipse of the mean and the map
    est = {r["method"]: r for r in summary.iter_rows(named=True)}
    for r in est.values():
        for c in ("est_lat_deg", "est_lon_deg", "ellipse95_a_m", "ellipse95_b_m"):
            assert np.isfinite(r[c]), c
        # 2.9 m GPS offsets per observer do not average out: metres, not the 0.2 m scatter
        assert r["ellipse95_b_m"] > 3.0 and r["ellipse95_a_m"] >= r["ellipse95_b_m"]
        assert 0.0 <= r["ellipse95_azimuth_deg"] < 180.0
    assert est["2d"]["est_alt_m"] is None and np.isfinite(est["ls3d"]["est_alt_m"])
    roles = [f["properties"]["role"] for f in json.loads(Path(out.geojson).read_text())["features"]]
    assert roles.count("truth") == 1 and roles.count("ellipse95") == 3

    # the same session without a target: it runs, the estimate is the same, errors are empty
    blind = {**sess, "target": None, "surveyed": dict.fromkeys(sess["surveyed"]), "paper_ref": None}
    fa_intersect.run_intersect(
        {"pairs": pair_out.pairs, "poses": poses},
        isect_out,
        {"intersection": cfg["intersection"], "session": blind},
        w,
        [str(inter / "intersect.log")],
    )
    out_b = NS(**{k: v.replace("/s1/", "/s2/") for k, v in vars(out).items()})
    fa_reports.run_metrics(
        {
            "intersections": isect_out.intersections,
            "pairs": pair_out.pairs,
            "poses": poses,
            "gps": gps_files,
            "paper_values": paper,
        },
        out_b,
        {"metrics": cfg["metrics"], "intersection": cfg["intersection"], "session": blind},
        NS(session="s2"),
        [str(inter / "m.log")],
    )
    fa_reports.run_summary(
        {"metrics": [out_b.metrics_csv], "observers": [out_b.observers_csv], "paper_values": paper},
        summ,
        {"sessions": ["s2"], "observers": {"s2": ["A", "B"]}, "paper_refs": {}, "failed": {}},
        [str(rep / "s.log")],
    )
    blind_summary = pl.read_csv(summ.csv)
    assert blind_summary["method"].to_list() == ["2d", "ls3d", "ls3d_weighted"]
    assert blind_summary["abs_error_m"].is_null().all()
    assert blind_summary["surveyed_abs_error_m"].is_null().all()
    for r in blind_summary.iter_rows(named=True):
        assert r["est_lat_deg"] == pytest.approx(est[r["method"]]["est_lat_deg"], abs=1e-9)
        assert r["ellipse95_a_m"] == pytest.approx(est[r["method"]]["ellipse95_a_m"], rel=1e-6)
    roles = [
        f["properties"]["role"] for f in json.loads(Path(out_b.geojson).read_text())["features"]
    ]
    assert "truth" not in roles and roles.count("estimate") == 3

    # gps_static on the same kind of fixes
    gs_out = NS(
        csv=str(tmp_path / "g.csv"), html=str(tmp_path / "g.html"), figure=str(tmp_path / "g.png")
    )
    fa_reports.run_gps_static(
        {"gps": gps_files[0]},
        gs_out,
        {
            "metrics": cfg["metrics"],
            "session": {
                "truth": {"lat": TARGET[0], "lon": TARGET[1]},
                "paper": {"sigma_lat_m": 0.258},
                "description": "x",
            },
        },
        NS(session="g"),
        [str(tmp_path / "g.log")],
    )
    g = pl.read_csv(gs_out.csv).row(0, named=True)
    assert g["paper_sigma_lat_m"] == 0.258 and g["n_fixes"] == 20
    assert g["mean_offset_m"] == pytest.approx(np.hypot(1.0, 30.48 + 3.0), abs=0.5)


def test_three_observers_metrics_and_summary(tmp_path, repo_root, paper_values):
    """Three observers: every pair plus the joint set; the summary uses the joint set."""
    cfg = yaml.safe_load((repo_root / "config" / "config.yaml").read_text())
    inter = tmp_path / "s3"
    geometry = {"A": (30.0, 180.0), "B": (30.0, 270.0), "C": (40.0, 45.0)}
    for i, (o, (dist, b)) in enumerate(geometry.items()):
        _observer_files(inter / o, dist, b, np.zeros(2), seed=10 + i, seconds=8.0)
    gps_files = [str(inter / o / "validated/gps.parquet") for o in geometry]
    poses = [str(inter / o / "pose.parquet") for o in geometry]
    for o in geometry:
        fa_pose.run_pose(
            {
                "orientation": str(inter / o / "orientation.parquet"),
                "gps": str(inter / o / "validated/gps.parquet"),
                "gps_all": gps_files,
            },
            [str(inter / o / "pose.parquet")],
            {"pose": cfg["pose"]},
            NS(session="s3", observer=o),
            [],
        )
    sess = {
        "session": "s3",
        "observers": list(geometry),
        "mode": "elapsed",
        "tolerance_s": None,
        "window_s": None,
        "clock_offset_s": {},
        "target": {"lat": TARGET[0], "lon": TARGET[1]},
        "surveyed": {o: {"distance_m": d, "bearing_deg": b} for o, (d, b) in geometry.items()},
    }
    pair_out = NS(pairs=str(inter / "pairs.parquet"), report=str(inter / "pairing.json"))
    fa_pair.run_pair(
        {"poses": poses, "validation": []},
        pair_out,
        {"pairing": cfg["pairing"], "session": sess},
        NS(session="s3"),
        [],
    )
    isect_out = NS(intersections=str(inter / "i.parquet"), counts=str(inter / "c.json"))
    fa_intersect.run_intersect(
        {"pairs": pair_out.pairs, "poses": poses},
        isect_out,
        {"intersection": cfg["intersection"], "session": sess},
        NS(session="s3"),
        [],
    )
    sols = pl.read_parquet(isect_out.intersections)
    assert sorted(sols["set_id"].unique()) == ["A+B", "A+B+C", "A+C", "B+C"]
    metrics, obs = session_metrics(
        sols,
        pl.read_parquet(pair_out.pairs),
        {o: pl.read_parquet(p) for o, p in zip(geometry, poses, strict=True)},
        {o: pl.read_parquet(g) for o, g in zip(geometry, gps_files, strict=True)},
        Metrics.from_mapping(cfg["metrics"], "metrics"),
        sess,
    )
    assert metrics.height == 4 * 3 * 2 and obs.height == 3
    joint = metrics.filter((pl.col("set_id") == "A+B+C") & (pl.col("positions") == "surveyed"))
    assert (joint["abs_error_m"] < 0.3).all()
    assert "C_gps_sigma_lat_m" in joint.columns
    assert metrics.filter(pl.col("set_id") == "A+B")["C_gps_sigma_lat_m"].is_null().all()
    summary = summary_table({"s3": metrics}, {"s3": list(geometry)}, {"s3": None}, paper_values, {})
    assert summary.height == 3 and summary["n_epochs"].to_list() == [71, 71, 71]
