"""``evaluate export DIR --csv``: the time series of an output directory as plain CSV.

Each ``DIR/timeseries/<run_id>.parquet`` becomes ``<target>/<run_id>.csv`` (a header row of
the column names, then one row per sample, 17 significant digits so the values round-trip
exactly; loadable with ``pandas.read_csv``).
"""

from __future__ import annotations

from pathlib import Path

from evaluator.campaign.execute import TIMESERIES_DIR
from evaluator.errors import ConfigError
from evaluator.files import make_folder, write_atomic
from evaluator.trajectory import TIMESERIES_SUFFIX, read_timeseries


def export_csv(out_dir: Path, target: Path) -> int:
    """Write every time series of ``out_dir`` as CSV into ``target``; return how many."""
    files = sorted((Path(out_dir) / TIMESERIES_DIR).glob(f"*{TIMESERIES_SUFFIX}"))
    if not files:
        raise ConfigError(f"{out_dir}: no time series in {TIMESERIES_DIR}/ (is it a campaign output directory?)")
    make_folder(target)
    for path in files:
        try:
            frame = read_timeseries(path)
        except (OSError, ValueError) as error:
            raise ConfigError(f"{path}: unreadable time series ({error}); run the campaign again to rebuild it") from None
        run_id = path.name[: -len(TIMESERIES_SUFFIX)]
        write_atomic(Path(target) / f"{run_id}.csv", frame.to_csv(index=False, float_format="%.17g",
                                                                    lineterminator="\n"))
    return len(files)
