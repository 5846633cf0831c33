"""Every registered controller, built-in or plug-in, follows the protocol."""

import sys
from pathlib import Path

import pytest

from controllers.conformance import check_controller
from controllers.registry import controller_names, load_plugins
from evaluator.cli import main
from evaluator.errors import ConfigError

sys.path.insert(0, str(Path(__file__).parent / "plugins"))
load_plugins(["proportional_plugin"])


@pytest.mark.parametrize("name", controller_names())
def test_every_registered_controller_conforms(name):
    check_controller(name)


def test_plugin_is_registered_beside_the_builtins():
    assert {"smc", "ii", "pbc_pi", "test_proportional"} <= set(controller_names())


def test_broken_plugin_is_a_config_error():
    with pytest.raises(ConfigError, match="no_such_lab_module"):
        load_plugins(["no_such_lab_module"])


def test_controllers_command_lists_gains_with_units_and_meaning(capsys):
    assert main(["controllers", "--check"]) == 0
    out = capsys.readouterr().out
    assert ("ii (uses its model of the car)  [conformant]\n"
            "  lam = 8.0 [1/s]  slope of the manifold z = e_dot + lam e (24)\n"
            "  K1 = 2.0 [1/s]  proportional gain of the off-the-manifold dynamics (25)\n"
            "  K2 = 0.5 [1/s^2]  integral gain of the off-the-manifold dynamics (25)\n") in out
    assert "stanley (model-free)  [conformant]\n" in out
    # A plug-in without units or meanings: the default alone.
    assert "test_proportional (uses its model of the car)  [conformant]\n  k_e = 0.05\n  k_psi = 0.5\n" in out


def test_a_plugin_controller_drives_a_co_simulated_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "straight", "--controller", "test_proportional", "--plugin", "proportional_plugin",
                 "--offset", "0.3", "--duration", "10", "--out", str(out)]) == 0
    line = capsys.readouterr().out
    assert "straight test_proportional seed 0: ok" in line and (out / "timeseries.parquet").is_file()


def test_evaluate_run_debug_prints_the_traceback_of_an_error_run(tmp_path, capsys):
    """A plug-in raising at t = 1 s: exit 1, status error in the line; the traceback, which
    names the raising method, only with --debug."""
    args = ["run", "straight", "--controller", "test_raising", "--plugin", "faulty_plugin", "--duration", "2"]
    assert main([*args, "--out", str(tmp_path / "plain")]) == 1
    plain = capsys.readouterr()
    assert "test_raising seed 0: error (RuntimeError: boom after one second)" in plain.out
    assert "Traceback" not in plain.err
    assert main([*args, "--out", str(tmp_path / "debug"), "--debug"]) == 1
    debug = capsys.readouterr()
    assert "Traceback (most recent call last)" in debug.err and "in fail" in debug.err
