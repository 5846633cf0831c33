"""``evaluate analyze``: passivity and stability of the paper's loops on the design model.

    evaluate analyze [--vehicle NAME] [--speed V] [--mu MU] [--speeds START:STOP:STEP]
                     [--model-error FIELD=FACTOR ...] [--model-mu MU]

prints ``mu0`` over the speed range (Tagne Proposition 5), then at one speed and friction: the
coefficients (37) of ``H0``, the minimum of ``Re H0(jw)``, the Routh table of the I&I error
polynomial (29) and the closed-loop poles of the three controllers with their default gains,
the controllers using the (optionally wrong) model given by ``--model-error`` and ``--model-mu``.
The analysis modules are imported by the handler (python-control is slow to import).
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from evaluator.errors import ConfigError
from evaluator.validation import MAX_FRICTION
from evaluator.vehicle.params import DEFAULT_VEHICLE, vehicle_preset, with_model_error

if TYPE_CHECKING:
    import numpy as np

"""Allowed friction: (low, high] [-]."""
MAX_SPEEDS = 1000
"""Most rows of the mu0 table."""


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "analyze",
        help="mu0, H0 positive realness, Routh table and closed-loop poles on the design model",
        description="Passivity and stability of the paper's loops on the linear design model: mu0 over a speed "
                    "range (Tagne Prop. 5), min Re H0(jw), the Routh table of the I&I polynomial (29) and the "
                    "closed-loop poles of the three controllers.",
    )
    parser.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME", help=f"vehicle preset (default {DEFAULT_VEHICLE})")
    parser.add_argument("--speed", default="20", metavar="V", help="speed of the single-point analysis [m/s] (default 20)")
    parser.add_argument("--mu", default="1.0", metavar="MU", help="plant friction of the single-point analysis (default 1.0)")
    parser.add_argument("--speeds", default="10:40:5", metavar="START:STOP:STEP", help="START:STOP:STEP of the mu0 table [m/s] (default 10:40:5)")
    parser.add_argument("--model-error", action="append", default=[], metavar="FIELD=FACTOR",
                        help="multiply a field of the controllers' model, e.g. Cf=0.6 (repeatable)")
    parser.add_argument("--model-mu", default=None, metavar="MU", help="friction the controllers assume (default: --mu)")
    parser.set_defaults(handler=run_analyze)


def _number(option: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"{option}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ConfigError(f"{option}: expected a finite number, got {text!r}")
    return value


def parse_speed(option: str, text: str) -> float:
    """A speed [m/s] > 0; ConfigError naming ``option`` otherwise."""
    value = _number(option, text)
    if value <= 0:
        raise ConfigError(f"{option} must be > 0 m/s, got {text}")
    return value


def parse_mu(option: str, text: str) -> float:
    """A friction in (0, MAX_FRICTION]; ConfigError naming ``option`` otherwise."""
    value = _number(option, text)
    if not 0.0 < value <= MAX_FRICTION:
        raise ConfigError(f"{option} must be in (0, {MAX_FRICTION:g}], got {text}")
    return value


def parse_speed_range(text: str) -> list[float]:
    """``START:STOP:STEP`` [m/s] to the speeds START, START+STEP, ... <= STOP."""
    parts = text.split(":")
    if len(parts) != 3:
        raise ConfigError(f"--speeds must be START:STOP:STEP in m/s, got {text!r}")
    start, stop = parse_speed("--speeds START", parts[0]), parse_speed("--speeds STOP", parts[1])
    step = parse_speed("--speeds STEP", parts[2])
    if stop < start:
        raise ConfigError(f"--speeds STOP must be >= START, got {text!r}")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count > MAX_SPEEDS:
        raise ConfigError(f"--speeds gives {count} speeds; at most {MAX_SPEEDS}")
    return [start + i * step for i in range(count)]


def parse_model_errors(items: list[str]) -> dict[str, float]:
    """``["Cf=0.6", ...]`` to ``{"Cf": 0.6}``; the fields are checked by ``with_model_error``."""
    errors: dict[str, float] = {}
    for item in items:
        field, sep, factor = item.partition("=")
        if not sep:
            raise ConfigError(f"--model-error must be FIELD=FACTOR, e.g. Cf=0.6, got {item!r}")
        errors[field.strip()] = _number(f"--model-error {field.strip()}", factor)
    return errors


def _format_poles(poles: np.ndarray) -> str:
    """Poles as ``-8, -5.9±10.7j``: one entry per conjugate pair, left to right."""
    entries = []
    for pole in poles:
        if pole.imag < 0:
            continue
        entries.append(f"{pole.real:.4g}" if pole.imag == 0 else f"{pole.real:.4g}±{pole.imag:.4g}j")
    return ", ".join(entries)


def _format_polynomial(coefficients: tuple[float, ...]) -> str:
    """``(1, 10, 16.5, 4)`` as ``s^3 + 10 s^2 + 16.5 s + 4``."""
    degree = len(coefficients) - 1
    terms = []
    for i, c in enumerate(coefficients):
        power = degree - i
        variable = "" if power == 0 else "s" if power == 1 else f"s^{power}"
        terms.append(variable if c == 1 and variable else f"{c:g} {variable}".strip())
    return " + ".join(terms)


def _stability_verdict(poles: np.ndarray) -> str:
    return "stable" if bool((poles.real < 0).all()) else "UNSTABLE"


def run_analyze(args: argparse.Namespace) -> int:
    from controllers.base import ControllerModel
    from controllers.ii import IIGains
    from controllers.pbc_pi import PBCGains
    from controllers.smc import SMCGains
    from evaluator.analysis.passivity import min_re_h0, mu0
    from evaluator.analysis.stability import (ii_error_polynomial, ii_loop_poles, pbc_pi_loop_poles,
                                              routh_table, smc_sliding_poles)
    from evaluator.analysis.transfer import h0_coefficients

    plant = vehicle_preset(args.vehicle)
    speed = parse_speed("--speed", args.speed)
    mu = parse_mu("--mu", args.mu)
    speeds = parse_speed_range(args.speeds)
    model_mu = mu if args.model_mu is None else parse_mu("--model-mu", args.model_mu)
    model_errors = parse_model_errors(args.model_error)
    model = ControllerModel(with_model_error(plant, model_errors), model_mu)
    mu_max = MAX_FRICTION

    print(f"vehicle {plant.name} ({plant.source})")
    print()
    print(f"mu0: H0 = delta~ -> e_ddot is strongly strictly positive real for mu0 < mu <= {mu_max:g}"
          " (Tagne Prop. 5)")
    print(f"{'Vx [m/s]':>10}  {'mu0 [-]':>10}")
    for vx in speeds:
        value = mu0(plant, vx, mu_max)
        print(f"{vx:>10.4g}  {value:>10.5f}" if math.isfinite(value) else f"{vx:>10.4g}  {'> ' + format(mu_max, 'g'):>10}")
    print()

    k = h0_coefficients(plant, mu, speed)
    minimum = min_re_h0(plant, mu, speed)
    where = "w -> inf" if math.isinf(minimum.omega) else f"w = {minimum.omega:.4g} rad/s"
    print(f"at Vx = {speed:g} m/s, mu = {mu:g}:")
    print(f"  H0 = (a s^2 + b s + c)/(s^2 + d s + f), (37): a = {k.a:.6g}, b = {k.b:.6g}, c = {k.c:.6g},"
          f" d = {k.d:.6g}, f = {k.f:.6g}")
    print(f"  min Re H0(jw) = {minimum.value:.6g} m/s^2/rad at {where}; Re H0(j inf) = a = {minimum.at_infinity:.6g};"
          f" H0 Hurwitz: {'yes' if minimum.hurwitz else 'no'}; strongly SPR: {'yes' if minimum.strongly_spr else 'no'}")

    ii, pbc, smc = IIGains(), PBCGains(), SMCGains()
    polynomial = ii_error_polynomial(ii)
    table = routh_table(polynomial)
    verdict = ("Hurwitz" if table.hurwitz else f"not Hurwitz ({table.rhp_roots} right half-plane roots)"
               if table.complete else "not Hurwitz (a zero in the first column)")
    print(f"  I&I error polynomial (29), lam = {ii.lam:g}, K1 = {ii.K1:g}, K2 = {ii.K2:g}: {_format_polynomial(polynomial)}")
    print(f"  Routh first column: {', '.join(f'{x:.6g}' for x in table.first_column)} -> {verdict}")
    print()

    print(f"closed-loop poles [1/s] on the design model (plant {plant.name}, mu = {mu:g};"
          f" controller model {', '.join(f'{f} x{v:g}' for f, v in model_errors.items()) or 'exact'},"
          f" mu = {model_mu:g}), default gains:")
    rows = [("ii", ii_loop_poles(plant, mu, speed, model, ii), "linear, states (beta, r, e_dot, e, int e)")]
    for label, ke in (("pbc_pi", 1.0), ("pbc_pi", pbc.ke_max)):
        note = "linearised at e = 0, ke = 1" if ke == 1.0 else f"ke frozen at its maximum {ke:.4g}"
        rows.append((label, pbc_pi_loop_poles(plant, mu, speed, pbc, ke), note))
    for label, poles, note in rows:
        print(f"  {label:<7} {_stability_verdict(poles):<9} {_format_poles(poles)}   ({note})")
    sliding = smc_sliding_poles(plant, mu, speed, smc)
    print(f"  {'smc':<7} {'sliding':<9} surface {sliding.surface:g}; zero dynamics {_format_poles(sliding.zero_dynamics)}"
          "   (super-twisting is not linear: the dynamics on s = 0)")
    return 0
