"""pandera (polars) models of the canonical streams, and the validation checks on them.

One ``DataFrameModel`` per stream fixes the columns, their order and dtypes (the contract of
``docs/artifacts.md``); ingest's output must pass it. ``validated_schema(stream, limits)``
adds the physical-range checks (limits from the config section ``validation``), ordering and
uniqueness, which ``sightline.validation.streams`` uses to find the rows to reject and which every
validated frame must pass.

NaN is a legitimate reading (report Section 4.1: about 2 % of IMU samples): value columns
are nullable for pandera (which treats NaN as null), range checks pass rows holding a NaN,
and a separate check forbids true nulls in required value columns.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import pandera.polars as pa
import polars as pl

from sightline.io.canonical import REQUIRED_VALUES
from sightline.settings.validation import Validation


class StreamModel(pa.DataFrameModel):
    """Columns every stream starts with."""

    line: pl.Int64 = pa.Field(ge=1, description="1-based source line number")
    t_raw: pl.Float64 = pa.Field(description="stamp as logged, in the log's unit")
    t_s: pl.Float64 = pa.Field(description="seconds from the log's start")

    class Config:
        strict = True
        ordered = True


class AccStream(StreamModel):
    """Accelerometer: specific force in device axes, with gravity, m/s^2."""

    ax_mps2: pl.Float64 = pa.Field(nullable=True)
    ay_mps2: pl.Float64 = pa.Field(nullable=True)
    az_mps2: pl.Float64 = pa.Field(nullable=True)


class GyrStream(StreamModel):
    """Gyroscope: angular rate in device axes, rad/s."""

    gx_rad_s: pl.Float64 = pa.Field(nullable=True)
    gy_rad_s: pl.Float64 = pa.Field(nullable=True)
    gz_rad_s: pl.Float64 = pa.Field(nullable=True)


class MagStream(StreamModel):
    """Magnetometer: field in device axes, microtesla."""

    mx_uT: pl.Float64 = pa.Field(nullable=True)
    my_uT: pl.Float64 = pa.Field(nullable=True)
    mz_uT: pl.Float64 = pa.Field(nullable=True)


class GpsStream(StreamModel):
    """GPS fixes: WGS-84 degrees, metres; accuracy and provider where the format has them."""

    lat_deg: pl.Float64 = pa.Field(nullable=True)
    lon_deg: pl.Float64 = pa.Field(nullable=True)
    alt_m: pl.Float64 = pa.Field(nullable=True)
    accuracy_m: pl.Float64 = pa.Field(nullable=True)
    provider: pl.String = pa.Field(nullable=True)


class OriStream(StreamModel):
    """The phone's rotation-vector orientation, device -> ENU, scalar first, as logged."""

    qw: pl.Float64 = pa.Field(nullable=True)
    qx: pl.Float64 = pa.Field(nullable=True)
    qy: pl.Float64 = pa.Field(nullable=True)
    qz: pl.Float64 = pa.Field(nullable=True)


STREAM_MODELS: dict[str, type[StreamModel]] = {
    "acc": AccStream,
    "gyr": GyrStream,
    "mag": MagStream,
    "gps": GpsStream,
    "ori": OriStream,
}


def _norm(cols: tuple[str, ...]) -> pl.Expr:
    return pl.sum_horizontal([pl.col(c) ** 2 for c in cols]).sqrt()


def _any_nan(cols: tuple[str, ...]) -> pl.Expr:
    return pl.any_horizontal([pl.col(c).is_nan() for c in cols])


def _row_check(expr: pl.Expr, name: str, error: str) -> pa.Check:
    """A per-row pandera check from a boolean polars expression (true = row passes)."""

    def fn(data: Any) -> pl.LazyFrame:
        return data.lazyframe.select(expr.fill_null(False).alias("ok"))

    return pa.Check(fn, name=name, error=error)


