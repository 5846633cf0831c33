"""The time series of one run: one row per controller step (logged into an array by
:mod:`evaluator.segment`), then a DataFrame.

Column names are a contract (README, "Time-series columns"): ``BASE_COLUMNS`` for every run,
then ``ctrl_<name>`` for each controller diagnostic, then the columns the co-simulation adds.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import pandas as pd

from evaluator.errors import ConfigError
from evaluator.files import make_folder, write_atomic

BASE_COLUMNS = (
    "t", "x", "y", "yaw", "vx", "vy", "ax", "yaw_rate", "beta", "ay",
    "s", "lateral_error", "lateral_error_rate", "heading_error", "curvature_ref", "yaw_rate_ref",
    "heading_rate_ref", "steer_cmd", "steer", "mu",
    "meas_yaw_rate", "meas_beta", "meas_lateral_error", "meas_lateral_error_rate", "meas_heading_error",
    "controller_time",
)
"""Units: t [s]; x, y [m] (centre of gravity); yaw [rad]; vx, vy [m/s] (body frame); ax, ay
[m/s^2]; yaw_rate [rad/s]; beta [rad]; s [m]; lateral_error [m] (left positive);
lateral_error_rate [m/s]; heading_error [rad]; curvature_ref [1/m]; yaw_rate_ref = vx
curvature_ref [rad/s]; heading_rate_ref [1/m] the path's d(heading)/ds at s (the estimator's
input); steer_cmd, steer [rad] (command, road-wheel angle); mu [-];
meas_* what the controller was given; controller_time [s] (wall time of the call)."""


TIMESERIES_SCHEMA_VERSION = 2
"""Version of the time-series file layout; bumped when columns change meaning (2: Parquet)."""
TIMESERIES_SUFFIX = ".parquet"
"""File name suffix of a saved time series."""
SCHEMA_KEY = b"lateval.timeseries_schema"
"""Key of the schema version in the Parquet file's key-value metadata."""
COMPRESSION = "lz4"
FLOAT_ENCODING = "BYTE_STREAM_SPLIT"
"""Parquet compression (pyarrow writes "lz4" as the format's LZ4_RAW codec) and encoding of
the float columns. Written without dictionaries (float samples seldom repeat: dictionary
encoding took 14 of the 18 ms of a 90 s series) or column statistics, the float columns
byte-stream split before compression: a 90 s, 36-column series encodes in about 3.5 ms of CPU
into 1.49 MB (zstd: 5.2 ms, 1.47 MB; snappy 3.2 ms, 1.65 MB; the former pandas table with
dictionaries: 22 ms, 1.8 MB). benchmarks/timeseries_write.py measures it."""


def timeseries_bytes(frame: pd.DataFrame) -> bytes:
    """``frame`` as the bytes of a Parquet file (no index) with the schema version in its
    metadata; ``pandas.read_parquet`` reads it back exactly. The Arrow table takes the
    columns' arrays as they are (no pandas conversion)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({name: frame[name].to_numpy() for name in frame.columns},
                     metadata={SCHEMA_KEY: str(TIMESERIES_SCHEMA_VERSION).encode()})
    floats = [field.name for field in table.schema if pa.types.is_floating(field.type)]
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression=COMPRESSION, use_dictionary=False, write_statistics=False,
                   column_encoding=dict.fromkeys(floats, FLOAT_ENCODING))
    return sink.getvalue().to_pybytes()


def write_timeseries(frame: pd.DataFrame, path: Path) -> str:
    """Write ``frame`` as Parquet at ``path`` atomically; return the SHA-256 of the file
    (hex), which the run record keeps. Raises :class:`evaluator.files.WriteError`."""
    data = timeseries_bytes(frame)
    make_folder(path.parent)
    write_atomic(path, data)
    return hashlib.sha256(data).hexdigest()


def file_digest(path: Path) -> str | None:
    """SHA-256 (hex) of the file at ``path``, None when it cannot be read."""
    try:
        with open(path, "rb") as stream:
            return hashlib.file_digest(stream, "sha256").hexdigest()
    except OSError:
        return None


def read_timeseries(path: Path) -> pd.DataFrame:
    """Read a file written by :func:`write_timeseries` (the values round-trip exactly).

    Raises
    ------
    ConfigError
        When the file is not a lateval time series or has another schema version.
    OSError, ValueError
        When it cannot be read or is not Parquet (pyarrow's ``ArrowInvalid`` is a ValueError).
    """
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    version = (table.schema.metadata or {}).get(SCHEMA_KEY)
    if version is None:
        raise ConfigError(f"{path}: not a lateval time series (no {SCHEMA_KEY.decode()} in its metadata)")
    if int(version) != TIMESERIES_SCHEMA_VERSION:
        raise ConfigError(f"{path}: time-series schema {int(version)}, this version reads {TIMESERIES_SCHEMA_VERSION}")
    return table.to_pandas()
