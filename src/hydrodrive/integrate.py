"""Compiled adaptive integrators for the linked drive (no Python call per step).

Two one-step methods with error control, both compiled with numba around the one RHS of
:mod:`hydrodrive.models.rhs`:

* ``METHOD_DOPRI5`` — Dormand & Prince's explicit 5(4) pair (Hairer, Nørsett & Wanner,
  *Solving ODEs I*, §II.5, Table 5.2), FSAL, PI step-size control (Hairer & Wanner II §IV.2)
  and Hairer's stiffness detection (*Solving ODEs I*, §IV.2 of dopri5: h·λ estimated from
  the last two stages).
* ``METHOD_ROSENBROCK`` — Shampine & Reichelt's L-stable Rosenbrock 2(3) pair (the method
  of MATLAB's ode23s; *SIAM J. Sci. Comput.* 18, 1997, §3.1), with a finite-difference
  Jacobian and ∂f/∂t — for stiff cases (tiny dead volumes, stiff end stops, cavitation).
* ``METHOD_AUTO`` — DOPRI5, switching to the Rosenbrock pair for the rest of a segment when
  the stiffness test fires 15 times (the test of dopri5).

Command discontinuities are never stepped over: :func:`integrate_segment` integrates one
segment between two breakpoints and ends exactly on it, and the command is evaluated with
``t_ref`` = the segment's midpoint, so the last stage sees the value from before the jump
(SPEC §8 pitfall 1). Output between steps is cubic Hermite interpolation from the states
and derivatives at the two ends of the step (third order, both methods).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hydrodrive.models.rhs import rhs

METHOD_AUTO, METHOD_DOPRI5, METHOD_ROSENBROCK = 0, 1, 2
METHODS = {"auto": METHOD_AUTO, "rk45": METHOD_DOPRI5, "rosenbrock": METHOD_ROSENBROCK}

# status codes returned in stats[ST_STATUS]
OK, MAX_STEPS, STEP_TOO_SMALL, NOT_FINITE = 0, 1, 2, 3
LOG_ERR_FLOOR = math.log(1e-4)  # floor of the previous error norm in the PI step control
# stats layout
ST_STEPS, ST_RHS, ST_REJECT, ST_JAC, ST_STATUS, ST_STIFF = range(6)
N_STATS = 6

# Dormand-Prince 5(4) coefficients (Hairer, Nørsett & Wanner I, Table II.5.2)
C2, C3, C4, C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = (
    9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
)
A71, A73, A74, A75, A76 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
E1, E3, E4, E5, E6, E7 = (
    71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0
)
# auto: switch to the Rosenbrock pair only when DOPRI5 is held at its stability limit at
# steps below this [s] (a stiff mode faster than ~1.6e5 1/s); above it DOPRI5 is cheaper.
STIFF_H = 2e-5
# Shampine-Reichelt Rosenbrock 2(3)
RD = 1.0 / (2.0 + math.sqrt(2.0))
RE32 = 6.0 + math.sqrt(2.0)


@njit(cache=True, error_model="numpy", _nrt=False)
def _err_norm(err, y0, y1, rtol, atol, wts):
    """Weighted RMS norm of the local error over the states in use (wts > 0)."""
    s = 0.0
    m = 0.0
    for i in range(err.shape[0]):
        if wts[i] > 0.0:
            sc = atol[i] + rtol * max(abs(y0[i]), abs(y1[i]))
            e = err[i] / sc
            s += e * e
            m += 1.0
    return math.sqrt(s / m)


@njit(cache=True, error_model="numpy", _nrt=False)
def _hermite(t0, h, y0, f0, y1, f1, t, out):
    """Cubic Hermite interpolant of one step at time t (t0 <= t <= t0 + h)."""
    th = (t - t0) / h
    h00 = (1.0 + 2.0 * th) * (1.0 - th) ** 2
    h10 = th * (1.0 - th) ** 2
    h01 = th * th * (3.0 - 2.0 * th)
    h11 = th * th * (th - 1.0)
    for i in range(y0.shape[0]):
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i]


@njit(cache=True, error_model="numpy")
def _grow(ts, ys, n):
    if n < ts.shape[0]:
        return ts, ys
    ts2 = np.empty(2 * ts.shape[0])
    ys2 = np.empty((2 * ts.shape[0], ys.shape[1]))
    ts2[:n] = ts[:n]
    ys2[:n] = ys[:n]
    return ts2, ys2


@njit(cache=True, error_model="numpy")
def _initial_step(
    t, y, f0, t_ref, P, IP, terms, table, fterms, ftable, ctrl, rtol, atol, wts, span
):
    """Hairer's starting step (Solving ODEs I, §II.4): one extra RHS evaluation."""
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
    rhs(t + h0, t_ref, y1, P, IP, terms, table, fterms, ftable, ctrl, f1)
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


