"""Compiled evaluation of packed commands: the two numba kernels and the packing layout.

Packed layout
-------------
``terms``: float64 array, shape (n_terms, 8), one row per term of a (flattened) sum::

    column 0    kind code (``KIND_*`` below)
    column 1    gain (scale factor from ``*`` / ``-``; 1.0 for an unscaled term)
    columns 2-7 p1 .. p6, the term's parameters (unused ones are 0.0)

    kind            p1          p2          p3       p4      value (before gain)
    KIND_CONSTANT   level       -           -        -       level
    KIND_STEP       level       t0 [s]      -        -       level if t >= t0 else 0
    KIND_SQUARE     amplitude   freq [Hz]   offset   -       offset +/- amplitude
    KIND_SAWTOOTH   amplitude   freq [Hz]   offset   -       offset + amplitude (2 frac(f t) - 1)
    KIND_TRIANGLE   amplitude   freq [Hz]   offset   -       offset + triangle (-amplitude at 0)
    KIND_SINE       amplitude   freq [Hz]   offset   phase   offset + amplitude sin(2 pi f t + p4)
    KIND_RAMP       slope       t0 [s]      -        -       slope (t - t0) if t >= t0 else 0
    KIND_TABLE      start row   row count   -        -       piecewise linear over ``table`` rows

``table``: float64 array, shape (m, 2), columns (time [s], value), the knots of every table
term concatenated; a table term reads rows ``start .. start + count - 1``.

``ctrl``: float64 array, shape (5,): ``[mode, kp, ki, u_min, u_max]`` with mode
``MODE_OPEN_LOOP`` (0), ``MODE_POSITION`` (1) or ``MODE_VELOCITY`` (2).

Left and right limits
---------------------
Every piecewise term picks its *piece* (which half period, which period, whether the step
has happened, which table segment) from ``t_ref`` and evaluates that piece's formula at
``t``. The integrator passes the midpoint of the current restart segment as ``t_ref``, so at
the segment's end it sees the value from before the jump and at its start the value after
it (SPEC section 8, pitfall 1). With ``t_ref = t`` this is the ordinary right-continuous
signal.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hydrodrive.commands._codes import (  # noqa: E402  (compile-time constants)
    CTRL_SIZE,
    KIND_CONSTANT,
    KIND_RAMP,
    KIND_SAWTOOTH,
    KIND_SINE,
    KIND_SQUARE,
    KIND_STEP,
    KIND_TABLE,
    KIND_TRIANGLE,
    MODE_OPEN_LOOP,
    MODE_POSITION,
    MODE_VELOCITY,
    N_COLUMNS,
)

__all__ = [
    "CTRL_SIZE", "KIND_CONSTANT", "KIND_RAMP", "KIND_SAWTOOTH", "KIND_SINE", "KIND_SQUARE",
    "KIND_STEP", "KIND_TABLE", "KIND_TRIANGLE", "MODE_OPEN_LOOP", "MODE_POSITION",
    "MODE_VELOCITY", "N_COLUMNS", "controller_output", "signal_value",
]


@numba.njit(cache=True, inline="always")
def signal_value(t: float, t_ref: float, terms: np.ndarray, table: np.ndarray) -> float:
    """Value of a packed signal at time ``t`` [s], pieces chosen from ``t_ref`` [s].

    Parameters
    ----------
    t : float
        Time at which each piece's formula is evaluated [s].
    t_ref : float
        Time that selects the piece of every piecewise term [s]; the midpoint of the current
        restart segment inside the integrator, or ``t`` for the right-continuous signal.
    terms : numpy.ndarray
        float64, shape (n_terms, 8): kind, gain, p1 .. p6 (see the module docstring).
    table : numpy.ndarray
        float64, shape (m, 2): concatenated table knots (time [s], value).

    Returns
    -------
    float
        Sum of the terms (the signal's unit: [V] for a voltage, [m] or [m/s] for a reference).
    """
    total = 0.0
    for i in range(terms.shape[0]):
        kind = int(terms[i, 0])
        gain = terms[i, 1]
        p1 = terms[i, 2]
        p2 = terms[i, 3]
        p3 = terms[i, 4]
        if kind == KIND_CONSTANT:
            v = p1
        elif kind == KIND_STEP:
            v = p1 if t_ref >= p2 else 0.0
        elif kind == KIND_SQUARE:
            k = math.floor(2.0 * p2 * t_ref)
            v = p3 + (p1 if k % 2 == 0 else -p1)
        elif kind == KIND_SAWTOOTH:
            n = math.floor(p2 * t_ref)
            v = p3 + p1 * (2.0 * (p2 * t - n) - 1.0)
        elif kind == KIND_TRIANGLE:
            k = math.floor(2.0 * p2 * t_ref)
            s = 2.0 * p2 * t - k
            if k % 2 == 0:
                v = p3 + p1 * (2.0 * s - 1.0)
            else:
                v = p3 + p1 * (1.0 - 2.0 * s)
        elif kind == KIND_SINE:
            v = p3 + p1 * math.sin(2.0 * math.pi * p2 * t + terms[i, 5])
        elif kind == KIND_RAMP:
            v = p1 * (t - p2) if t_ref >= p2 else 0.0
        elif kind == KIND_TABLE:
            # piecewise linear over rows start .. last; holds the end values outside
            start = int(p1)
            last = start + int(p2) - 1
            if t_ref < table[start, 0]:
                v = table[start, 1]
            elif t_ref >= table[last, 0]:
                v = table[last, 1]
            else:
                # binary search: table[lo, 0] <= t_ref < table[lo + 1, 0]
                lo = start
                hi = last
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    if table[mid, 0] <= t_ref:
                        lo = mid
                    else:
                        hi = mid
                t0 = table[lo, 0]
                v0 = table[lo, 1]
                v = v0 + (table[hi, 1] - v0) * (t - t0) / (table[hi, 0] - t0)
        else:
            raise ValueError("unknown command term kind")
        total += gain * v
    return total


@numba.njit(cache=True, inline="always")
def controller_output(
    ctrl: np.ndarray, reference: float, measured: float, integral: float
) -> tuple[float, float]:
    """Valve voltage of the command and the rate of the controller's integral state.

    Parameters
    ----------
    ctrl : numpy.ndarray
        float64, shape (5,): mode, kp, ki, u_min [V], u_max [V].
    reference : float
        Mode 0: the open-loop voltage [V]. Mode 1: reference position [m]. Mode 2:
        reference velocity [m/s].
    measured : float
        Measured piston position [m] (mode 1) or velocity [m/s] (mode 2); unused in mode 0.
    integral : float
        Integral of the error, the controller state [m·s] or [m].

    Returns
    -------
    u : float
        Valve input voltage [V], ``sat(kp·e + ki·integral)`` with ``e = reference - measured``.
    dintegral : float
        Time derivative of ``integral``: ``e``, or 0.0 while the output is saturated and ``e``
        pushes it further into saturation (conditional-integration anti-windup); 0.0 in mode 0.
    """
    mode = int(ctrl[0])
    if mode == MODE_OPEN_LOOP:
        return reference, 0.0
    e = reference - measured
    v = ctrl[1] * e + ctrl[2] * integral
    u_min = ctrl[3]
    u_max = ctrl[4]
    if v > u_max:
        return u_max, (0.0 if e > 0.0 else e)
    if v < u_min:
        return u_min, (0.0 if e < 0.0 else e)
    return v, e