def range_checks(stream: str, limits: Validation) -> list[pa.Check]:
    """Physical-range checks of ``stream``; each check's name is the rejection reason.

    A row holding a NaN passes the norm checks (NaN rows are kept and counted, and the
    calibrate stage fills them); but every axis that is not NaN must itself be finite and
    within the stream's bound (``<stream>_axis_out_of_range``, after the norm), so that a row
    with a NaN beside an infinite or absurd value (``1e308``) is rejected, not kept.

    Parameters
    ----------
    stream : str
        Canonical stream name (``acc``, ``gyr``, ``mag``, ``gps``, ``ori``).
    limits : Validation
        The config section ``validation`` (norm bounds in m/s^2, rad/s, uT; GPS ranges in
        deg and m; quaternion-norm tolerance), the session kind's overrides applied.
    """
    cols = REQUIRED_VALUES[stream]
    nan = _any_nan(cols)
    if stream == "gps":
        return _gps_checks(limits)
    return [*_norm_checks(stream, cols, nan, limits), _axis_check(stream, cols, limits)]


def _axis_bound(stream: str, limits: Validation) -> tuple[float, str]:
    """The largest magnitude one axis of ``stream`` may have (the norm's upper bound)."""
    return {
        "acc": (limits.acc_norm_max_mps2, "m/s^2"),
        "gyr": (limits.gyro_max_rad_s, "rad/s"),
        "mag": (limits.mag_max_uT, "uT"),
        "ori": (1.0 + limits.ori_norm_tolerance, ""),
    }[stream]


def _axis_check(stream: str, cols: Sequence[str], limits: Validation) -> pa.Check:
    """Every axis NaN or finite within the stream's bound (an infinity never is)."""
    bound, unit = _axis_bound(stream, limits)
    ok = pl.all_horizontal([pl.col(c).is_nan() | (pl.col(c).abs() <= bound) for c in cols])
    return _row_check(
        ok, f"{stream}_axis_out_of_range", f"each axis NaN or within +-{bound} {unit}".strip()
    )


def _norm_checks(
    stream: str, cols: Sequence[str], nan: pl.Expr, limits: Validation
) -> list[pa.Check]:
    """The norm check of an inertial stream (a row holding a NaN passes)."""
    if stream == "acc":
        lo, hi = limits.acc_norm_min_mps2, limits.acc_norm_max_mps2
        return [
            _row_check(
                nan | _norm(cols).is_between(lo, hi),
                "acc_norm_out_of_range",
                f"|a| within [{lo}, {hi}] m/s^2",
            )
        ]
    if stream == "gyr":
        hi = limits.gyro_max_rad_s
        return [
            _row_check(nan | (_norm(cols) <= hi), "gyr_rate_out_of_range", f"|w| <= {hi} rad/s")
        ]
    if stream == "mag":
        lo, hi = limits.mag_min_uT, limits.mag_max_uT
        return [
            _row_check(
                nan | _norm(cols).is_between(lo, hi),
                "mag_magnitude_out_of_range",
                f"|m| within [{lo}, {hi}] uT",
            )
        ]
    tol = limits.ori_norm_tolerance
    return [
        _row_check(
            nan | ((_norm(cols) - 1.0).abs() <= tol),
            "ori_norm_out_of_range",
            f"| |q| - 1 | <= {tol}",
        )
    ]


