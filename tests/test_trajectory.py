"""The time-series file: exact round trip through plain pandas, its encoding, its version."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from evaluator.errors import ConfigError
from evaluator.trajectory import (FLOAT_ENCODING, SCHEMA_KEY, TIMESERIES_SCHEMA_VERSION, file_digest,
                                  read_timeseries, timeseries_bytes, write_timeseries)


def awkward_series(rows: int = 2000) -> pd.DataFrame:
    """Float columns with what an exact format must keep: nan, +-inf, -0.0, subnormals, the
    extremes, a constant column and a noisy one."""
    rng = np.random.default_rng(7)
    special = np.array([np.nan, np.inf, -np.inf, -0.0, 0.0, 5e-324, -2.2250738585072014e-308,
                        np.finfo(float).max, np.finfo(float).min, 1.0 / 3.0])
    return pd.DataFrame({"t": np.arange(rows) * 0.01,
                         "special": np.resize(special, rows),
                         "constant": np.full(rows, 0.8),
                         "noise": rng.standard_normal(rows) * 1e-3,
                         "collision": (np.arange(rows) % 97 == 0).astype(float)})


def test_plain_pandas_reads_back_every_bit(tmp_path):
    frame = awkward_series()
    path = tmp_path / "run.parquet"
    digest = write_timeseries(frame, path)
    plain = pd.read_parquet(path)
    assert list(plain.columns) == list(frame.columns) and isinstance(plain.index, pd.RangeIndex)
    for name in frame.columns:  # bit patterns, so -0.0 and the nan payload count too
        assert np.array_equal(plain[name].to_numpy().view(np.int64), frame[name].to_numpy().view(np.int64)), name
    assert read_timeseries(path).equals(frame)
    assert digest == file_digest(path) and len(digest) == 64


def test_float_columns_are_byte_stream_split_without_dictionaries_or_statistics(tmp_path):
    path = tmp_path / "run.parquet"
    write_timeseries(awkward_series(), path)
    metadata = pq.ParquetFile(path).metadata
    assert metadata.metadata[SCHEMA_KEY] == str(TIMESERIES_SCHEMA_VERSION).encode()
    for group in range(metadata.num_row_groups):
        for index in range(metadata.num_columns):
            column = metadata.row_group(group).column(index)
            assert FLOAT_ENCODING in column.encodings and column.compression == "LZ4", column.path_in_schema  # LZ4_RAW, as pyarrow names it
            assert not {"PLAIN_DICTIONARY", "RLE_DICTIONARY"} & set(column.encodings), column.path_in_schema
            assert not column.is_stats_set, column.path_in_schema


def test_a_file_of_the_former_encoding_still_reads(tmp_path):
    """Version 2 files written before (pandas metadata, dictionaries, statistics) read the same."""
    import pyarrow as pa

    frame = awkward_series(300)
    table = pa.Table.from_pandas(frame, preserve_index=False)
    table = table.replace_schema_metadata({**table.schema.metadata, SCHEMA_KEY: b"2"})
    path = tmp_path / "former.parquet"
    pq.write_table(table, path, compression="zstd")
    assert read_timeseries(path).equals(frame)
    assert timeseries_bytes(frame) != path.read_bytes()


def test_other_schema_versions_and_foreign_files_are_refused(tmp_path):
    import pyarrow as pa

    foreign = tmp_path / "foreign.parquet"
    pq.write_table(pa.table({"t": [0.0]}), foreign)
    with pytest.raises(ConfigError, match="not a lateval time series"):
        read_timeseries(foreign)
    newer = tmp_path / "newer.parquet"
    pq.write_table(pa.table({"t": [0.0]}, metadata={SCHEMA_KEY: b"99"}), newer)
    with pytest.raises(ConfigError, match="schema 99"):
        read_timeseries(newer)
