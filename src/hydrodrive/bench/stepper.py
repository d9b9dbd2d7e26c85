"""One generic compiled adaptive explicit Runge-Kutta loop, the pair given as arrays.

For ``hydrodrive bench methods`` only (not on the production import path): the pairs of
:mod:`hydrodrive.bench.tableaus` run in the same loop, with the production error norm,
PI controller and starting step (:mod:`hydrodrive.integrate.control`) and the same
restart segments (:mod:`hydrodrive.integrate.loop`), so they differ only in their
coefficients. Every accepted step is stored; there is no dense output.

The loop calls the RHS by the global name ``RHS``; :func:`bind_rk` compiles a copy per RHS
exactly as :func:`hydrodrive.integrate.bind.bind` does (a direct, inlinable call, cached
on disk under the RHS's name and code digest).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hydrodrive.bench.tableaus import ERR_DOP853, ERR_MAX2, Tableau
from hydrodrive.integrate import control
from hydrodrive.integrate.bind import _copy, copy_name
from hydrodrive.integrate.control import (  # noqa: F401  (globals of the compiled copy)
    LOG_ERR_FLOOR,
    accepted_factor,
    err_norm,
    rejected_factor,
)
from hydrodrive.integrate.loop import (
    DONE,
    FULL,
    H_MIN_REL,
    MAX_STEPS,
    NOT_FINITE,
    STEP_TOO_SMALL,
    _store,
)

#: the RHS (placeholder; set per compiled copy by bind_rk)
RHS = None
initial_step = None  # placeholder; the compiled copy of control.initial_step
#: counters of :func:`rk_advance`: accepted steps, rejected steps, RHS evaluations, rows
N_STEPS, N_REJ, N_RHS, N_STORE = 0, 1, 2, 3
_BOUND: dict = {}

__all__ = ["DONE", "FULL", "MAX_STEPS", "NOT_FINITE", "STEP_TOO_SMALL", "bind_rk", "run"]


@njit(cache=True, error_model="numpy", _nrt=False)
def _combine(err, e, K, h, ns):
    """err = h·Σ e_j·K_j over the nonzero weights [state units]."""
    n = err.shape[0]
    for i in range(n):
        err[i] = 0.0
    for j in range(ns):
        w = e[j]
        if w != 0.0:
            hw = h * w
            for i in range(n):
                err[i] += hw * K[j, i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _dop853_norm(e5, e3, y0, y1, rtol, atol, wts):
    """dop853's error norm [-]: ‖e5‖²/√(‖e5‖² + 0.01‖e3‖²), weighted RMS (Hairer I, §II.10)."""
    s5 = 0.0
    s3 = 0.0
    m = 0.0
    for i in range(e5.shape[0]):
        if wts[i] > 0.0:
            sc = atol[i] + rtol * max(abs(y0[i]), abs(y1[i]))
            s5 += (e5[i] / sc) ** 2
            s3 += (e3[i] / sc) ** 2
            m += 1.0
    den = s5 + 0.01 * s3
    if den <= 0.0:
        return 0.0
    return s5 / math.sqrt(den * m)


