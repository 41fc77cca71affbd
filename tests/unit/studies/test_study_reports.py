"""Tests of the study adapters, the paper-comparison builder and the studies rules."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import polars as pl
import pytest
import yaml
from support import REPO_ROOT, tiny_studies

from sightline.adapters import report as report_adapter
from sightline.adapters.studies import bounds as bounds_adapter
from sightline.adapters.studies import mc2d as mc2d_adapter
from sightline.adapters.studies import mc3d as mc3d_adapter
from sightline.errors import ConfigError
from sightline.provenance import read_provenance
from sightline.records import relative
from sightline.report.paper_comparison import COLUMNS, Rows, build_comparison
from sightline.settings.studies import PaperComparison, Studies
from sightline.studies import mc2d, mc3d

ROOT = REPO_ROOT
FULL = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
PAPER = yaml.safe_load((ROOT / "data" / "paper_values.yaml").read_text())
TOL = FULL["studies"]["paper_comparison"]
TOLERANCES = PaperComparison.from_mapping(TOL, "studies.paper_comparison")

pytestmark = pytest.mark.xdist_group("studies_numba")


class Named(list):
    """A minimal stand-in for snakemake's Namedlist (attribute and key access)."""

    def __init__(self, **items):
        flat = []
        for v in items.values():
            flat.extend(v if isinstance(v, list) else [v])
        super().__init__(flat)
        self._items = items
        for k, v in items.items():
            setattr(self, k, v)

    def __getitem__(self, key):
        return self._items[key] if isinstance(key, str) else super().__getitem__(key)

    def get(self, key, default=None):
        return self._items.get(key, default)


class Params:
    def __init__(self, **kw):
        self.__dict__.update(kw)

    def __getitem__(self, key):
        return self.__dict__[key]


# --------------------------------------------------------------------------------------------
# the row builder
# --------------------------------------------------------------------------------------------


def test_number_rows_use_interval_and_tolerance():
    r = Rows(1.96, [])
    r.number("s", "in interval", 10.0, 10.1, se=0.1)
    r.number("s", "outside", 10.0, 10.5, se=0.1)
    r.number("s", "within tolerance", 10.0, 10.5, se=None, tol=0.6)
    r.finding("s", "finding", 0.3, False, 0.1, "criterion")
    df = pl.DataFrame(r.rows, schema=COLUMNS, orient="row")
    assert df["status"].to_list() == ["agrees", "differs", "agrees", "differs"]
    assert df["ci95_low"][0] == pytest.approx(10.1 - 0.196)
    assert df["ci95_low"][2] is None and df["paper_value"][3] is None


def test_build_comparison_from_small_frames():
    s = Studies.from_mapping(tiny_studies(), "studies")
    st, _ = mc2d.mc2d_static(s.mc2d_static)
    runs, bias = mc2d.mc2d_distance(s.mc2d_distance)
    sweep = mc2d.angle_sweep_2d(s.angle_sweep_2d)
    st3, _ = mc3d.mc3d_static(s.mc3d_static)
    st3 = st3.with_columns(pl.lit(1.0).alias("paper_rms_x_m"))
    frames = {
        "mc2d_static": st,
        "mc2d_distance": runs,
        "mc2d_distance_bias": bias,
        "angle_sweep_2d": sweep,
        "covariance_mapping": mc2d.covariance_mapping_2d(sweep, [25.0]),
        "mc3d_static": st3,
        "mc3d_noise_sweep": mc3d.mc3d_noise_sweep(s.mc3d_noise_sweep),
        "mc3d_moving": mc3d.mc3d_moving(s.mc3d_moving),
        "zero_error_2d": pl.DataFrame(
            {
                "scenario": [1, 2],
                "x_m": [200.0, 200.0],
                "y_m": [200.0, 200.0],
                "error_m": [1e-13, 0.5],
            }
        ),
        "zero_error_3d": pl.DataFrame(
            {
                "scenario": [1],
                "x_m": [50.0],
                "y_m": [50.0],
                "z_m": [0.0],
                "paper_x_m": [50.0],
                "paper_y_m": [50.0],
                "paper_z_m": [0.0],
                "diff_m": [0.0],
            }
        ),
        "field_summary": pl.DataFrame(
            {
                "session": ["a", "b"],
                "method": ["ls", "ls"],
                "sigma_lat_m": [0.4, 1.0],
                "sigma_lon_m": [0.5, 1.0],
                "abs_error_m": [3.0, 2.0],
                "paper_sigma_lat_m": [0.389, None],
                "paper_sigma_lon_m": [0.401, None],
                "paper_abs_error_m": [3.8, None],
                "paper_ref": ["deg90_tripod", None],
            }
        ),
    }
    df = build_comparison(frames, PAPER, TOLERANCES, 1e-9)
    assert df.schema == pl.Schema(COLUMNS)
    assert set(df["status"]) <= {"agrees", "differs"}
    assert {
        "4.2",
        "4.3",
        "5.1.1",
        "5.1.2",
        "5.1.3",
        "5.1.4",
        "5.2.1",
        "5.2.2",
        "5.2.3",
        "6 (simulated)",
    } <= set(df["section"])
    ze = df.filter(pl.col("section") == "4.2")
    assert ze["status"].to_list() == ["agrees", "differs"]
    field = df.filter(pl.col("section") == "6 (simulated)")
    assert field.height == 3 and field["note"].str.contains("SIMULATED").all()
    ci = df.filter(pl.col("ci95_low").is_not_null())
    assert (
        (ci["ci95_low"] <= ci["reproduced_value"]) & (ci["reproduced_value"] <= ci["ci95_high"])
    ).all()
    assert df.filter(pl.col("section") == "5.2.1").height >= 12
    # missing inputs only drop their rows
    part = build_comparison({"mc2d_static": st}, PAPER, TOLERANCES, 1e-9)
    assert set(part["section"]) == {"5.1.1"}
    assert build_comparison({}, PAPER, TOLERANCES, 1e-9).height == 0


