"""Zero-error validation (report Sections 4.2, 4.3, Appendices A, B): data, values, adapters."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import polars as pl
import pytest
import yaml

from sightline.adapters.studies import zero_error as adapter
from sightline.errors import SightlineError
from sightline.geodesy import wrap_deg
from sightline.studies import zero_error as ze

BOUND_M = 1e-9


@pytest.fixture(scope="module")
def spec(repo_root: Path) -> dict:
    return ze.load_scenarios(repo_root / "data" / "zero_error_scenarios.yaml")


@pytest.fixture(scope="module")
def df2(spec) -> pl.DataFrame:
    return ze.zero_error_2d(spec["two_d"], BOUND_M, BOUND_M)


@pytest.fixture(scope="module")
def df3(spec) -> pl.DataFrame:
    return ze.zero_error_3d(spec["three_d"])


# --------------------------------------------------------------------------- data file


def test_scenario_file_shape(spec):
    assert [s["id"] for s in spec["two_d"]["scenarios"]] == list(range(1, 11))
    assert [s["id"] for s in spec["three_d"]["scenarios"]] == list(range(1, 17))
    grouped = sorted(i for g in spec["three_d"]["groups"] for i in g["scenarios"])
    assert grouped == list(range(1, 17))
    assert ze.group_ids(spec) == ["fig4-20", "fig4-21", "fig4-22", "fig4-23"]


def test_scenario_file_agrees_with_paper_values(spec, paper_values):
    pv2 = paper_values["zero_error_2d"]
    assert spec["two_d"]["target_m"] == pv2["target"]
    for s in spec["two_d"]["scenarios"]:
        xa, ya, ta, xb, yb, tb = pv2["scenarios"][s["id"]]
        assert s["a_m"] == [xa, ya] and s["b_m"] == [xb, yb]
        assert (s["theta_a_printed_deg"], s["theta_b_printed_deg"]) == (ta, tb)
    pv3 = paper_values["zero_error_3d"]["scenarios"]
    for s in spec["three_d"]["scenarios"]:
        ref = pv3[s["id"]]
        assert s["a_m"] + [s["yaw_a_deg"], s["pitch_a_deg"]] == ref["A"]
        assert s["b_m"] + [s["yaw_b_deg"], s["pitch_b_deg"]] == ref["B"]
        assert [float(v) for v in s["matlab_printed"]] == pytest.approx(ref["matlab"], abs=0)


def _write(tmp_path: Path, spec: dict) -> Path:
    path = tmp_path / "scenarios.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_bad_scenario_file_names_the_key(tmp_path, spec):
    bad = yaml.safe_load(yaml.safe_dump(spec))
    del bad["two_d"]["scenarios"][3]["b_m"]
    with pytest.raises(SightlineError, match=r"scenarios\.yaml: key 'two_d\.scenarios\.3'.*b_m"):
        ze.load_scenarios(_write(tmp_path, bad))
    bad = yaml.safe_load(yaml.safe_dump(spec))
    bad["three_d"]["scenarios"][0]["matlab_printed"] = ["1.0", "x", "2"]
    with pytest.raises(SightlineError, match=r"key 'three_d\.scenarios\.0\.matlab_printed\.1'"):
        ze.load_scenarios(_write(tmp_path, bad))
    bad = yaml.safe_load(yaml.safe_dump(spec))
    bad["three_d"]["groups"][0]["scenarios"].append(99)
    with pytest.raises(SightlineError, match=r"unknown scenario\(s\) \[99\]"):
        ze.load_scenarios(_write(tmp_path, bad))
    with pytest.raises(SightlineError, match="cannot read"):
        ze.load_scenarios(tmp_path / "missing.yaml")


# --------------------------------------------------------------------------- 2-D


def test_theta_is_quadrant_correct():
    # Eq. 4-23 by atan2: B at (300, 200) looks at (200, 200) along -x, i.e. 180 deg, where the
    # single-argument tan^-1(0 / -100) gives the 0 deg printed in Appendix A
    assert ze.theta_to_target_deg([300.0, 200.0], [200.0, 200.0]) == 180.0
    assert ze.theta_to_target_deg([546.4102, 0.0], [200.0, 200.0]) == pytest.approx(150.0, abs=1e-5)
    assert ze.theta_to_target_deg([200.0, 500.0], [200.0, 200.0]) == -90.0
    # Eq. 4-24: heading from +y, clockwise
    assert ze.heading_from_theta_deg(0.0) == 90.0
    assert ze.heading_from_theta_deg(180.0) == -90.0
    assert ze.heading_from_theta_deg(-120.0) == -150.0


def test_2d_errors_within_bound(df2):
    assert df2.columns[:4] == ["scenario", "x_m", "y_m", "error_m"]
    assert df2["scenario"].to_list() == list(range(1, 11))
    assert df2["error_m"].max() <= BOUND_M
    assert df2["error_linear_m"].max() <= BOUND_M
    assert df2["forms_diff_m"].max() <= BOUND_M
    assert df2["status"].to_list() == ["ok"] * 10
    assert df2["within_bound"].all()
    # scenario 2 has exact inputs: exactly zero error, as the report says
    assert df2.filter(pl.col("scenario") == 2)["error_m"].item() == 0.0


def test_2d_printed_angles_show_their_rounding(df2):
    printed = df2.filter(pl.col("scenario") != 2)["error_printed_angles_m"]
    assert printed.min() > 1e-6 and printed.max() < 3e-3  # 4-decimal inputs: 1e-5 .. 2.5e-3 m
    assert df2.filter(pl.col("scenario") == 2)["error_printed_angles_m"].item() == 0.0


def test_2d_derived_angles_match_printed_except_scenario_5(df2):
    for r in df2.iter_rows(named=True):
        for obs in ("a", "b"):
            diff = (r[f"theta_{obs}_deg"] - r[f"theta_{obs}_printed_deg"] + 180) % 360 - 180
            if r["scenario"] == 5 and obs == "b":
                assert abs(diff) == pytest.approx(180.0)
            else:
                assert abs(diff) < 1e-4  # 4 decimals (scenario 9 theta_A: 80.53768 printed 80.5376)
            assert r[f"heading_{obs}_deg"] == pytest.approx(wrap_deg(90.0 - r[f"theta_{obs}_deg"]))


def test_2d_scenario_5_departure_is_recorded(df2):
    r5 = df2.filter(pl.col("scenario") == 5).row(0, named=True)
    assert r5["theta_b_deg"] == 180.0
    assert r5["status"] == "ok"
    assert r5["status_printed_angles"] == "behind observer B"
    assert "behind" in r5["note"] and "180" in r5["note"]
    others = df2.filter(pl.col("scenario") != 5)
    assert others["status_printed_angles"].to_list() == ["ok"] * 9
    noted = df2.filter(pl.col("note") != "")["scenario"].to_list()
    assert noted == [5, 9]  # 9: theta_A printed truncated (80.5376 for 80.53768)
    r9 = df2.filter(pl.col("scenario") == 9).row(0, named=True)
    assert r9["error_printed_angles_m"] == df2["error_printed_angles_m"].max()


def test_2d_ranges_are_distances_to_target(df2, spec):
    t = np.asarray(spec["two_d"]["target_m"])
    for r in df2.iter_rows(named=True):
        assert r["range_a_m"] == pytest.approx(np.hypot(*(t - [r["x_a_m"], r["y_a_m"]])), abs=1e-9)
        assert r["range_b_m"] == pytest.approx(np.hypot(*(t - [r["x_b_m"], r["y_b_m"]])), abs=1e-9)


# --------------------------------------------------------------------------- 3-D


def test_printed_decimals():
    assert ze.printed_decimals("25.7366") == 4
    assert ze.printed_decimals("50") == 0
    assert ze.printed_decimals("47.076") == 3
    assert ze.printed_decimals("-1.50") == 2


def test_3d_equals_matlab_to_printed_decimals(df3, spec):
    assert df3.columns[:10] == [
        "scenario", "x_m", "y_m", "z_m", "paper_x_m", "paper_y_m", "paper_z_m", "diff_m",
        "dist_to_A_m", "dist_to_B_m",
    ]  # fmt: skip
    assert df3.height == 16 and df3["matches_paper"].all()
    printed = {s["id"]: s["matlab_printed"] for s in spec["three_d"]["scenarios"]}
    for r in df3.iter_rows(named=True):
        for value, text in zip((r["x_m"], r["y_m"], r["z_m"]), printed[r["scenario"]], strict=True):
            d = ze.printed_decimals(text)
            assert f"{value:.{d}f}" == f"{float(text):.{d}f}", (r["scenario"], value, text)
    assert df3["max_abs_diff_m"].max() < 5e-4  # scenario 3 is printed to 3 decimals


def test_3d_known_points(df3):
    pts = {r["scenario"]: (r["x_m"], r["y_m"], r["z_m"]) for r in df3.iter_rows(named=True)}
    np.testing.assert_allclose(pts[1], [50, 50, 0], atol=1e-9)
    np.testing.assert_allclose(pts[13], [50, 50, 10], atol=1e-9)
    # scenario 2: z = d_A tan(pitch), d_A = 50 sqrt(2) (Eq. 4-31)
    np.testing.assert_allclose(
        pts[2], [50, 50, 50 * np.sqrt(2) * np.tan(np.radians(20))], atol=1e-9
    )
    # scenario 5: B looks north from (100, 10, 10), A at 30 deg from north: y = 10 + 90 / tan 30
    np.testing.assert_allclose(pts[5], [100, 10 + 90 / np.tan(np.radians(30)), 10], atol=1e-9)


def test_3d_distances(df3):
    # two lines: the least-squares point is equidistant from both (the report's check)
    np.testing.assert_allclose(df3["dist_to_A_m"], df3["dist_to_B_m"], rtol=1e-9, atol=1e-12)
    meeting = df3.filter(pl.col("dist_to_A_m") < 1e-9)["scenario"].to_list()
    assert meeting == [1, 2, 5, 9]  # the lines truly intersect in these
    assert df3.filter(pl.col("scenario") == 13)["dist_to_A_m"].item() == pytest.approx(10.0)
    assert (df3["condition_r"] >= 1.0).all()


# --------------------------------------------------------------------------- adapters


def _io(tmp_path: Path, repo_root: Path, spec: dict):
    out = tmp_path / "reports" / "validation"
    inp = SimpleNamespace(scenarios=str(repo_root / "data" / "zero_error_scenarios.yaml"))
    params = SimpleNamespace(
        zero_error={"scenarios_file": "x", "max_error_2d_m": BOUND_M, "max_forms_diff_m": BOUND_M}
    )
    o2 = SimpleNamespace(
        csv=str(out / "zero_error_2d.csv"),
        html=str(out / "zero_error_2d.html"),
        figure=str(out / "zero_error_2d.png"),
        errors_figure=str(out / "zero_error_2d_errors.png"),
    )
    figs = [str(out / f"zero_error_3d_{g}.png") for g in ze.group_ids(spec)]
    o3 = SimpleNamespace(
        csv=str(out / "zero_error_3d.csv"), html=str(out / "zero_error_3d.html"), figures=figs
    )
    return inp, params, o2, o3


def test_adapters_write_reports_deterministically(tmp_path, repo_root, spec):
    inp, params, o2, o3 = _io(tmp_path, repo_root, spec)
    log2, log3 = [str(tmp_path / "l2.log")], [str(tmp_path / "l3.log")]
    adapter.run_zero_error_2d(inp, o2, params, log2)
    adapter.run_zero_error_3d(inp, o3, params, log3)
    files = [o2.csv, o2.html, o2.figure, o2.errors_figure, o3.csv, o3.html, *o3.figures]
    first = {f: Path(f).read_bytes() for f in files}
    for f in (o2.figure, o2.errors_figure, *o3.figures):
        assert first[f][:8] == b"\x89PNG\r\n\x1a\n"
    html2, html3 = first[o2.html].decode(), first[o3.html].decode()
    assert "PASS" in html2 and "FAIL" not in html2 and 'src="zero_error_2d.png"' in html2
    assert "Scenario 5:" in html2
    assert "PASS" in html3 and "16 of 16" in html3 and 'src="zero_error_3d_fig4-23.png"' in html3
    assert "http://" not in html2 + html3 and "https://" not in html2 + html3  # opens offline
    assert pl.read_csv(o2.csv)["error_m"].max() <= BOUND_M
    assert pl.read_csv(o3.csv)["matches_paper"].all()
    assert "pass=True" in Path(log2[0]).read_text()
    adapter.run_zero_error_2d(inp, o2, params, log2)
    adapter.run_zero_error_3d(inp, o3, params, log3)
    for f in files:
        assert Path(f).read_bytes() == first[f], f"{f} is not byte-identical on a rerun"
