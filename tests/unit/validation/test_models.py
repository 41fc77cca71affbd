"""pandera models of the canonical streams and the named per-row checks."""

from __future__ import annotations

import pandera.polars as pa
import polars as pl
import pytest

from sightline.io.canonical import STREAMS, empty_stream
from sightline.settings.validation import Validation
from sightline.validation.models import STREAM_MODELS, failing_rows, range_schema, validated_schema


@pytest.mark.parametrize("stream", STREAMS)
def test_empty_canonical_frames_pass_their_model(stream):
    STREAM_MODELS[stream].validate(empty_stream(stream))
    validated_schema(stream, Validation()).validate(empty_stream(stream))


def acc(**cols):
    base = {"line": [1, 2], "t_raw": [0.0, 10.0], "t_s": [0.0, 0.01]}
    base |= {"ax_mps2": [0.0, 0.0], "ay_mps2": [0.0, 0.0], "az_mps2": [9.8, 9.8]}
    return pl.DataFrame(base | cols)


def test_model_is_strict_about_columns_and_dtypes():
    with pytest.raises(pa.errors.SchemaError):
        STREAM_MODELS["acc"].validate(acc(extra=[1, 2]))
    with pytest.raises(pa.errors.SchemaError):
        STREAM_MODELS["acc"].validate(acc().drop("az_mps2"))
    with pytest.raises(pa.errors.SchemaError):
        STREAM_MODELS["acc"].validate(acc(line=[1.0, 2.0]))
    with pytest.raises(pa.errors.SchemaError):
        STREAM_MODELS["acc"].validate(acc(line=[0, 1]))  # line numbers are 1-based
    STREAM_MODELS["acc"].validate(acc(ax_mps2=[float("nan"), 0.0]))  # NaN is allowed


def test_validated_schema_rejects_nulls_unsorted_and_duplicates():
    schema = validated_schema("acc", Validation())
    for bad in (
        acc(ax_mps2=[None, 0.0]),
        acc(t_s=[0.01, 0.0]),
        pl.concat([acc(), acc().slice(0, 1)]).sort("t_s"),
    ):
        with pytest.raises(pa.errors.SchemaError):
            schema.validate(bad)


def test_failing_rows_names_the_check_per_row():
    df = acc(az_mps2=[9.8, 300.0])
    fails = failing_rows(range_schema("acc", Validation()), df)
    assert fails.to_dicts() == [{"index": 1, "check": "acc_norm_out_of_range"}]
    assert failing_rows(range_schema("acc", Validation()), acc()).height == 0