# --------------------------------------------------------------------------------------------
# adapters end to end (no snakemake)
# --------------------------------------------------------------------------------------------

#: The chunk tables of each Monte Carlo study (the outputs of its rule ``<study>_chunk``).
TABLES = {
    "mc2d_static": ("samples",),
    "mc2d_distance": ("sums", "hist", "pairs"),
    "angle_sweep_2d": ("sums", "hist"),
    "mc3d_static": ("samples",),
    "mc3d_noise_sweep": ("sums", "hist"),
    "mc3d_moving": ("sums", "hist"),
    "efficiency": ("sums",),
}


def run_chunks(adapter, study, section, data, log, chunks=2) -> dict[str, list[str]]:
    """Run the chunk adapter of ``study`` for each chunk; returns the gather's chunk inputs."""
    files = {
        t: [str(data / "chunks" / study / f"{k}of{chunks}.{t}.parquet") for k in range(chunks)]
        for t in TABLES[study]
    }
    run = getattr(adapter, f"run_{study}_chunk")
    for k in range(chunks):
        out = Named(**{t: files[t][k] for t in files})
        run(Named(), out, Params(study=section, chunks=chunks), SimpleNamespace(chunk=str(k)), log)
    return files


def test_adapters_write_tables_figures_and_provenance(tmp_path):
    s = tiny_studies()
    sim, data = tmp_path / "reports" / "simulations", tmp_path / "intermediate"
    figs = lambda names: {n: str(sim / f"{n}.png") for n in names}  # noqa: E731
    log = [str(tmp_path / "log.txt")]
    chunks = {
        study: run_chunks(adapter, study, s[study], data, log)
        for study, adapter in (
            ("mc2d_static", mc2d_adapter),
            ("mc2d_distance", mc2d_adapter),
            ("angle_sweep_2d", mc2d_adapter),
            ("mc3d_static", mc3d_adapter),
            ("mc3d_noise_sweep", mc3d_adapter),
            ("mc3d_moving", mc3d_adapter),
            ("efficiency", bounds_adapter),
        )
    }

    def out(name, **extra):
        return Named(
            csv=str(sim / f"{name}.csv"),
            html=str(sim / f"{name}.html"),
            parquet=str(data / f"{name}.parquet"),
            **extra,
        )

    o1 = out(
        "mc2d_static",
        **figs(
            [
                "cloud",
                "x_hist",
                "y_hist",
                "radial_hist",
                "radial_zero_orientation",
                "radial_zero_orientation_90deg",
            ]
        ),
    )
    i1 = Named(**chunks["mc2d_static"])
    mc2d_adapter.run_mc2d_static(i1, o1, Params(study=s["mc2d_static"]), log)
    o2 = out(
        "mc2d_distance",
        bias_csv=str(sim / "b.csv"),
        bias_parquet=str(data / "b.parquet"),
        **figs(["fig_first", "fig_all", "fig_bias", "fig_share"]),
    )
    i2 = Named(**chunks["mc2d_distance"])
    mc2d_adapter.run_mc2d_distance(i2, o2, Params(study=s["mc2d_distance"]), log)
    o3 = out(
        "angle_sweep_2d", **figs(["fig_both", "fig_position", "fig_orientation", "fig_compare"])
    )
    i3 = Named(**chunks["angle_sweep_2d"])
    mc2d_adapter.run_angle_sweep_2d(i3, o3, Params(study=s["angle_sweep_2d"]), log)
    paper_file = str(ROOT / "data" / "paper_values.yaml")
    o4 = out("mc3d_static", figs=[str(sim / f"sc{n}.png") for n in "1234"])
    i4 = Named(paper=paper_file, **chunks["mc3d_static"])
    mc3d_adapter.run_mc3d_static(i4, o4, Params(study=s["mc3d_static"]), log)
    o5 = out("mc3d_noise_sweep", figs=[str(sim / f"n{i}.png") for i in range(4)])
    i5 = Named(**chunks["mc3d_noise_sweep"])
    mc3d_adapter.run_mc3d_noise_sweep(i5, o5, Params(study=s["mc3d_noise_sweep"]), log)
    o6 = out("mc3d_moving", **figs(["fig_both", "fig_location", "fig_orientation", "fig_bounds"]))
    mc3d_adapter.run_mc3d_moving(
        Named(**chunks["mc3d_moving"]), o6, Params(study=s["mc3d_moving"]), log
    )
    o7 = out(
        "covariance_mapping",
        csv_3d=str(sim / "c3.csv"),
        parquet_3d=str(data / "c3.parquet"),
        **figs(["fig_predicted", "fig_diff", "fig_3d"]),
    )
    bounds_adapter.run_covariance_mapping(
        Named(sweep=o3.parquet, static3d=o4.parquet, moving=o6.parquet),
        o7,
        Params(study=s["covariance_mapping"]),
        log,
    )
    o8 = out("efficiency", fig=str(sim / "eff.png"))
    i8 = Named(**chunks["efficiency"])
    bounds_adapter.run_efficiency(i8, o8, Params(study=s["efficiency"]), log)
    for o in (o1, o2, o3, o4, o5, o6, o7, o8):
        for f in o:
            assert Path(f).stat().st_size > 0, f
    prov = read_provenance(o1.parquet)
    assert prov["stage"] == "mc2d_static" and prov["params"]["seed"] == s["mc2d_static"]["seed"]
    assert sorted(prov["inputs"]) == sorted(relative(f) for f in chunks["mc2d_static"]["samples"])
    chunk_prov = read_provenance(chunks["mc2d_static"]["samples"][1])
    assert chunk_prov["stage"] == "mc2d_static_chunk" and chunk_prov["params"]["chunk"] == 1
    m3 = pl.read_csv(o4.csv)
    assert m3.columns[:7] == [
        "scenario",
        "rms_x_m",
        "rms_y_m",
        "rms_z_m",
        "paper_rms_x_m",
        "paper_rms_y_m",
        "paper_rms_z_m",
    ]
    assert m3["paper_rms_y_m"].to_list() == [3.9858, 23.489, 6.8426, 3.997]
    eff = pl.read_csv(o8.csv)
    assert eff.columns[:1] == ["configuration"] and {
        "rmse_unweighted_m",
        "rmse_weighted_m",
        "crlb_m",
    } <= set(eff.columns)

    inputs = Named(
        paper=paper_file,
        mc2d_static=o1.parquet,
        mc2d_distance=o2.parquet,
        mc2d_distance_bias=o2.bias_parquet,
        angle_sweep_2d=o3.parquet,
        covariance_mapping=o7.parquet,
        mc3d_static=o4.parquet,
        mc3d_noise_sweep=o5.parquet,
        mc3d_moving=o6.parquet,
        efficiency=o8.parquet,
        zero_error_2d=str(tmp_path / "missing_2d.csv"),
        zero_error_3d=str(tmp_path / "missing_3d.csv"),
        field_summary=str(tmp_path / "missing_summary.csv"),
    )
    oc = Named(
        csv=str(tmp_path / "reports" / "paper_comparison.csv"),
        html=str(tmp_path / "reports" / "paper_comparison.html"),
        parquet=str(data / "pc.parquet"),
    )
    report_adapter.run_paper_comparison(
        inputs, oc, Params(comparison=TOL, zero_error={"max_error_2d_m": 1e-9}), log
    )
    pc = pl.read_csv(oc.csv)
    assert list(pc.columns[:9]) == [
        "section",
        "quantity",
        "paper_value",
        "reproduced_value",
        "ci95_low",
        "ci95_high",
        "tolerance",
        "status",
        "note",
    ]
    assert "missing" in Path(log[0]).read_text()
    # same inputs, same bytes
    first = Path(o1.csv).read_bytes(), Path(o1.cloud).read_bytes()
    mc2d_adapter.run_mc2d_static(i1, o1, Params(study=s["mc2d_static"]), log)
    assert (Path(o1.csv).read_bytes(), Path(o1.cloud).read_bytes()) == first
    # a chunk drawn with other parameters is named, not silently gathered
    other = {**s["mc2d_static"], "seed": 1}
    run_chunks(mc2d_adapter, "mc2d_static", other, tmp_path / "other", log)
    foreign = str(tmp_path / "other" / "chunks" / "mc2d_static" / "1of2.samples.parquet")
    stale = Named(samples=[i1.samples[0], foreign])
    with pytest.raises(ConfigError, match=r"1of2\.samples\.parquet.*seed"):
        mc2d_adapter.run_mc2d_static(stale, o1, Params(study=s["mc2d_static"]), log)
