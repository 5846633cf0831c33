"""Vehicle parameters: frozen, validated dataclasses and cited presets.

Symbols follow Tagne et al. (2015): ``m`` mass [kg], ``Iz`` yaw inertia [kg m^2], ``Lf``/``Lr``
distances from the centre of gravity to the front/rear axle [m], ``Cf``/``Cr`` **axle**
cornering stiffnesses [N/rad] (twice one tyre's value). Derived values (wheelbase, static axle
loads) are properties, never stored.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from evaluator import defaults
from evaluator.errors import ConfigError
from evaluator.validation import is_finite_number, require_positive

GRAVITY = 9.81
"""Gravitational acceleration [m/s^2]."""


@dataclass(frozen=True)
class MagicFormulaShape:
    """Shape of a Pacejka Magic Formula lateral force curve (Pacejka 2012, eq. 4.49).

    ``Fy = D sin(C atan(B a - E (B a - atan(B a))))``; the peak ``D`` and stiffness factor
    ``B`` follow from friction, load and axle stiffness (see :mod:`evaluator.vehicle.tyres`),
    so only the shape factor ``C`` [-] and the curvature factor ``E`` [-] are parameters.
    """

    C: float
    E: float

    def __post_init__(self) -> None:
        if not (is_finite_number(self.C) and 1.0 <= self.C < 2.0):
            raise ConfigError(f"MagicFormulaShape: C must be in [1, 2) for a lateral force curve, got {self.C!r}")
        if not (is_finite_number(self.E) and self.E <= 1.0):
            raise ConfigError(f"MagicFormulaShape: E must be a finite number <= 1, got {self.E!r}")


@dataclass(frozen=True)
class VehicleParams:
    """Parameters of one vehicle for the single-track models.

    Attributes
    ----------
    name, source : preset name and the public source of its values.
    m : mass [kg].   Iz : yaw moment of inertia [kg m^2].
    Lf, Lr : centre of gravity to front / rear axle [m].
    Cf, Cr : front / rear axle cornering stiffness [N/rad], at friction 1.
    h_cg : centre-of-gravity height [m] (longitudinal load transfer).
    tyre_front, tyre_rear : Magic Formula shapes of the axles.
    steer_max : road-wheel steering angle limit [rad].
    steer_rate_max : road-wheel steering rate limit [rad/s].
    length, width : body size [m] (SUMO vehicle type, front bumper offset).
    front_overhang : front axle to front bumper [m].
    """

    name: str
    source: str
    m: float
    Iz: float
    Lf: float
    Lr: float
    Cf: float
    Cr: float
    h_cg: float
    tyre_front: MagicFormulaShape
    tyre_rear: MagicFormulaShape
    steer_max: float
    steer_rate_max: float
    length: float
    width: float
    front_overhang: float

    def __post_init__(self) -> None:
        require_positive(
            f"vehicle {self.name!r}",
            m=self.m, Iz=self.Iz, Lf=self.Lf, Lr=self.Lr, Cf=self.Cf, Cr=self.Cr, h_cg=self.h_cg,
            steer_max=self.steer_max, steer_rate_max=self.steer_rate_max,
            length=self.length, width=self.width, front_overhang=self.front_overhang,
        )
        if self.steer_max >= math.pi / 2:
            raise ConfigError(f"vehicle {self.name!r}: steer_max must be below pi/2 rad, got {self.steer_max!r}")
        if self.front_overhang + self.Lf > self.length:
            raise ConfigError(f"vehicle {self.name!r}: Lf + front_overhang exceeds the body length {self.length}")

    @property
    def wheelbase(self) -> float:
        """Lf + Lr [m]."""
        return self.Lf + self.Lr

    @property
    def cg_to_front_bumper(self) -> float:
        """Distance from the centre of gravity to the front bumper centre [m]."""
        return self.Lf + self.front_overhang

    @property
    def understeer_gradient(self) -> float:
        """K_us = m (Lr Cr - Lf Cf) / (Cf Cr L) [rad s^2/m], so delta* = (L + K_us Vx^2) rho, Tagne (7)."""
        return self.m * (self.Lr * self.Cr - self.Lf * self.Cf) / (self.Cf * self.Cr * self.wheelbase)


MODEL_ERROR_FIELDS = ("Cf", "Cr", "m", "Iz")
"""Parameters that a campaign may perturb in a controller's model (Tagne Section VI)."""


