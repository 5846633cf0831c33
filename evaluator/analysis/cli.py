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
from pathlib import Path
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
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object (mu0, positive realness, poles as [re, im], the PBC-PI minimum "
                             "stable gain per speed) instead of the text")
    parser.add_argument("--stability-map", type=Path, metavar="STEM",
                        help="also draw the PBC-PI stable region over kP = kI and speed into STEM.png and STEM.pdf")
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


def _pairs(values: np.ndarray) -> list[list[float]]:
    """Complex numbers as ``[re, im]`` pairs (JSON has no complex type)."""
    return [[float(v.real), float(v.imag)] for v in values]


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def analysis(args: argparse.Namespace) -> dict:
    """Everything ``evaluate analyze`` reports, as the object ``--json`` prints (the text output
    is drawn from it). Poles as ``[re, im]`` pairs [1/s]; a missing or infinite value is null."""
    from controllers.base import ControllerModel
    from controllers.ii import IIGains
    from controllers.pbc_pi import MARGIN_GAINS, PBCGains
    from controllers.smc import SMCGains
    from evaluator import defaults
    from evaluator.analysis.passivity import min_re_h0, mu0
    from evaluator.analysis.pbc_gain import delay_margin, gain_margin, stable_gains
    from evaluator.sensing.sensors import SensorNoise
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

    k = h0_coefficients(plant, mu, speed)
    minimum = min_re_h0(plant, mu, speed)
    ii, pbc, smc = IIGains(), PBCGains(), SMCGains()
    polynomial = ii_error_polynomial(ii)
    table = routh_table(polynomial)
    sliding = smc_sliding_poles(plant, mu, speed, smc)
    min_gain = []
    for vx in speeds:
        stable = stable_gains(plant, mu, vx, pbc)
        min_gain.append({"speed": vx, "gain": _finite_or_none(stable.minimum), "interval": stable.is_interval,
                         "stable_set": [[low, _finite_or_none(high)] for low, high in stable.intervals]})
    lag, noise = defaults.ACTUATOR_TIME_CONSTANT, SensorNoise()
    variants = {}
    for name, variant in (("pbc_pi", pbc), ("pbc_pi_margin", PBCGains(**MARGIN_GAINS))):
        rows = []
        for vx in speeds:
            stable = stable_gains(plant, mu, vx, variant, 1.0, lag, noise.delay)  # kP = kI = g, lam of the variant
            rows.append({"speed": vx, "gain_margin": gain_margin(stable, variant.kP) if variant.kI == variant.kP else None,
                         "delay_margin": _finite_or_none(delay_margin(plant, mu, vx, variant, lag)),
                         "stable_set": [[low, _finite_or_none(high)] for low, high in stable.intervals]})
        variants[name] = {"gains": {"lam": variant.lam, "kP": variant.kP, "kI": variant.kI, "k0": variant.k0,
                                    "emax": variant.emax},
                          "steer_noise": variant.lam * variant.kP * noise.lateral_error_std, "per_speed": rows}
    return {
        "vehicle": plant.name, "source": plant.source, "speed": speed, "mu": mu, "mu_max": MAX_FRICTION,
        "controller_model": {"model_errors": model_errors, "mu": model_mu},
        "mu0": [{"speed": vx, "mu0": _finite_or_none(mu0(plant, vx, MAX_FRICTION))} for vx in speeds],
        "h0": {"a": k.a, "b": k.b, "c": k.c, "d": k.d, "f": k.f},
        "positive_real": {
            "h0_hurwitz": minimum.hurwitz, "h0_min_re": minimum.value, "h0_min_re_omega": _finite_or_none(minimum.omega),
            "h0_re_at_infinity": minimum.at_infinity, "h0_strongly_spr": minimum.strongly_spr,
            # Hz = H0 (s + lam)/s^2: a double pole at s = 0 whenever H0(0) lam != 0, never positive real.
            "hz_positive_real": k.c * pbc.lam == 0.0,
        },
        "ii_routh": {"polynomial": list(polynomial), "first_column": list(table.first_column),
                     "complete": table.complete, "hurwitz": table.hurwitz, "rhp_roots": table.rhp_roots},
        "poles": {
            "smc": {"surface": [[sliding.surface, 0.0]], "zero_dynamics": _pairs(sliding.zero_dynamics)},
            "ii": _pairs(ii_loop_poles(plant, mu, speed, model, ii)),
            "pbc_pi": _pairs(pbc_pi_loop_poles(plant, mu, speed, pbc, 1.0)),
            "pbc_pi_ke_max": _pairs(pbc_pi_loop_poles(plant, mu, speed, pbc, pbc.ke_max)),
        },
        "gains": {"ii": {"lam": ii.lam, "K1": ii.K1, "K2": ii.K2}, "smc": {"lam": smc.lam},
                  "pbc_pi": {"lam": pbc.lam, "kP": pbc.kP, "kI": pbc.kI, "ke_max": pbc.ke_max}},
        "pbc_pi_min_stable_gain": min_gain,
        # With the run's steering lag and sensing delay, ke = 1: gain margin of kP = kI (the factor
        # to either end of its stable interval, 0 when unstable) and delay margin [s] (the loop
        # delay, sensing delay included, that destabilises it), the stable set of kP = kI at the
        # variant's lam; steer_noise = lam kP sigma_e [rad].
        "pbc_pi_gain_choice": {"actuator_lag": lag, "sensing_delay": noise.delay,
                               "lateral_error_noise": noise.lateral_error_std, "variants": variants},
    }


