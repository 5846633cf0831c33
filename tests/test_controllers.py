"""The paper's controllers on the exact design model, against the paper's closed forms."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers.base import ControllerModel, Measurement, PathReference
from controllers.pbc_pi import PBCGains
from controllers.registry import controller_names, create_controller, register
from evaluator.cli import main
from evaluator.ego import InitialCondition
from evaluator.errors import ConfigError
from evaluator.standalone import run_standalone
from evaluator.vehicle.actuator import ActuatorParams
from evaluator.vehicle.params import vehicle_preset

SEDAN = vehicle_preset("rajamani_sedan")
OFFSET = InitialCondition(lateral_offset=0.3)


def exact_run(controller, duration=10.0, control_dt=0.01, gains=None):
    """Linear plant, ideal actuator and sensors, straight road, 20 m/s, 0.3 m off and aligned."""
    return run_standalone(controller=controller, vehicle=SEDAN, plant="linear", gains=gains,
                          actuator=ActuatorParams.ideal(), speed=20.0, duration=duration,
                          initial=OFFSET, control_dt=control_dt)


def test_ii_lateral_error_follows_equation_28():
    lam, K1, K2 = 8.0, 2.0, 0.5

    def closed_loop_28(t, x):
        integral_e, e, e_dot = x
        return [e, e_dot, -(K1 + lam) * e_dot - (K1 * lam + K2) * e - K2 * lam * integral_e]

    # At 1 kHz the zero-order hold of the sampled controller adds 0.2 mm; at the default
    # 100 Hz it adds 2.4 mm, which is sampling, not the control law.
    df = exact_run("ii", control_dt=0.001)
    reference = solve_ivp(closed_loop_28, (0, 10), [0.0, 0.3, 0.0], t_eval=df.t.to_numpy(),
                          rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(reference.y[1] - df.lateral_error.to_numpy())) < 1e-3


def test_smc_reaches_the_surface_in_finite_time_then_e_decays_at_lambda():
    df = exact_run("smc", duration=8.0)
    s = df.ctrl_s.to_numpy()
    band = 1e-3
    outside = np.flatnonzero(np.abs(s) >= band)
    first = int(outside[-1]) + 1  # from here on s stays in the band
    # The paper's alpha1 = alpha2 = 0.008 give s_dot = (mu Cf/m) delta_ST with effective gains
    # of about 0.8: s overshoots once and stays within 1e-3 after about 4.5 s.
    assert first < len(s) - 200 and df.t[first] < 6.0


def test_smc_on_the_surface_e_decays_at_lambda():
    """Started on s = 0 (e = 0.3 m, e_dot = -lam e through the heading), s stays in a small
    band and e(t) = e0 exp(-lam t) up to band / lam, since e_dot + lam e = s."""
    lam, e0, vx = 8.0, 0.3, 20.0
    start = InitialCondition(lateral_offset=e0, heading_error=math.asin(-lam * e0 / vx))
    df = run_standalone(controller="smc", vehicle=SEDAN, plant="linear", actuator=ActuatorParams.ideal(),
                        speed=vx, duration=1.0, initial=start, control_dt=0.001)
    band = np.max(np.abs(df.ctrl_s.to_numpy()))
    assert band < 0.02
    predicted = e0 * np.exp(-lam * df.t.to_numpy())
    assert np.max(np.abs(df.lateral_error.to_numpy() - predicted)) <= band / lam


def test_pbc_gain_schedule_56_57():
    model = ControllerModel(SEDAN, 1.0)
    pbc = create_controller("pbc_pi", model)
    ref = PathReference(0.0, 0.0)
    at_zero = pbc.step(Measurement(0, 20, 0, 0, 0.0, 0.0, 0), ref, 0.01)
    assert at_zero.diagnostics["ke"] == 1.0
    for e in (0.25, 0.4, -3.0):
        saturated = pbc.step(Measurement(0, 20, 0, 0, e, 0.0, 0), ref, 0.01)
        assert saturated.diagnostics["ke"] == pytest.approx(math.cosh(12 * 0.25))
    assert PBCGains().ke_max == pytest.approx(10.0677, abs=1e-4)


def test_pbc_converges_from_the_offset_with_stabilising_gains():
    df = exact_run("pbc_pi", duration=20.0, gains={"kP": 0.15, "kI": 0.15})
    assert df.ctrl_ke.max() == pytest.approx(math.cosh(12 * 0.25), rel=1e-9)  # e(0) = 0.3 > emax
    assert df[df.t > 15.0].lateral_error.abs().max() < 1e-3


def test_pbc_with_the_paper_gains_ends_in_a_limit_cycle_on_the_design_model():
    """Finding, not a target: with kP = kI = 0.015 the loop linearised at e = 0 (ke = 1) has
    poles 0.16 +/- 3.8j at 20 m/s for this sedan (see tests/test_analysis.py); the ke schedule
    raises the gain at larger errors, so the error neither grows nor decays: it settles on a
    limit cycle of about 0.28 m (0.25 m at a 1 kHz controller rate)."""
    df = exact_run("pbc_pi", duration=40.0)
    late = df[df.t > 30.0].lateral_error.abs().max()
    middle = df[(df.t > 20.0) & (df.t <= 30.0)].lateral_error.abs().max()
    assert 0.2 < late < 0.35
    assert late == pytest.approx(middle, rel=0.02)


@pytest.mark.parametrize("name", ["smc", "ii", "pbc_pi"])
def test_reset_clears_integrator_states(name):
    ctrl = create_controller(name, ControllerModel(SEDAN, 1.0))
    meas, ref = Measurement(0, 20, 0.01, 0.001, 0.2, 0.1, 0.01), PathReference(0, 0.01)
    first = [ctrl.step(meas, ref, 0.01).steer for _ in range(5)]
    ctrl.reset()
    again = [ctrl.step(meas, ref, 0.01).steer for _ in range(5)]
    assert first == again and first[0] != first[-1]


def test_registry_names_and_errors():
    assert {"ii", "pbc_pi", "smc"} <= set(controller_names())
    model = ControllerModel(SEDAN, 1.0)
    with pytest.raises(ConfigError, match="unknown controller .lqg.; allowed: ii, lqr, mpc, pbc_pi, (.*, )?pure_pursuit, smc, stanley"):
        create_controller("lqg", model)
    with pytest.raises(ConfigError, match="K1"):
        create_controller("ii", model, {"K1": -1.0})
    with pytest.raises(ConfigError, match="unknown gain 'kp'"):
        create_controller("pbc_pi", model, {"kp": 1.0})
    with pytest.raises(ConfigError, match="already registered"):
        register("smc", object, PBCGains)


def test_cli_bad_input_is_one_line_and_exit_2(capsys):
    assert main(["demo", "--vehicle", "tesla"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tesla" in err[0] and "rajamani_sedan" in err[0]


@pytest.mark.parametrize("rho", [0.02, -0.01])
def test_feed_forward_alone_holds_a_constant_curve_from_its_equilibrium(rho):
    """PBC-PI with kP = kI = 0 is the feed-forward delta* (7) alone. Started at (6)-(7) on a
    circle, the linear plant stays on it: the lateral error stays at the order of the
    small-angle approximation of the design model (the car circles at 1/(rho cos beta*)),
    well under a millimetre over 10 s, and the yaw rate stays at r* = vx rho."""
    df = run_standalone(controller="pbc_pi", vehicle=SEDAN, plant="linear", gains={"kP": 0.0, "kI": 0.0},
                        actuator=ActuatorParams.ideal(), speed=20.0, curvature=rho, duration=10.0,
                        initial=InitialCondition(steady_state=True))
    assert df.lateral_error.abs().max() < 1e-3
    assert np.allclose(df.yaw_rate, 20.0 * rho, rtol=1e-9)
