"""The built-in control laws by number, for the compiled inner loop (:mod:`evaluator.segment`).

A built-in controller class carries ``law_code`` (its module's ``LAW_CODE``), ``law_gains``,
``law_model`` and ``law_state`` (float vectors); its ``step`` calls the module's law and
:func:`control_law` calls the same function, so each law is written once.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from controllers import ii, lqr, pbc_pi, smc, stanley


@njit(cache=True)
def control_law(code: int, g: np.ndarray, q: np.ndarray, state: np.ndarray, vx: float, r: float, beta: float,
                e: float, e_dot: float, psi_e: float, rho: float, dt: float, diag: np.ndarray) -> float:
    """The steer command [rad] of law ``code`` from the measurement (vx [m/s], r [rad/s], beta
    [rad], e [m], e_dot [m/s], psi_e [rad]) and the curvature rho [1/m]; nan for an unknown code."""
    if code == smc.LAW_CODE:
        return smc.smc_law(g, q, state, vx, r, beta, e, e_dot, rho, dt, diag)
    if code == ii.LAW_CODE:
        return ii.ii_law(g, q, state, vx, r, beta, e, e_dot, rho, dt, diag)
    if code == pbc_pi.LAW_CODE:
        return pbc_pi.pbc_pi_law(g, q, state, vx, e, e_dot, rho, dt, diag)
    if code == stanley.LAW_CODE:
        return stanley.stanley_law(g, q, vx, r, e, psi_e, rho, diag)
    if code == lqr.LAW_CODE:
        return lqr.packed_lqr_law(g, q, vx, r, e, e_dot, psi_e, rho, diag)
    return np.nan


def compiled_law(controller) -> int | None:
    """The law code of ``controller`` when the compiled loop can run it (a built-in class
    without preview), else None (it is called from Python once per control step)."""
    code = getattr(controller, "law_code", None)
    if code is None or getattr(controller, "preview_distances", None) is not None:
        return None
    return code if type(controller).__module__ in _BUILTIN_MODULES else None


_BUILTIN_MODULES = {module.__name__ for module in (ii, lqr, pbc_pi, smc, stanley)}