def _complex(pairs: list[list[float]]) -> np.ndarray:
    import numpy as np

    return np.array([complex(re, im) for re, im in pairs])


def run_analyze(args: argparse.Namespace) -> int:
    result = analysis(args)
    if args.stability_map is not None:
        from evaluator.report.stability_map import draw_stability_map

        draw_stability_map(vehicle_preset(args.vehicle), result["mu"], args.stability_map)
    if args.json:
        from evaluator.files import strict_json

        print(strict_json(result), end="")
        return 0
    _print_text(result)
    return 0


def _print_text(result: dict) -> None:
    mu, speed, mu_max = result["mu"], result["speed"], result["mu_max"]
    print(f"vehicle {result['vehicle']} ({result['source']})")
    print()
    print(f"mu0: H0 = delta~ -> e_ddot is strongly strictly positive real for mu0 < mu <= {mu_max:g}"
          " (Tagne Prop. 5);")
    print(f"PBC-PI: the smallest kP = kI [rad s/m] that makes its loop (ke = 1) stable on the design model at mu = {mu:g}")
    print(f"{'Vx [m/s]':>10}  {'mu0 [-]':>10}  {'min kP = kI':>12}")
    for row, gain in zip(result["mu0"], result["pbc_pi_min_stable_gain"]):
        value = row["mu0"]
        mu0_text = f"{value:.5f}" if value is not None else "> " + format(mu_max, "g")
        gain_text = f"{gain['gain']:.4g}" if gain["gain"] is not None else "none"
        note = "" if gain["interval"] else "  (stable set not an interval: " + ", ".join(
            f"[{low:.4g}, {high:.4g}]" if high is not None else f"[{low:.4g}, inf)" for low, high in gain["stable_set"]) + ")"
        print(f"{row['speed']:>10.4g}  {mu0_text:>10}  {gain_text:>12}{note}")
    print()

    k, pr = result["h0"], result["positive_real"]
    where = "w -> inf" if pr["h0_min_re_omega"] is None else f"w = {pr['h0_min_re_omega']:.4g} rad/s"
    print(f"at Vx = {speed:g} m/s, mu = {mu:g}:")
    print(f"  H0 = (a s^2 + b s + c)/(s^2 + d s + f), (37): a = {k['a']:.6g}, b = {k['b']:.6g}, c = {k['c']:.6g},"
          f" d = {k['d']:.6g}, f = {k['f']:.6g}")
    print(f"  min Re H0(jw) = {pr['h0_min_re']:.6g} m/s^2/rad at {where}; Re H0(j inf) = a = {pr['h0_re_at_infinity']:.6g};"
          f" H0 Hurwitz: {'yes' if pr['h0_hurwitz'] else 'no'}; strongly SPR: {'yes' if pr['h0_strongly_spr'] else 'no'};"
          f" Hz positive real: {'yes' if pr['hz_positive_real'] else 'no (double pole at s = 0)'}")

    ii, pbc = result["gains"]["ii"], result["gains"]["pbc_pi"]
    routh = result["ii_routh"]
    verdict = ("Hurwitz" if routh["hurwitz"] else f"not Hurwitz ({routh['rhp_roots']} right half-plane roots)" if routh["complete"]
               else "not Hurwitz (a zero in the first column)")
    print(f"  I&I error polynomial (29), lam = {ii['lam']:g}, K1 = {ii['K1']:g}, K2 = {ii['K2']:g}:"
          f" {_format_polynomial(tuple(routh['polynomial']))}")
    print(f"  Routh first column: {', '.join(f'{x:.6g}' for x in routh['first_column'])} -> {verdict}")
    print()

    model = result["controller_model"]
    print(f"closed-loop poles [1/s] on the design model (plant {result['vehicle']}, mu = {mu:g};"
          f" controller model {', '.join(f'{f} x{v:g}' for f, v in model['model_errors'].items()) or 'exact'},"
          f" mu = {model['mu']:g}), default gains:")
    poles = result["poles"]
    rows = [("ii", poles["ii"], "linear, states (beta, r, e_dot, e, int e)"),
            ("pbc_pi", poles["pbc_pi"], "linearised at e = 0, ke = 1"),
            ("pbc_pi", poles["pbc_pi_ke_max"], f"ke frozen at its maximum {pbc['ke_max']:.4g}")]
    for label, pairs, note in rows:
        values = _complex(pairs)
        print(f"  {label:<7} {_stability_verdict(values):<9} {_format_poles(values)}   ({note})")
    smc = poles["smc"]
    print(f"  {'smc':<7} {'sliding':<9} surface {smc['surface'][0][0]:g}; zero dynamics"
          f" {_format_poles(_complex(smc['zero_dynamics']))}   (super-twisting is not linear: the dynamics on s = 0)")

    choice = result["pbc_pi_gain_choice"]
    print()
    print(f"PBC-PI with a {choice['actuator_lag']:g} s steering lag and a {choice['sensing_delay'] * 1000:g} ms sensing delay"
          " (ke = 1): gain margin of kP = kI (factor to the nearer end of its stable interval) and delay margin"
          " [s] (loop delay that destabilises it, sensing delay included):")
    names = list(choice["variants"])
    for name in names:
        variant = choice["variants"][name]
        gains = ", ".join(f"{key} {value:g}" for key, value in variant["gains"].items())
        print(f"  {name}: {gains}; steering noise lam kP sigma_e = {variant['steer_noise'] * 1000:.3g} mrad"
              f" (sigma_e = {choice['lateral_error_noise']:g} m)")
    print(f"{'Vx [m/s]':>10}" + "".join(f"  {name + ' GM':>18}  {name + ' DM':>18}" for name in names))
    for i, vx in enumerate(row["speed"] for row in choice["variants"][names[0]]["per_speed"]):
        cells = []
        for name in names:
            row = choice["variants"][name]["per_speed"][i]
            margin = ("n/a (kP != kI)" if row["gain_margin"] is None else "0 (unstable)" if row["gain_margin"] == 0
                      else f"{row['gain_margin']:.3g}")
            delay = row["delay_margin"]
            delay = "> 0.5" if delay is None else "unstable" if delay == 0 else f"{delay:.4f}"
            cells.append(f"  {margin:>18}  {delay:>18}")
        print(f"{vx:>10.4g}" + "".join(cells))
    for name in names:
        for row in choice["variants"][name]["per_speed"]:
            if len(row["stable_set"]) > 1:
                print(f"  {name} at {row['speed']:g} m/s: stable kP = kI in " + ", ".join(
                    f"[{low:.4g}, {high:.4g}]" if high is not None else f"[{low:.4g}, inf)" for low, high in row["stable_set"]))
