"""A reusable compiled adaptive integrator for ``y' = rhs(t, t_ref, y, args)``.

Two one-step pairs with error control, compiled with numba around any RHS that follows the
contract ``rhs(t, t_ref, y, args, dydt) -> None`` (``args`` a tuple of arrays passed
through; see :mod:`hydrodrive.integrate.control`):

* ``"rk45"`` — Dormand & Prince's explicit 5(4) pair, FSAL, PI step control and dense output
  of order 4 (:mod:`hydrodrive.integrate.dopri5`; Hairer, Nørsett & Wanner I, §II.4-II.6);
* ``"rosenbrock"`` — Shampine & Reichelt's L-stable Rosenbrock 2(3) pair
  (:mod:`hydrodrive.integrate.rosenbrock`), for stiff cases;
* ``"auto"`` — DOPRI5, switching a segment to the Rosenbrock pair when Hairer's stiffness
  test fires 15 times in a row at steps below :data:`~hydrodrive.integrate.loop.STIFF_H`.

Forcing discontinuities are never stepped over: the run is a list of restart segments
(:mod:`hydrodrive.integrate.loop`). The compiled loop is resumable, so :func:`integrate`
returns control to Python every ``budget`` attempted steps (for Ctrl-C, progress reports and
the wall-time limit) without changing a single step. :func:`integrate` takes the RHS as a
jitted function and compiles the loop around it once (:func:`~hydrodrive.integrate.bind.
bind`; kept in numba's on-disk cache).

Examples
--------
Exponential decay y' = -y on [0, 1] s, one segment:

>>> import numpy as np
>>> from numba import njit
>>> from hydrodrive.integrate import DONE, integrate
>>> @njit
... def decay(t, t_ref, y, args, dydt):
...     dydt[0] = -args[0][0] * y[0]
>>> run = integrate(decay, (np.array([1.0]),), np.array([1.0]), np.array([[0.0, 1.0, 0.5]]),
...                 rtol=1e-10, atol=np.array([1e-12]), grid=np.array([0.5, 1.0]))
>>> run.status == DONE, bool(abs(run.ys[-1, 0] - np.exp(-1.0)) < 1e-9)
(True, True)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hydrodrive.integrate.bind import bind
from hydrodrive.integrate.loop import (
    COUNTERS,
    DONE,
    FULL,
    LOOP,
    MAX_STEPS,
    METHOD_AUTO,
    METHOD_DOPRI5,
    METHOD_ROSENBROCK,
    NOT_FINITE,
    PAUSE,
    STEP_TOO_SMALL,
    STIFF_H,
    new_state,
)

#: status of :func:`integrate` when storing every step would exceed ``max_rows``
OUTPUT_LIMIT = 6
METHODS = {"auto": METHOD_AUTO, "rk45": METHOD_DOPRI5, "rosenbrock": METHOD_ROSENBROCK}
#: attempted steps per compiled call (per segment) before control returns to Python: about
#: 10 ms of the drive's steps, so Ctrl-C and max_wall_time act within that
BUDGET = 20_000

__all__ = [
    "BUDGET", "COUNTERS", "DONE", "FULL", "LOOP", "MAX_STEPS", "METHODS", "NOT_FINITE",
    "OUTPUT_LIMIT", "PAUSE", "STEP_TOO_SMALL", "Run", "bind", "integrate", "new_state",
]


@dataclass
class Run:
    """What :func:`integrate` returns.

    Attributes
    ----------
    status : int
        DONE, or the failure (MAX_STEPS, STEP_TOO_SMALL, NOT_FINITE, OUTPUT_LIMIT).
    ts, trefs : ndarray
        Stored times [s] and the t_ref of their segment [s]; row 0 is the initial state.
    ys : ndarray
        Stored states, shape (len(ts), n).
    y : ndarray
        The state at ``t`` (the end, or where the run failed).
    t : float
        Time reached [s].
    counters : numpy record
        steps, rejected, rhs, jac, stiff (see :data:`COUNTERS`).
    """

    status: int
    ts: np.ndarray
    trefs: np.ndarray
    ys: np.ndarray
    y: np.ndarray
    t: float
    counters: np.record


def integrate(rhs, args: tuple, y0: np.ndarray, seg: np.ndarray, *, rtol: float,
              atol: np.ndarray, weights: np.ndarray | None = None,
              grid: np.ndarray | None = None, method: str = "auto",
              max_steps: int = 2_000_000, budget: int = BUDGET,
              pause_times: np.ndarray | None = None,
              on_pause: Callable[[float], None] | None = None,
              max_rows: int | None = None, stiff_h: float = STIFF_H,
              first_step: float | None = None) -> Run:
    """Integrate ``y' = rhs(t, t_ref, y, args)`` over the restart segments ``seg``.

    Parameters
    ----------
    rhs : numba-jitted function
        ``rhs(t, t_ref, y, args, dydt) -> None``.
    args : tuple of ndarray
        Parameter arrays of ``rhs``, passed through.
    y0 : ndarray
        State at seg[0, 0] [state units].
    seg : ndarray, shape (m, 3)
        Restart segments (t_a, t_b, t_ref) [s]; each restarts the step size.
    rtol : float
        Relative tolerance [-].
    atol : ndarray
        Absolute tolerance per state [state units].
    weights : ndarray or None
        > 0 for the states under error control (None: all).
    grid : ndarray or None
        Sorted output times in (seg[0, 0], seg[-1, 1]] [s], interpolated by the method's
        own dense output; None stores every accepted step.
    method : {"auto", "rk45", "rosenbrock"}
    max_steps : int
        Limit on attempted steps (accepted + rejected).
    budget : int
        Attempted steps per compiled call before control returns to Python.
    pause_times : ndarray or None
        Increasing times [s] at which to pause too (between steps; nothing changes).
    on_pause : callable or None
        ``on_pause(t)`` at every pause; may raise to stop the run (Ctrl-C raises
        KeyboardInterrupt there).
    stiff_h : float
        "auto" switches to the Rosenbrock pair only at stability-limited steps below this
        [s]; ``inf`` switches at the first sustained stiffness.
    first_step : float or None
        First step to try [s] in the first segment; None estimates it (Hairer I, §II.4),
        as every restart does.
    max_rows : int or None
        Limit on the stored rows when storing every step: the run stops with
        OUTPUT_LIMIT rather than grow its buffer beyond it.

    Returns
    -------
    Run
    """
    kern = bind(rhs)
    y = np.array(y0, dtype=np.float64)
    n = y.shape[0]
    seg = np.ascontiguousarray(seg, dtype=np.float64).reshape(-1, 3)
    atol = np.ascontiguousarray(atol, dtype=np.float64)
    wts = np.ones(n) if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    store = grid is None
    grid = np.empty(0) if store else np.ascontiguousarray(grid, dtype=np.float64)
    cap = 64 if store else grid.shape[0] + 1
    ts, trefs, ys = np.empty(cap), np.empty(cap), np.empty((cap, n))
    ts[0], trefs[0], ys[0] = seg[0, 0], seg[0, 0], y
    st, cnt = new_state()
    st[0]["nstore"] = 1
    if first_step is not None:
        st[0]["h"] = float(first_step)
    f0 = np.empty(n)
    pauses = np.empty(0) if pause_times is None else np.asarray(pause_times, dtype=float)
    ip = 0
    while True:
        t_pause = pauses[ip] if ip < pauses.shape[0] else np.inf
        status = kern(args, y, f0, seg, grid, ts, trefs, ys, store, METHODS[method],
                      float(stiff_h), float(rtol), atol, wts, int(max_steps), t_pause,
                      int(budget), st, cnt)
        if status == FULL:
            m = ts.shape[0]
            if max_rows is not None and m >= max_rows:
                status = OUTPUT_LIMIT
                break
            m = min(m, max_rows - m) if max_rows is not None else m
            ts = np.concatenate([ts, np.empty(m)])
            trefs = np.concatenate([trefs, np.empty(m)])
            ys = np.concatenate([ys, np.empty((m, n))])
            continue
        if status != PAUSE:
            break
        t = float(st[0]["t"])
        while ip < pauses.shape[0] and pauses[ip] <= t:
            ip += 1
        if on_pause is not None:
            on_pause(t)
    k = int(st[0]["nstore"])
    return Run(status=int(status), ts=ts[:k], trefs=trefs[:k], ys=ys[:k], y=y,
               t=float(st[0]["t"]), counters=cnt[0])
