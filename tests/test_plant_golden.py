"""Golden right-hand-side vectors of the nonlinear plant, from an independent computation.

The expected vectors are computed here, in plain Python, from the equations the plant
documents (evaluator/vehicle/plants.py): Pacejka's Magic Formula axle forces with peak mu Fz
and stiffness proportional to the load (Pacejka 2012, eq. 4.49), static loads plus the
longitudinal load transfer m ax h / L (Rajamani 2012, Section 4.2), the front force projected
by cos(delta), the global-frame kinematics, and below the low-speed switch the relaxation
towards the kinematic single-track model (Rajamani 2012, Section 2.2). None of the plant's code
is called for them. Tolerance: 1e-9 relative (and 1e-9 absolute near zero), because both sides
evaluate the same double-precision formulas in a different order and through different libm
calls; any modelling difference is orders of magnitude larger.
"""

import math

import pytest

from evaluator.vehicle.params import GRAVITY, vehicle_preset
from evaluator.vehicle.plants import LOW_SPEED, LOW_SPEED_RELAXATION, NONLINEAR, pack_params, rates

SEDAN = vehicle_preset("rajamani_sedan")


def magic_formula(alpha, mu, Fz, C_axle, Fz0, C, E):
    B = C_axle / (C * Fz0)
    return mu * Fz * math.sin(C * math.atan(B * alpha - E * (B * alpha - math.atan(B * alpha))))


def axle_forces(v, vy, r, delta, vx, ax, mu):
    """Front and rear lateral axle forces [N] in the wheel frames, and the axle loads [N]."""
    L = v.Lf + v.Lr
    Fzf0, Fzr0 = v.m * GRAVITY * v.Lr / L, v.m * GRAVITY * v.Lf / L
    Fzf, Fzr = Fzf0 - v.m * ax * v.h_cg / L, Fzr0 + v.m * ax * v.h_cg / L
    alpha_f = delta - math.atan((vy + v.Lf * r) / vx)
    alpha_r = -math.atan((vy - v.Lr * r) / vx)
    return (magic_formula(alpha_f, mu, Fzf, v.Cf, Fzf0, v.tyre_front.C, v.tyre_front.E),
            magic_formula(alpha_r, mu, Fzr, v.Cr, Fzr0, v.tyre_rear.C, v.tyre_rear.E), Fzf, Fzr)


def expected_rates(v, psi, vy, r, delta, vx, ax, mu):
    """dX/dt, dY/dt, dpsi/dt, dvy/dt, dr/dt."""
    kinematics = (vx * math.cos(psi) - vy * math.sin(psi), vx * math.sin(psi) + vy * math.cos(psi), r)
    if vx < LOW_SPEED:
        L = v.Lf + v.Lr
        beta = math.atan(v.Lr * math.tan(delta) / L)
        return (*kinematics, (vx * math.tan(beta) - vy) / LOW_SPEED_RELAXATION,
                (vx * math.cos(beta) * math.tan(delta) / L - r) / LOW_SPEED_RELAXATION)
    Fyf, Fyr, _, _ = axle_forces(v, vy, r, delta, vx, ax, mu)
    Fyf_body = Fyf * math.cos(delta)
    return (*kinematics, (Fyf_body + Fyr) / v.m - vx * r, (v.Lf * Fyf_body - v.Lr * Fyr) / v.Iz)


STATES = {
    # name: (psi, vy, r, delta, vx, ax, mu)
    "sliding on snow": (0.7, -4.0, 0.5, 0.1, 18.0, 0.0, 0.3),
    "load transfer under braking": (-2.1, 0.35, 0.18, 0.06, 25.0, -6.0, 1.0),
    "below the low-speed switch": (1.3, 0.04, 0.12, 0.25, 0.6, 0.5, 1.0),
}


@pytest.mark.parametrize("name", sorted(STATES))
def test_the_nonlinear_right_hand_side_matches_the_equations(name):
    psi, vy, r, delta, vx, ax, mu = STATES[name]
    got = rates(NONLINEAR, psi, vy, r, delta, vx, ax, mu, pack_params(SEDAN))
    assert got == pytest.approx(expected_rates(SEDAN, psi, vy, r, delta, vx, ax, mu), rel=1e-9, abs=1e-9)


def test_the_states_exercise_what_they_are_named_for():
    v = SEDAN
    psi, vy, r, delta, vx, ax, mu = STATES["sliding on snow"]
    Fyf, Fyr, Fzf, Fzr = axle_forces(v, vy, r, delta, vx, ax, mu)
    # both axles beyond the force peak: more slip gives less force, and the force is near mu Fz
    assert abs(Fyf) > 0.9 * mu * Fzf and abs(Fyr) > 0.9 * mu * Fzr
    slipping = axle_forces(v, vy * 1.1, r, delta, vx, ax, mu)
    assert abs(slipping[0]) < abs(Fyf) and abs(slipping[1]) < abs(Fyr)
    psi, vy, r, delta, vx, ax, mu = STATES["load transfer under braking"]
    braking = expected_rates(v, psi, vy, r, delta, vx, ax, mu)
    rolling = expected_rates(v, psi, vy, r, delta, vx, 0.0, mu)
    assert abs(braking[4] - rolling[4]) > 0.01 * abs(rolling[4])  # the transfer changes the yaw acceleration
    assert STATES["below the low-speed switch"][4] < LOW_SPEED