def with_model_error(params: VehicleParams, multipliers: dict[str, float]) -> VehicleParams:
    """Return ``params`` with fields multiplied, e.g. ``{"Cf": 0.6}`` for "Cf -40 %"."""
    for field, factor in multipliers.items():
        if field not in MODEL_ERROR_FIELDS:
            raise ConfigError(f"parameter error: unknown field {field!r}; allowed: {', '.join(MODEL_ERROR_FIELDS)}")
        require_positive("parameter error", **{field: factor})
    changes = {field: getattr(params, field) * factor for field, factor in multipliers.items()}
    return dataclasses.replace(params, **changes)


ADAMS_HANDBOOK_TYRE = MagicFormulaShape(C=1.3507, E=-0.0074722)
"""Lateral shape p_cy1 and curvature p_ey1 of CommonRoad's parameter set 2 ("tire parameters
from ADAMS handbook")."""

_SLUG = 14.593903  # kg per lb s^2/ft
_FOOT = 0.3048  # m per ft
_SLUG_FT2 = 1.3558179  # kg m^2 per lb ft s^2


def _commonroad_bmw_320i() -> VehicleParams:
    # CommonRoad vehicle models, parameter set "vehicle 2" (BMW 320i), Althoff et al.,
    # "CommonRoad: Vehicle Models", TU Munich, 2020, parameters_vehicle2 (values in US units
    # from the DOT vehicle dynamics data). Axle cornering stiffness as in CommonRoad's
    # single-track model: C_S = -p_ky1 / p_dy1 [1/rad] times the static axle load.
    m = 74.91452 * _SLUG
    Lf, Lr = 3.793293 * _FOOT, 4.667707 * _FOOT
    C_S = 21.92 / 1.0489
    L = Lf + Lr
    return VehicleParams(
        name="commonroad_bmw320i",
        source="CommonRoad vehicle models, parameter set 2 (BMW 320i), Althoff et al., TU Munich 2020",
        m=m,
        Iz=1321.416 * _SLUG_FT2,
        Lf=Lf,
        Lr=Lr,
        Cf=C_S * m * GRAVITY * Lr / L,
        Cr=C_S * m * GRAVITY * Lf / L,
        h_cg=1.886053 * _FOOT,
        tyre_front=ADAMS_HANDBOOK_TYRE,
        tyre_rear=ADAMS_HANDBOOK_TYRE,
        steer_max=1.066,
        steer_rate_max=0.4,
        length=4.508,
        width=1.610,
        front_overhang=(4.508 - L) / 2,  # body centred on the wheelbase (not in the source)
    )


def _rajamani_sedan() -> VehicleParams:
    # Rajamani, "Vehicle Dynamics and Control", 2nd ed., Springer 2012, lateral control
    # simulation parameters of a passenger sedan: m = 1573 kg, Iz = 2873 kg m^2, lf = 1.1 m,
    # lr = 1.58 m, C_alpha_f = C_alpha_r = 80000 N/rad per tyre (so 160000 N/rad per axle).
    # Not in the source and stated here as assumptions: CoG height 0.55 m; the Magic Formula
    # shape of the CommonRoad/ADAMS handbook tyre (p_cy1 = 1.3507, p_ey1 = -0.0074722, see the
    # BMW 320i preset); steering limits 0.6 rad and 0.8 rad/s at the road wheel; a 4.8 x 1.8 m body.
    return VehicleParams(
        name="rajamani_sedan",
        source="Rajamani, Vehicle Dynamics and Control, 2nd ed., Springer 2012 (lateral control example)",
        m=1573.0,
        Iz=2873.0,
        Lf=1.1,
        Lr=1.58,
        Cf=2 * 80000.0,
        Cr=2 * 80000.0,
        h_cg=0.55,
        tyre_front=ADAMS_HANDBOOK_TYRE,
        tyre_rear=ADAMS_HANDBOOK_TYRE,
        steer_max=0.6,
        steer_rate_max=0.8,
        length=4.8,
        width=1.8,
        front_overhang=0.95,
    )


PRESETS: dict[str, VehicleParams] = {p.name: p for p in (_rajamani_sedan(), _commonroad_bmw_320i())}
DEFAULT_VEHICLE = defaults.VEHICLE
"""The preset used when none is named (its home is :data:`evaluator.defaults.VEHICLE`)."""


def vehicle_preset(name: str) -> VehicleParams:
    """The preset called ``name``; a ConfigError lists the allowed names otherwise."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ConfigError(f"unknown vehicle preset {name!r}; allowed: {', '.join(sorted(PRESETS))}") from None
