"""``evaluate run --gain NAME=VALUE``: the override reaches the law, bad input is one line."""

import json

import numpy as np
import pytest

from evaluator.cli import main
from evaluator.trajectory import TIMESERIES_SUFFIX, read_timeseries


def test_gain_overrides_reach_the_pbc_pi_law(tmp_path, capsys):
    """On the straight (rho = 0, so delta* = 0) the command is -(kI int z + kP z) ke, Tagne (55),
    with the overridden kP and kI and the logged z, ke and int z."""
    out = tmp_path / "run"
    assert main(["run", "straight", "--controller", "pbc_pi", "--gain", "kP=0.34", "--gain", "kI=0.2",
                 "--gain", "lam=0.5", "--offset", "0.2", "--duration", "2", "--out", str(out)]) == 0
    assert json.loads((out / "run.json").read_text())["gains"] == {"kP": 0.34, "kI": 0.2, "lam": 0.5}
    series = read_timeseries(out / f"timeseries{TIMESERIES_SUFFIX}")
    np.testing.assert_allclose(series["ctrl_z"], series["lateral_error_rate"] + 0.5 * series["lateral_error"],
                               atol=1e-12)
    expected = -(0.2 * series["ctrl_integral_z"] + 0.34 * series["ctrl_z"]) * series["ctrl_ke"]
    np.testing.assert_allclose(series["steer_cmd"], expected, atol=1e-12)
    assert "straight pbc_pi seed 0: ok" in capsys.readouterr().out


@pytest.mark.parametrize("gains, words", [
    (["kX=1"], ["--gain", "unknown gain 'kX'", "allowed: lam, kP, kI, k0, emax"]),
    (["kP=-1"], ["--gain", "kP must be a finite number >= 0"]),
    (["kP=fast"], ["--gain kP", "'fast' is not allowed", "a number"]),
    (["kP"], ["--gain", "NAME=VALUE"]),
    (["kP=1", "kP=2"], ["--gain kP", "given twice"]),
])
def test_bad_gain_is_one_line_and_exit_2(tmp_path, capsys, gains, words):
    argv = ["run", "straight", "--controller", "pbc_pi", "--out", str(tmp_path / "run")]
    for gain in gains:
        argv += ["--gain", gain]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and all(word in err[0] for word in words), err
    assert not (tmp_path / "run").exists()
