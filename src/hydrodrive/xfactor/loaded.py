"""The X factor under load: the balance of eq 25 with the load pressure PLE kept.

Eq 25 is the zero-load balance: it is Q1 = γ·Q2 (paper eqs 6-7, the flows a steadily moving
piston needs, Q1 = A1·v and Q2 = A2·v) with the chamber pressures of eqs 21-22 at PLE = 0.
Kept at PLE ≠ 0, with P1/Ps = (X + γ²c)/k and P2/Ps = (γX − c)/k (eqs 21-22; k = 1 + γ³,
c = ½(1+γ)·PLE/Ps, pressures above tank), the same balance reads, in Y = X + γ²c::

    r·√(k − Y) − √Y = γ·[ r·√(γY − k·c) − √(k·(1 + c) − γY) ]          (r = Av1/Av2)

(docs/xfactor.md, "The X factor under load"). c = 0 is eq 25. Its ends are those of eq 25:
Av2 = 0 gives X = 1 and Av1 = 0 gives X = γ² for every load, so the loaded X differs from
eq 25's only inside the underlap. Squaring it three times gives a quartic in Y, as for eq 25,
but that quartic does not split into two quadratics when c ≠ 0 (checked with sympy in
tests/test_xfactor_loaded.py): there is no closed form like the exact unloaded one, only
Ferrari's formula with a root choice. It is solved here instead: with signed square roots
(the fundamental model's orifice law, a flow reverses when its pressure drop does) the left
minus the right side is strictly decreasing in Y on the whole real line, so the root is
unique; a safeguarded Newton iteration inside a bracket finds it to ~4 ulp.

With this X the generalised model's steady state is the fundamental model's: both satisfy
Q1 = A1·v, Q2 = A2·v and P1·A1 − P2·A2 = PLE·AE (eqs 6-7, 16, 21-22).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from hydrodrive.errors import ParameterError

#: Iteration cap of the solve (it converges in 4-8 iterations).
MAXITER = 100


@numba.njit(cache=True, error_model="numpy", inline="always")
def _ss(x: float) -> float:
    """Signed square root sign(x)·√|x| (the orifice law's, docs/models.md)."""
    return math.sqrt(x) if x >= 0.0 else -math.sqrt(-x)


@numba.njit(cache=True, error_model="numpy")
def loaded_residual(y: float, w1: float, w2: float, gamma: float, c: float):
    """Left minus right side of the loaded balance at Y = X + γ²c, and its d/dY.

    (w1, w2) = (Av1, Av2)/max(Av1, Av2) [-]; gamma [-]; c = ½(1+γ)·PLE/Ps [-].
    Returns (f, df/dY); f is strictly decreasing in Y.
    """
    k = 1.0 + gamma * gamma * gamma
    a = k - y
    b = y
    cc = gamma * y - k * c
    d = k * (1.0 + c) - gamma * y
    f = w1 * _ss(a) - w2 * _ss(b) - gamma * (w1 * _ss(cc) - w2 * _ss(d))
    tiny = 1e-300
    df = -0.5 * (w1 / math.sqrt(max(abs(a), tiny)) + w2 / math.sqrt(max(abs(b), tiny))
                 + gamma * gamma * (w1 / math.sqrt(max(abs(cc), tiny))
                                    + w2 / math.sqrt(max(abs(d), tiny))))
    return f, df


@numba.njit(cache=True, error_model="numpy")
def x_loaded_kernel(av1: float, av2: float, gamma: float, c: float) -> float:
    """X [-] of the loaded balance (module docstring) for openings av1, av2 [m^2] (only
    their ratio matters), area ratio gamma [-] and normalised load c = ½(1+γ)·PLE/Ps [-].

    Ends: av2 = 0 gives 1, av1 = 0 gives γ² (for every c); av1 = av2 = 0 is taken as the
    limit of equal openings (as :func:`hydrodrive.xfactor.kernels.x_exact`).
    """
    if av1 == 0.0 and av2 == 0.0:
        av1 = 1.0
        av2 = 1.0
    if av2 == 0.0:
        return 1.0
    if av1 == 0.0:
        return gamma * gamma
    hi_open = max(av1, av2)
    w1 = av1 / hi_open
    w2 = av2 / hi_open
    k = 1.0 + gamma * gamma * gamma
    g2c = gamma * gamma * c
    # the physical range (every radicand >= 0) as the first bracket, widened until it holds
    # the sign change (a load beyond what the valve can hold reverses a flow)
    lo = max(0.0, k * c / gamma)
    hi = min(k, k * (1.0 + c) / gamma)
    if hi <= lo:
        lo, hi = min(lo, hi), max(lo, hi) + 1.0
    f_lo, _ = loaded_residual(lo, w1, w2, gamma, c)
    f_hi, _ = loaded_residual(hi, w1, w2, gamma, c)
    for _ in range(200):
        if f_lo >= 0.0:
            break
        lo -= 2.0 * (hi - lo)
        f_lo, _ = loaded_residual(lo, w1, w2, gamma, c)
    for _ in range(200):
        if f_hi <= 0.0:
            break
        hi += 2.0 * (hi - lo)
        f_hi, _ = loaded_residual(hi, w1, w2, gamma, c)
    if f_lo == 0.0:
        return lo - g2c
    if f_hi == 0.0:
        return hi - g2c
    y = 0.5 * (lo + hi)
    for _ in range(MAXITER):
        f, df = loaded_residual(y, w1, w2, gamma, c)
        if f == 0.0:
            break
        if f > 0.0:
            lo = y
        else:
            hi = y
        step = f / df
        yn = y - step
        if not (lo < yn < hi) or not math.isfinite(yn):
            yn = 0.5 * (lo + hi)  # Newton left the bracket: bisect
        if abs(yn - y) <= 4.0 * 2.220446049250313e-16 * max(abs(y), 1.0):
            y = yn
            break
        y = yn
    return y - g2c


@numba.vectorize(cache=True)
def _x_loaded_ufunc(av1, av2, gamma, c):  # pragma: no cover - compiled
    return x_loaded_kernel(av1, av2, gamma, c)


def x_factor_loaded(av1: Any, av2: Any, gamma: Any, ple: Any, ps: Any, pt: Any = 0.0) -> Any:
    """The X factor of the generalised model under load [-] (vectorised).

    Parameters
    ----------
    av1, av2 : float or array_like
        Port openings Av1 (P→A, B→T) and Av2 (A→T, P→B) [m^2], >= 0 (only the ratio
        matters).
    gamma : float or array_like
        Area ratio A1/A2 [-], > 0.
    ple : float or array_like
        Effective load pressure PLE = (P1·A1 − P2·A2)/AE [Pa] (eq 16).
    ps, pt : float or array_like
        Supply and tank pressure [Pa], ps > pt.

    Returns
    -------
    float or numpy.ndarray
        X [-]: with eqs 21-22 at this PLE it gives chamber pressures whose flows (eqs 6-7)
        satisfy Q1 = γ·Q2. ``ple = 0`` gives eq 25's X.

    Raises
    ------
    ParameterError
        For negative or non-finite openings, gamma <= 0, non-finite ple, or ps <= pt.

    Examples
    --------
    At zero load it is eq 25's X (Table 1, xs = 0: 2.637188916):

    >>> round(x_factor_loaded(4.5e-6, 4.5e-6, 11.43 / 5.8, 0.0, 70e5), 9)
    2.637188915
    >>> round(x_factor_loaded(4.5e-6, 4.5e-6, 11.43 / 5.8, 13e5, 70e5), 6)  # PLE = 13 bar
    2.524271
    """
    from hydrodrive.xfactor.core import check_gamma, check_opening

    a1 = check_opening("av1", av1)
    a2 = check_opening("av2", av2)
    g = check_gamma(gamma)
    p = np.asarray(ple, dtype=np.float64)
    if not np.all(np.isfinite(p)):
        raise ParameterError("ple", float(p[~np.isfinite(p)].flat[0]), "must be finite", "Pa")
    dp = np.asarray(ps, dtype=np.float64) - np.asarray(pt, dtype=np.float64)
    if not np.all(np.isfinite(dp) & (dp > 0.0)):
        raise ParameterError("ps", ps, "must be finite and > pt", "Pa")
    c = 0.5 * (1.0 + g) * p / dp
    out = _x_loaded_ufunc(a1, a2, g, c)
    if np.ndim(out) == 0:
        return float(out)
    return out
