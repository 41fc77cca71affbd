"""What the study pages show: the selected rows and columns, the captions and the notes.

Pure functions of the study frames and the study's parameters (its config section, a
:mod:`sightline.settings.studies` dataclass); the wording is in ``studies/prose.yaml`` (one key
per study), whose placeholders are filled from the section's plain values (``to_dict``). The
adapters write the pages (:func:`sightline.report.tables.write_html_page`) with the figures
the study drew.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import polars as pl

from sightline.report.prose import prose, prose_html
from sightline.settings.studies import (
    CovarianceMapping,
    Efficiency,
    Mc2dStatic,
    Mc3dMoving,
    Mc3dStatic,
    ZeroError,
)

#: Radial-error columns shown on the HTML pages (the CSVs carry every column).
RADIAL = ["n", "n_excluded", "mean_radial_m", "rms_m", "median_radial_m", "cep95_m"]

#: Columns of the 2-D and 3-D zero-error pages.
ZERO_ERROR_2D_COLUMNS = [
    "scenario",
    "x_a_m",
    "y_a_m",
    "theta_a_deg",
    "theta_a_printed_deg",
    "x_b_m",
    "y_b_m",
    "theta_b_deg",
    "theta_b_printed_deg",
    "x_m",
    "y_m",
    "error_m",
    "forms_diff_m",
    "error_printed_angles_m",
    "status",
    "status_printed_angles",
    "note",
]
ZERO_ERROR_3D_COLUMNS = [
    "scenario",
    "x_m",
    "y_m",
    "z_m",
    "paper_x_m",
    "paper_y_m",
    "paper_z_m",
    "diff_m",
    "max_abs_diff_m",
    "matches_paper",
    "dist_to_A_m",
    "dist_to_B_m",
    "condition_r",
]


class StudyPage(NamedTuple):
    """Content of one study page: title, tables with their captions, notes (text or ``Html``)."""

    title: str
    tables: list[tuple[pl.DataFrame, str]]
    notes: list[str]


def say(key: str, **values: Any) -> Any:
    """Text under ``key`` in ``studies/prose.yaml``, filled in."""
    return prose("studies", key, **values)


def _page(
    study: str, tables: Sequence[tuple[pl.DataFrame, str]], values: Mapping[str, Any]
) -> StudyPage:
    """The page of ``study``: its title, tables captioned by key, notes filled from values."""
    return StudyPage(
        say(f"{study}.title"),
        [(df, say(f"{study}.{key}")) for df, key in tables],
        say(f"{study}.notes", **values),
    )


def mc2d_static(df: pl.DataFrame, cfg: Mc2dStatic) -> StudyPage:
    """Section 5.1.1: the cloud statistics of every variant."""
    show = df.select(
        "variant",
        "sigma_heading_deg",
        "n",
        "n_excluded",
        "sigma_x_m",
        "sigma_x_se_m",
        "sigma_y_m",
        "sigma_y_se_m",
        "sigma_m",
        "sigma_predicted_m",
        "crlb_rmse_m",
        "mean_radial_m",
        "median_radial_m",
        "cep95_m",
        "ks_normal_x",
        "ks_normal_y",
        "ks_rayleigh",
    )
    return _page("mc2d_static", [(show, "table")], cfg.to_dict())


def mc2d_distance(runs: pl.DataFrame, bias: pl.DataFrame) -> StudyPage:
    """Section 5.1.2: the runs and the bias at the first, 500 m and the last distance."""
    at = sorted({float(runs["distance_m"].min()), 500.0, float(runs["distance_m"].max())})
    show = runs.filter(pl.col("distance_m").is_in(at)).select(
        "run", "sigma_position_m", "sigma_heading_deg", "distance_m", *RADIAL, "crlb_rmse_m"
    )
    tables = [(show, "tables.runs"), (bias.filter(pl.col("distance_m").is_in(at)), "tables.bias")]
    return _page("mc2d_distance", tables, {})


def angle_sweep_2d(df: pl.DataFrame) -> StudyPage:
    """Section 5.1.3: the sweep at a few angles and distances."""
    show = df.filter(
        pl.col("angle_deg").is_in([30.0, 60.0, 90.0, 120.0, 150.0])
        & pl.col("distance_m").is_in([25.0, 100.0, 250.0, 350.0])
    ).select("variant", "distance_m", "angle_deg", *RADIAL, "crlb_mean_radial_m", "crlb_rmse_m")
    return _page("angle_sweep_2d", [(show, "table")], {})


def covariance_mapping(cm: pl.DataFrame, cm3: pl.DataFrame, cfg: CovarianceMapping) -> StudyPage:
    """Section 5.1.4: the 2-D map at a few points, the 3-D static scenarios, the diff range."""
    inr = cm.filter(pl.col("in_paper_range"))
    values = {
        **cfg.to_dict(),
        "in_range_min": inr["diff_m"].min(),
        "in_range_max": inr["diff_m"].max(),
        "all_min": cm["diff_m"].min(),
        "all_max": cm["diff_m"].max(),
    }
    show = cm.filter(
        pl.col("angle_deg").is_in([20.0, 45.0, 90.0, 135.0, 160.0])
        & pl.col("distance_m").is_in([25.0, 50.0, 200.0, 350.0])
    )
    static3d = cm3.filter(pl.col("study") == "mc3d_static")
    return _page(
        "covariance_mapping", [(show, "tables.two_d"), (static3d, "tables.three_d")], values
    )


def mc3d_static(df: pl.DataFrame, cfg: Mc3dStatic, lead: Sequence[str]) -> StudyPage:
    """Section 5.2.1: per-axis RMS (``lead`` columns first), their SEs, bounds, exclusions."""
    show = df.select(
        [
            *lead,
            "rms_x_se_m",
            "rms_y_se_m",
            "rms_z_se_m",
            "rel_diff_x",
            "rel_diff_y",
            "rel_diff_z",
            "sigma_x_predicted_m",
            "sigma_y_predicted_m",
            "sigma_z_predicted_m",
            "crlb_rmse_m",
            "mean_radial_m",
            "cep95_m",
            "n_excluded",
        ]
    )
    return _page("mc3d_static", [(show, "table")], cfg.to_dict())


def mc3d_noise_sweep(df: pl.DataFrame) -> StudyPage:
    """Section 5.2.2: per-axis RMS and bound at a few noise levels of every sweep."""
    show = df.filter(pl.col("level").is_in([1.0, 2.0, 4.0, 6.0, 8.0, 10.0])).select(
        "sweep",
        "level",
        "rms_x_m",
        "rms_y_m",
        "rms_z_m",
        "crlb_x_m",
        "crlb_y_m",
        "crlb_z_m",
        "n_excluded",
    )
    return _page("mc3d_noise_sweep", [(show, "table")], {})


def mc3d_moving(df: pl.DataFrame, cfg: Mc3dMoving) -> StudyPage:
    """Section 5.2.3: every radius at a few angles."""
    show = df.filter(pl.col("angle_deg").is_in([30.0, 60.0, 90.0, 120.0, 150.0])).select(
        "variant", "radius_m", "angle_deg", *RADIAL, "crlb_mean_radial_m", "crlb_rmse_m"
    )
    return _page("mc3d_moving", [(show, "table")], cfg.to_dict())


def efficiency(df: pl.DataFrame, cfg: Efficiency) -> StudyPage:
    """Beyond the report: every configuration, the ratio ranges inside the angle range."""
    inr = df.filter(pl.col("in_angle_range"))
    lo, hi = cfg.efficient_angle_range_deg
    values = {
        **cfg.to_dict(),
        "lo": lo,
        "hi": hi,
        "weighted_min": inr["ratio_weighted"].min(),
        "weighted_max": inr["ratio_weighted"].max(),
        "unweighted_min": inr["ratio_unweighted"].min(),
        "unweighted_max": inr["ratio_unweighted"].max(),
        "n_meeting": int(inr["meets_bound"].sum()),
        "n_in_range": inr.height,
        "layout_names": ", ".join(str(lay.name) for lay in cfg.layouts),
    }
    return _page("efficiency", [(df.drop("n_total"), "table")], values)


# --------------------------------------------------------------------------------------------
# zero-error validation
# --------------------------------------------------------------------------------------------


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def zero_error_2d_notes(
    df: pl.DataFrame,
    bounds: ZeroError,
    reported_m: float | None,
) -> list[str]:
    """Notes of the 2-D page: verdict and largest errors, the printed angles, each scenario.

    Parameters
    ----------
    df : polars.DataFrame
        :func:`sightline.studies.zero_error.zero_error_2d`.
    bounds : ZeroError
        The ``zero_error`` config section (``max_error_2d_m``, ``max_forms_diff_m``, m).
    reported_m : float or None
        The largest error the report states, m.
    """
    printed = df["error_printed_angles_m"]
    notes = prose_html(
        "studies",
        "zero_error_2d.notes",
        **bounds.to_dict(),
        verdict=_verdict(bool(df["within_bound"].all())),
        max_error=df["error_m"].max(),
        max_forms=df["forms_diff_m"].max(),
        printed_min=printed.filter(printed > 0).min(),
        printed_max=printed.max(),
        n_exact=(printed == 0).sum(),
        reported=reported_m if reported_m is not None else say("zero_error_2d.not_reported"),
    )
    notes += [
        say("zero_error_2d.scenario", scenario=r["scenario"], note=r["note"])
        for r in df.iter_rows(named=True)
        if r["note"]
    ]
    return notes


def zero_error_3d_notes(df: pl.DataFrame) -> list[str]:
    """Notes of the 3-D page: verdict and largest difference, the conventions (what made it
    is the page's footer, :mod:`sightline.report.footer`)."""
    matches = int(df["matches_paper"].sum())
    meeting = df.filter(df["dist_to_A_m"] + df["dist_to_B_m"] < 1e-9)["scenario"].to_list()
    notes = prose_html(
        "studies",
        "zero_error_3d.notes",
        verdict=_verdict(matches == df.height),
        matches=matches,
        n=df.height,
        max_abs=df["max_abs_diff_m"].max(),
        meeting=", ".join(map(str, meeting)),
    )
    return notes