def rk_advance(args, y, seg, A, b, c, e, e2, err_mode, fsal, order, rtol, atol, wts,
               max_steps, ts, trefs, ys, cnt):
    """Integrate over the restart segments ``seg`` with the explicit pair (A, b, c, e, e2).

    Parameters
    ----------
    args : tuple of ndarray
        Passed to ``RHS(t, t_ref, y, args, dydt)`` unchanged.
    y : ndarray
        State at seg[0, 0] [state units]; holds the final state on return.
    seg : ndarray, shape (m, 3)
        Restart segments (t_a, t_b, t_ref) [s].
    A, b, c, e, e2 : ndarray
        The pair (:class:`hydrodrive.bench.tableaus.Tableau`); e, e2 of length s + 1.
    err_mode : int
        ERR_SINGLE, ERR_MAX2 or ERR_DOP853 (:mod:`hydrodrive.bench.tableaus`).
    fsal : bool
        The last stage is dy/dt at the new state.
    order : float
        q of the step-size control [-].
    rtol : float
        Relative tolerance [-].
    atol, wts : ndarray
        Absolute tolerance per state [state units]; weight > 0 marks the states in use.
    max_steps : int
        Limit on attempted steps.
    ts, trefs, ys : ndarray
        Every accepted step's time [s], t_ref [s] and state, from row cnt[N_STORE] on.
    cnt : ndarray of int64
        Counters (N_STEPS, N_REJ, N_RHS, N_STORE), updated in place.

    Returns
    -------
    int
        DONE, FULL, MAX_STEPS, STEP_TOO_SMALL or NOT_FINITE.
    """
    n = y.shape[0]
    s = b.shape[0]
    K = np.empty((s + 1, n))
    yt = np.empty(n)
    y1 = np.empty(n)
    err = np.empty(n)
    err2 = np.empty(n)
    cap = ts.shape[0]
    n_steps, n_rej, n_rhs, nstore = cnt[N_STEPS], cnt[N_REJ], cnt[N_RHS], cnt[N_STORE]
    need_f1 = e[s] != 0.0 or e2[s] != 0.0
    status = DONE
    for g in range(seg.shape[0]):
        t_a = seg[g, 0]
        t_b = seg[g, 1]
        tref = seg[g, 2]
        t = t_a
        RHS(t, tref, y, args, yt)
        for i in range(n):
            K[0, i] = yt[i]
        h = initial_step(args, t, y, yt, tref, rtol, atol, wts, t_b - t_a)
        n_rhs += 2
        log_errold = LOG_ERR_FLOOR
        rejected_last = False
        while t < t_b:
            if nstore >= cap:
                status = FULL
                break
            if n_steps + n_rej >= max_steps:
                status = MAX_STEPS
                break
            if not (h > 0.0 and math.isfinite(h)):
                status = NOT_FINITE
                break
            last = False
            hprop = h
            if t + 1.01 * h >= t_b:
                h = t_b - t
                last = True
            if h < H_MIN_REL * max(abs(t), 1.0) and not last:
                status = STEP_TOO_SMALL
                break
            tn = t_b if last else t + h
            for j in range(1, s):
                for i in range(n):
                    yt[i] = y[i]
                for m in range(j):
                    a = A[j, m]
                    if a != 0.0:
                        ha = h * a
                        for i in range(n):
                            yt[i] += ha * K[m, i]
                tj = tn if c[j] == 1.0 else t + c[j] * h
                RHS(tj, tref, yt, args, K[j])
            n_rhs += s - 1
            if fsal:
                for i in range(n):
                    y1[i] = yt[i]
            else:
                for i in range(n):
                    y1[i] = y[i]
                for m in range(s):
                    w = b[m]
                    if w != 0.0:
                        hw = h * w
                        for i in range(n):
                            y1[i] += hw * K[m, i]
                if need_f1:
                    RHS(tn, tref, y1, args, K[s])
                    n_rhs += 1
            _combine(err, e, K, h, s + 1 if need_f1 else s)
            finite = True
            for i in range(n):
                if not math.isfinite(y1[i]) or not math.isfinite(err[i]):
                    finite = False
            if not finite:
                en = 1e10
            elif err_mode == ERR_DOP853:
                _combine(err2, e2, K, h, s + 1 if need_f1 else s)
                en = _dop853_norm(err, err2, y, y1, rtol, atol, wts)
            elif err_mode == ERR_MAX2:
                _combine(err2, e2, K, h, s + 1 if need_f1 else s)
                en = max(err_norm(err, y, y1, rtol, atol, wts),
                         err_norm(err2, y, y1, rtol, atol, wts))
            else:
                en = err_norm(err, y, y1, rtol, atol, wts)
            if en <= 1.0:
                n_steps += 1
                if fsal:
                    for i in range(n):
                        K[0, i] = K[s - 1, i]
                elif need_f1:
                    for i in range(n):
                        K[0, i] = K[s, i]
                else:
                    RHS(tn, tref, y1, args, yt)
                    n_rhs += 1
                    for i in range(n):
                        K[0, i] = yt[i]
                for i in range(n):
                    y[i] = y1[i]
                t = tn
                _store(ts, trefs, ys, nstore, t, tref, y)
                nstore += 1
                fac, log_errold = accepted_factor(en, log_errold, order, rejected_last)
                h = hprop if last else h * fac
                rejected_last = False
            else:
                n_rej += 1
                h = h * rejected_factor(en, order, finite)
                rejected_last = True
        if status != DONE:
            break
    cnt[N_STEPS], cnt[N_REJ], cnt[N_RHS], cnt[N_STORE] = n_steps, n_rej, n_rhs, nstore
    return status


def bind_rk(rhs):
    """The compiled :func:`rk_advance` for the jitted ``rhs`` (one copy per RHS, cached)."""
    kern = _BOUND.get(rhs)
    if kern is not None:
        return kern
    name = copy_name(rhs, "rk_")
    ns = {"RHS": rhs}
    flags = dict(cache=True, error_model="numpy")
    ns["initial_step"] = njit(**flags)(_copy(control.initial_step, ns, name))
    kern = njit(**flags)(_copy(rk_advance, ns, name))
    _BOUND[rhs] = kern
    return kern


def run(rhs, args, y0, seg, tb: Tableau, *, rtol: float, atol: np.ndarray, weights: np.ndarray,
        max_steps: int = 2_000_000, cap: int = 400_000):
    """Integrate with pair ``tb``; returns (status, ts, trefs, ys, counters, wall [s]).

    ``wall`` is the time of the compiled call only (buffers are allocated before it).
    """
    import time

    kern = bind_rk(rhs)
    y = np.array(y0, dtype=np.float64)
    n = y.shape[0]
    ts, trefs, ys = np.empty(cap), np.empty(cap), np.empty((cap, n))
    ts[0], trefs[0], ys[0] = seg[0, 0], seg[0, 0], y
    cnt = np.zeros(4, dtype=np.int64)
    cnt[N_STORE] = 1
    t0 = time.perf_counter()
    status = kern(args, y, seg, tb.A, tb.b, tb.c, tb.e, tb.e2, tb.err_mode, tb.fsal,
                  float(tb.order), float(rtol), atol, weights, int(max_steps), ts, trefs, ys, cnt)
    wall = time.perf_counter() - t0
    k = int(cnt[N_STORE])
    return int(status), ts[:k], trefs[:k], ys[:k], cnt.copy(), wall
