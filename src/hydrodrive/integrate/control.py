"""Error norm, starting step and step-size control shared by the integrator's pairs.

The RHS contract of the whole package is ``rhs(t, t_ref, y, args, dydt) -> None``: t [s],
``t_ref`` [s] (selects the piece of a piecewise forcing, see :mod:`hydrodrive.integrate.loop`),
y [state units], ``args`` a tuple of arrays passed through untouched, ``dydt`` [state units/s]
filled in place. Functions that call it name it ``RHS``, a global that
:func:`hydrodrive.integrate.bind.bind` sets in each compiled copy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: the RHS (placeholder; set per compiled copy by hydrodrive.integrate.bind)
RHS = None
#: floor of the previous error norm in the PI control (errold = max(err, 1e-4), as dopri5)
LOG_ERR_FLOOR = math.log(1e-4)
#: step-size factor bounds of one step [-] (Hairer, Nørsett & Wanner I, §II.4)
FAC_MIN, FAC_MAX = 0.2, 5.0


@njit(cache=True, error_model="numpy", _nrt=False)
def err_norm(err, y0, y1, rtol, atol, wts):
    """Weighted RMS norm [-] of the local error ``err`` over the states in use (wts > 0).

    Scale of state i: atol[i] + rtol·max(|y0[i]|, |y1[i]|) (Hairer I, §II.4, eq 4.10).
    """
    s = 0.0
    m = 0.0
    for i in range(err.shape[0]):
        if wts[i] > 0.0:
            sc = atol[i] + rtol * max(abs(y0[i]), abs(y1[i]))
            e = err[i] / sc
            s += e * e
            m += 1.0
    return math.sqrt(s / m)


def initial_step(args, t, y, f0, t_ref, rtol, atol, wts, span):
    """Hairer's starting step [s] (Solving ODEs I, §II.4): one extra RHS evaluation.

    ``f0`` is dy/dt at (t, y); ``span`` [s] is the length of the segment (an upper bound).
    May return a non-finite value when the RHS overflows; the caller checks.
    """
    n = y.shape[0]
    d0 = 0.0
    d1 = 0.0
    for i in range(n):
        if wts[i] > 0.0:
            sc = atol[i] + rtol * abs(y[i])
            d0 += (y[i] / sc) ** 2
            d1 += (f0[i] / sc) ** 2
    d0 = math.sqrt(d0)
    d1 = math.sqrt(d1)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, span)
    y1 = y + h0 * f0
    f1 = np.empty(n)
    RHS(t + h0, t_ref, y1, args, f1)
    d2 = 0.0
    for i in range(n):
        if wts[i] > 0.0:
            sc = atol[i] + rtol * abs(y[i])
            d2 += ((f1[i] - f0[i]) / sc) ** 2
    d2 = math.sqrt(d2) / h0
    dm = max(d1, d2)
    h1 = max(1e-6, h0 * 1e-3) if dm <= 1e-15 else (0.01 / dm) ** 0.2
    h = min(100.0 * h0, h1, span)
    # a span far below the time resolution (a breakpoint at t0 = 2e-313 s) makes h0 tiny,
    # so a jump of f across it (a zero-lapped spool leaving null) gives d2 = inf and h = 0:
    # take h0, the whole sliver, as one ordinary step instead
    return h if h > 0.0 else h0


@njit(cache=True, error_model="numpy", _nrt=False)
def accepted_factor(en, log_errold, order, rejected_last):
    """PI step-size factor [-] after an accepted step with error norm ``en`` [-].

    fac = 0.9·en^(-0.7/q)·errold^(0.4/q) (Hairer & Wanner II, §IV.2, eq 2.43c; q the order),
    through logs: one log and one exp per step instead of two pow calls. Returns
    (fac, log of the new errold).
    """
    if en > 0:
        log_en = math.log(en)
        fac = 0.9 * math.exp((-0.7 * log_en + 0.4 * log_errold) / order)
    else:
        log_en = LOG_ERR_FLOOR
        fac = FAC_MAX
    fac = min(FAC_MAX, max(FAC_MIN, fac))
    if rejected_last:
        fac = min(fac, 1.0)
    return fac, max(log_en, LOG_ERR_FLOOR)


@njit(cache=True, error_model="numpy", _nrt=False)
def rejected_factor(en, order, finite):
    """Step-size factor [-] after a rejected step: 0.9·en^(-1/q), at least 0.1; 0.1 when the
    trial state was not finite (Hairer I, §II.4)."""
    if not finite:
        return 0.1
    return max(0.1, 0.9 * en ** (-1.0 / order))