@njit(cache=True, error_model="numpy")
def integrate_segment(
    y, t_a, t_b, t_ref, h, method, P, IP, terms, table, fterms, ftable, ctrl,
    rtol, atol, wts, t_out, store_steps, max_steps, stats,
):
    """Integrate the drive from t_a to t_b [s], ending exactly on t_b.

    Parameters
    ----------
    y : ndarray
        State at t_a (modified in place to the state at t_b).
    t_a, t_b, t_ref : float
        Segment start, end and the command's piece-selecting time [s].
    h : float
        First step to try [s]; <= 0 estimates it (do so after a discontinuity).
    method : int
        METHOD_AUTO, METHOD_DOPRI5 or METHOD_ROSENBROCK.
    P, IP, terms, table, fterms, ftable, ctrl : ndarray
        The linked system (see :mod:`hydrodrive.models.layout`, :mod:`hydrodrive.commands`).
    rtol : float
        Relative tolerance [-].
    atol, wts : ndarray
        Absolute tolerance per state [state units]; weight > 0 marks the states in use.
    t_out : ndarray
        Sorted output times inside (t_a, t_b] to interpolate at (ignored if store_steps).
    store_steps : bool
        Store the state after every accepted step instead of at t_out.
    max_steps : int
        Limit on the accepted steps of this call.
    stats : ndarray, int64
        Counters, updated in place (layout ST_*); stats[ST_STATUS] = 0 on success.

    Returns
    -------
    (h_next, ts, ys, n): next step to try, the stored times and states, how many.
    """
    n = y.shape[0]
    cap = 64 if store_steps else max(t_out.shape[0], 1)
    ts = np.empty(cap)
    ys = np.empty((cap, n))
    nstore = 0
    jout = 0
    f0 = np.empty(n)
    rhs(t_a, t_ref, y, P, IP, terms, table, fterms, ftable, ctrl, f0)
    stats[ST_RHS] += 1
    span = t_b - t_a
    if h <= 0.0:
        h = _initial_step(t_a, y, f0, t_ref, P, IP, terms, table, fterms, ftable, ctrl,
                          rtol, atol, wts, span)
        stats[ST_RHS] += 1
    stiff_method = method == METHOD_ROSENBROCK
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    k7 = np.empty(n)
    yt = np.empty(n)
    y1 = np.empty(n)
    err = np.empty(n)
    jac = np.zeros((n, n))
    fdt = np.empty(n)
    eye = np.eye(n)
    yint = np.empty(n)
    t = t_a
    log_errold = LOG_ERR_FLOOR
    nsteps = 0
    iasti = 0
    nonsti = 0
    rejected_last = False
    hprop = h
    while t < t_b:
        if nsteps >= max_steps:
            stats[ST_STATUS] = MAX_STEPS
            break
        last = False
        hprop = h
        if t + 1.01 * h >= t_b:
            h = t_b - t
            last = True
        if h < 1e-14 * max(abs(t), 1.0) and not last:
            # (a last step this short is the sliver left before a breakpoint closer than the
            # time resolution, e.g. a step at t0 = 1e-50 s: taken as an ordinary step, whose
            # error is O(h^2), not reported as a step-size failure)
            stats[ST_STATUS] = STEP_TOO_SMALL
            break
        if not stiff_method:
            # ---- Dormand-Prince 5(4) ----
            for i in range(n):
                yt[i] = y[i] + h * A21 * f0[i]
            rhs(t + C2 * h, t_ref, yt, P, IP, terms, table, fterms, ftable, ctrl, k2)
            for i in range(n):
                yt[i] = y[i] + h * (A31 * f0[i] + A32 * k2[i])
            rhs(t + C3 * h, t_ref, yt, P, IP, terms, table, fterms, ftable, ctrl, k3)
            for i in range(n):
                yt[i] = y[i] + h * (A41 * f0[i] + A42 * k2[i] + A43 * k3[i])
            rhs(t + C4 * h, t_ref, yt, P, IP, terms, table, fterms, ftable, ctrl, k4)
            for i in range(n):
                yt[i] = y[i] + h * (A51 * f0[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
            rhs(t + C5 * h, t_ref, yt, P, IP, terms, table, fterms, ftable, ctrl, k5)
            for i in range(n):
                yt[i] = y[i] + h * (A61 * f0[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i]
                                    + A65 * k5[i])
            tn = t_b if last else t + h
            rhs(tn, t_ref, yt, P, IP, terms, table, fterms, ftable, ctrl, k6)
            for i in range(n):
                y1[i] = y[i] + h * (A71 * f0[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i]
                                    + A76 * k6[i])
            rhs(tn, t_ref, y1, P, IP, terms, table, fterms, ftable, ctrl, k7)
            stats[ST_RHS] += 6
            for i in range(n):
                err[i] = h * (E1 * f0[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i]
                              + E7 * k7[i])
            order = 5.0
        else:
            # ---- Rosenbrock 2(3), Shampine & Reichelt ----
            tn = t_b if last else t + h
            for j in range(n):
                if wts[j] > 0.0:
                    dj = 1.4901161193847656e-08 * max(abs(y[j]), atol[j] / rtol * 1e-3, 1e-12)
                    for i in range(n):
                        yt[i] = y[i]
                    yt[j] += dj
                    rhs(t, t_ref, yt, P, IP, terms, table, fterms, ftable, ctrl, k2)
                    for i in range(n):
                        jac[i, j] = (k2[i] - f0[i]) / dj
                else:
                    for i in range(n):
                        jac[i, j] = 0.0
            dt = 1.4901161193847656e-08 * max(abs(t), h, 1e-300)  # > 0 for a sliver at t = 0
            rhs(t + dt, t_ref, y, P, IP, terms, table, fterms, ftable, ctrl, k2)
            for i in range(n):
                fdt[i] = (k2[i] - f0[i]) / dt
            stats[ST_RHS] += n + 1
            stats[ST_JAC] += 1
            W = eye - (h * RD) * jac
            k1v = np.linalg.solve(W, f0 + (h * RD) * fdt)
            for i in range(n):
                yt[i] = y[i] + 0.5 * h * k1v[i]
            rhs(t + 0.5 * h, t_ref, yt, P, IP, terms, table, fterms, ftable, ctrl, k3)
            k2v = np.linalg.solve(W, k3 - k1v) + k1v
            for i in range(n):
                y1[i] = y[i] + h * k2v[i]
            rhs(tn, t_ref, y1, P, IP, terms, table, fterms, ftable, ctrl, k7)
            k3v = np.linalg.solve(W, k7 - RE32 * (k2v - k3) - 2.0 * (k1v - f0) + (h * RD) * fdt)
            stats[ST_RHS] += 2
            for i in range(n):
                err[i] = h / 6.0 * (k1v[i] - 2.0 * k2v[i] + k3v[i])
            order = 3.0
        finite = True
        for i in range(n):
            if not math.isfinite(y1[i]) or not math.isfinite(err[i]):
                finite = False
        en = _err_norm(err, y, y1, rtol, atol, wts) if finite else 1e10
        if en <= 1.0:
            # accepted
            nsteps += 1
            stats[ST_STEPS] += 1
            if not stiff_method and method == METHOD_AUTO:
                # stiffness detection of dopri5: h·|λ| from stages 6 and 7
                stnum = 0.0
                stden = 0.0
                for i in range(n):
                    if wts[i] > 0.0:
                        stnum += (k7[i] - k6[i]) ** 2
                        stden += (y1[i] - yt[i]) ** 2
                if stden > 0.0 and h * math.sqrt(stnum / stden) > 3.25:
                    nonsti = 0
                    iasti += 1
                    if iasti == 15 and h < STIFF_H:
                        stiff_method = True
                        stats[ST_STIFF] += 1
                else:
                    nonsti += 1
                    if nonsti == 6:
                        iasti = 0
            tn = t_b if last else t + h
            # element loops rather than slice copies, and _grow only when full: a slice or a
            # returned tuple of arrays costs reference-count updates on every step
            if store_steps:
                if nstore >= ts.shape[0]:
                    ts, ys = _grow(ts, ys, nstore)
                ts[nstore] = tn
                for i in range(n):
                    ys[nstore, i] = y1[i]
                nstore += 1
            else:
                while jout < t_out.shape[0] and t_out[jout] <= tn:
                    _hermite(t, tn - t, y, f0, y1, k7, t_out[jout], yint)
                    ts[nstore] = t_out[jout]
                    for i in range(n):
                        ys[nstore, i] = yint[i]
                    nstore += 1
                    jout += 1
            for i in range(n):
                y[i] = y1[i]
                f0[i] = k7[i]
            t = tn
            # PI control, fac = 0.9·en^(-0.7/q)·errold^(0.4/q), through logs: one log and one
            # exp per step instead of two pow calls (~60 ns a step on the 2026-12-16 host)
            if en > 0:
                log_en = math.log(en)
                fac = 0.9 * math.exp((-0.7 * log_en + 0.4 * log_errold) / order)
            else:
                log_en = LOG_ERR_FLOOR
                fac = 5.0
            fac = min(5.0, max(0.2, fac))
            if rejected_last:
                fac = min(fac, 1.0)
            hnew = h * fac
            log_errold = max(log_en, LOG_ERR_FLOOR)  # errold = max(en, 1e-4)
            rejected_last = False
            h = hprop if last else hnew
        else:
            stats[ST_REJECT] += 1
            if not finite:
                h *= 0.1
            else:
                h *= max(0.1, 0.9 * en ** (-1.0 / order))
            rejected_last = True
    return (hprop if hprop > 0.0 else h), ts, ys, nstore


@njit(cache=True, error_model="numpy")
def integrate_segments(
    y, seg, method, P, IP, terms, table, fterms, ftable, ctrl,
    rtol, atol, wts, t_grid, store_steps, max_steps, stats,
):
    """Every restart segment of a run in one compiled call (no Python between segments).

    Parameters
    ----------
    y : ndarray
        State at seg[0, 0] (modified in place to the state at the end).
    seg : ndarray, shape (m, 4)
        Rows (t_a [s], t_b [s], t_ref [s], restart 1/0), as ``simulation._segments`` builds
        them; a restart row starts with a fresh step-size estimate.
    t_grid : ndarray
        Sorted output times (ignored if store_steps).
    Other parameters as :func:`integrate_segment`.

    Returns
    -------
    (ts, trefs, ys, n, failed): the stored times, their t_ref, the states, how many, and the
    index of the segment that stopped with a non-zero ``stats[ST_STATUS]`` or a non-finite
    state (−1 if none); the first stored row is the initial state at seg[0, 0].
    """
    n_state = y.shape[0]
    cap = 64
    ts_all = np.empty(cap)
    tr_all = np.empty(cap)
    ys_all = np.empty((cap, n_state))
    ts_all[0] = seg[0, 0]
    tr_all[0] = seg[0, 0]
    ys_all[0, :] = y
    n_all = 1
    h = -1.0
    empty = np.empty(0)
    for k in range(seg.shape[0]):
        a = seg[k, 0]
        b = seg[k, 1]
        tref = seg[k, 2]
        if seg[k, 3] != 0.0:
            h = -1.0
        if store_steps:
            t_out = empty
        else:
            lo = np.searchsorted(t_grid, a, side="right")
            hi = np.searchsorted(t_grid, b, side="right")
            t_out = t_grid[lo:hi]
        h, ts, ys, n = integrate_segment(
            y, a, b, tref, h, method, P, IP, terms, table, fterms, ftable, ctrl,
            rtol, atol, wts, t_out, store_steps, max_steps - stats[ST_STEPS], stats,
        )
        while n_all + n > ts_all.shape[0]:
            ts2 = np.empty(2 * ts_all.shape[0])
            tr2 = np.empty(2 * ts_all.shape[0])
            ys2 = np.empty((2 * ts_all.shape[0], n_state))
            ts2[:n_all] = ts_all[:n_all]
            tr2[:n_all] = tr_all[:n_all]
            ys2[:n_all] = ys_all[:n_all]
            ts_all, tr_all, ys_all = ts2, tr2, ys2
        ts_all[n_all:n_all + n] = ts[:n]
        tr_all[n_all:n_all + n] = tref
        ys_all[n_all:n_all + n] = ys[:n]
        n_all += n
        finite = True
        for i in range(n_state):
            if not math.isfinite(y[i]):
                finite = False
        if stats[ST_STATUS] != OK or not finite:
            return ts_all, tr_all, ys_all, n_all, k
    return ts_all, tr_all, ys_all, n_all, -1