def _gps_checks(limits: Validation) -> list[pa.Check]:
    """Latitude, longitude, altitude and accuracy ranges; the null island (``0, 0``)."""
    (la0, la1), (lo0, lo1), (al0, al1) = (
        limits.lat_range_deg,
        limits.lon_range_deg,
        limits.alt_range_m,
    )
    checks = [
        _row_check(
            pl.col("lat_deg").is_nan() | pl.col("lat_deg").is_between(la0, la1),
            "lat_out_of_range",
            f"lat within [{la0}, {la1}] deg",
        ),
        _row_check(
            pl.col("lon_deg").is_nan() | pl.col("lon_deg").is_between(lo0, lo1),
            "lon_out_of_range",
            f"lon within [{lo0}, {lo1}] deg",
        ),
        _row_check(
            pl.col("alt_m").is_null()
            | pl.col("alt_m").is_nan()
            | pl.col("alt_m").is_between(al0, al1),
            "alt_out_of_range",
            f"alt within [{al0}, {al1}] m",
        ),
        _row_check(
            pl.col("accuracy_m").is_null()
            | pl.col("accuracy_m").is_nan()
            | ((pl.col("accuracy_m") >= 0) & pl.col("accuracy_m").is_finite()),
            "accuracy_negative",
            "accuracy >= 0 m and finite",
        ),
    ]
    if limits.reject_null_island:
        checks.append(
            _row_check(
                ~((pl.col("lat_deg") == 0) & (pl.col("lon_deg") == 0)),
                "null_island",
                "not exactly lat = lon = 0 (a receiver's 'no fix')",
            )
        )
    return checks


def validated_schema(stream: str, limits: Validation) -> pa.DataFrameSchema:
    """The schema every validated frame of ``stream`` passes: dtypes, ranges, order, no dups.

    ``limits`` (:class:`~sightline.settings.validation.Validation`) gives the ranges
    (:func:`range_checks`).
    """
    schema = copy.deepcopy(STREAM_MODELS[stream].to_schema())
    values = [c for c in schema.columns if c not in ("line", "t_raw", "t_s")]
    schema.checks = [
        *schema.checks,
        _row_check(pl.col("t_s").is_finite(), "t_not_finite", "t_s finite"),
        _row_check(pl.col("t_s").diff().fill_null(0.0) >= 0, "t_not_sorted", "t_s non-decreasing"),
        _row_check(
            ~pl.struct("t_raw", *values).is_duplicated(), "duplicate", "no exact duplicate rows"
        ),
        _row_check(
            ~pl.any_horizontal([pl.col(c).is_null() for c in REQUIRED_VALUES[stream]]),
            "null_value",
            "required values present (NaN allowed)",
        ),
        *range_checks(stream, limits),
    ]
    return schema


def range_schema(stream: str, limits: Validation) -> pa.DataFrameSchema:
    """The stream's model with only its physical-range checks (``limits``: Validation)."""
    schema = copy.deepcopy(STREAM_MODELS[stream].to_schema())
    schema.checks = [*schema.checks, *range_checks(stream, limits)]
    return schema


def failing_rows(schema: pa.DataFrameSchema, df: pl.DataFrame) -> pl.DataFrame:
    """Row index and check name of every per-row failure of ``schema`` on ``df``.

    Returns
    -------
    DataFrame
        ``index`` (u32, 0-based row of ``df``), ``check`` (str), first failing check per row
        in the schema's check order. Column-level failures (dtype, missing column) raise
        ``pandera.errors.SchemaErrors``.
    """
    try:
        schema.validate(df, lazy=True)
    except pa.errors.SchemaErrors as exc:
        fc = exc.failure_cases
        names = pl.DataFrame(
            {
                "check_number": list(range(len(schema.checks))),
                "name": [c.name for c in schema.checks],
            },
            schema={"check_number": pl.Int32, "name": pl.String},
        )
        fc = fc.join(names, on="check_number", how="left")
        frame_level = fc.filter(pl.col("schema_context") == "DataFrameSchema")
        other = fc.filter(pl.col("schema_context") != "DataFrameSchema")
        if other.height or frame_level["index"].null_count():
            raise
        return (
            frame_level.select(
                pl.col("index").cast(pl.UInt32), pl.col("name").alias("check"), "check_number"
            )
            .sort("index", "check_number")
            .unique("index", keep="first", maintain_order=True)
            .select("index", "check")
        )
    return pl.DataFrame(schema={"index": pl.UInt32, "check": pl.String})
