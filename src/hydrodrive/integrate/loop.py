"""The resumable compiled loop: restart segments, step control, output storage.

:func:`advance` integrates ``y' = rhs(t, t_ref, y, args)`` over a list of restart segments
(rows ``t_a, t_b, t_ref`` [s]: the forcing is smooth inside each, ``t_ref`` its midpoint
selects the forcing's piece, so no stage ever sees the value from across a jump) and ends
every segment exactly on its ``t_b``, with a fresh starting step after it.

The functions here call the RHS by the global name ``RHS``; :mod:`hydrodrive.integrate.bind`
compiles a copy of them per RHS with that name bound (a direct call the compiler can inline,
and a copy numba's on-disk cache can keep).

Everything the next step depends on — t, the step to try, the PI controller's error
history, the stiffness counters, the output cursor — lives in the :data:`LOOP` record, and
the work counters in the :data:`COUNTERS` record, both passed in and updated in place
(the loop works on local copies and writes them back when it returns). The loop returns
``PAUSE`` after ``budget`` attempted steps or once t reaches ``t_pause``, and ``FULL``
when the output buffer is full; calling it again resumes with exactly the same step, so
pausing for a progress report, a wall-time check or Ctrl-C (numba cannot see signals)
changes no result.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hydrodrive.integrate import dopri5, rosenbrock
from hydrodrive.integrate.control import (
    LOG_ERR_FLOOR,
    accepted_factor,
    err_norm,
    initial_step,
    rejected_factor,
)
from hydrodrive.integrate.rosenbrock import step as rosenbrock_step

METHOD_AUTO, METHOD_DOPRI5, METHOD_ROSENBROCK = 0, 1, 2

# return codes of advance()
DONE, PAUSE, FULL, MAX_STEPS, STEP_TOO_SMALL, NOT_FINITE = 0, 1, 2, 3, 4, 5

#: the RHS (placeholder; set per compiled copy by hydrodrive.integrate.bind)
RHS = None
#: work counters (one record): accepted and rejected steps, RHS evaluations, Jacobians,
#: switches to the Rosenbrock pair
COUNTERS = np.dtype([("steps", np.int64), ("rejected", np.int64), ("rhs", np.int64),
                     ("jac", np.int64), ("stiff", np.int64)])
#: the loop's state between calls (one record)
LOOP = np.dtype([
    ("t", np.float64),           # current time [s]
    ("h", np.float64),           # step to try next [s]; <= 0: estimate it
    ("log_errold", np.float64),  # log of the previous accepted error norm (PI control)
    ("seg", np.int64),           # current segment
    ("started", np.int64),       # 1 once the current segment's f0 is evaluated
    ("jout", np.int64),          # next output time in the grid
    ("nstore", np.int64),        # rows stored in the output buffer
    ("stiff", np.int64),         # 1 while the segment runs the Rosenbrock pair
    ("iasti", np.int64),         # consecutive stability-limited steps (dopri5's test)
    ("nonsti", np.int64),        # consecutive steps that were not
    ("rejected_last", np.int64),
    ("nonfinite", np.int64),     # 1 if the last rejection was a non-finite trial state
])
#: the drive's default of ``stiff_h``: switch to the Rosenbrock pair only when DOPRI5 is
#: held at its stability limit at steps below this [s] (a stiff mode faster than
#: ~1.6e5 1/s); above it DOPRI5 is cheaper on the rig (docs/models.md)
STIFF_H = 2e-5
#: stability-limited accepted steps in a row before the switch (dopri5's NSTIFF test)
STIFF_COUNT = 15
#: smallest step as a fraction of max(|t|, 1 s) [-]: below it the tolerance cannot be met
H_MIN_REL = 1e-14


def new_state() -> tuple[np.ndarray, np.ndarray]:
    """A fresh (LOOP, COUNTERS) pair of one-record arrays, all zero, h = -1 (estimate)."""
    st = np.zeros(1, dtype=LOOP)
    st[0]["h"] = -1.0
    st[0]["log_errold"] = LOG_ERR_FLOOR
    return st, np.zeros(1, dtype=COUNTERS)


@njit(cache=True, error_model="numpy", _nrt=False)
def _all_finite(a):
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    return True


@njit(cache=True, error_model="numpy", _nrt=False)
def _store(ts, trefs, ys, k, t, tref, y):
    ts[k] = t
    trefs[k] = tref
    for i in range(y.shape[0]):
        ys[k, i] = y[i]


def _segment(args, y, f0, t_b, tref, grid, ts, trefs, ys, store_steps, method, stiff_h,
             rtol, atol, wts, max_steps, t_pause, budget, st, cnt, rc, jac, piv):
    """Steps inside one started segment until t_b [s], a pause, a full buffer or a failure;
    the loop state is in the records ``st`` and ``cnt`` (local copies while stepping, kept in
    registers); returns the status (DONE when the segment reached t_b)."""
    t, h, log_errold = st.t, st.h, st.log_errold
    jout, nstore = st.jout, st.nstore
    stiff, iasti, nonsti = st.stiff, st.iasti, st.nonsti
    rejected_last, nonfinite = st.rejected_last, st.nonfinite
    n_steps, n_rej, n_rhs, n_jac, n_stiff = cnt.steps, cnt.rejected, cnt.rhs, cnt.jac, cnt.stiff
    n = y.shape[0]
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k5 = np.empty(n)
    k6 = np.empty(n)
    k7 = np.empty(n)
    yt = np.empty(n)
    y1 = np.empty(n)
    err = np.empty(n)
    fdt = np.empty(n)
    yint = np.empty(n)
    cap = ts.shape[0]
    ngrid = grid.shape[0]
    attempts = 0
    status = DONE
    while t < t_b:
        if store_steps and nstore >= cap:
            status = FULL
            break
        if attempts >= budget or t >= t_pause:
            status = PAUSE
            break
        if n_steps + n_rej >= max_steps:
            status = MAX_STEPS
            break
        if not (h > 0.0 and math.isfinite(h)):
            status = NOT_FINITE
            break
        attempts += 1
        last = False
        hprop = h
        if t + 1.01 * h >= t_b:
            h = t_b - t
            last = True
        if h < H_MIN_REL * max(abs(t), 1.0) and not last:
            # (a last step this short is the sliver left before a breakpoint closer than the
            # time resolution, e.g. a step at t0 = 1e-50 s: taken as an ordinary step, whose
            # error is O(h^2), not reported as a step-size failure)
            status = NOT_FINITE if nonfinite else STEP_TOO_SMALL
            break
        tn = t_b if last else t + h
        if stiff == 0:
            # Dormand-Prince 5(4): six RHS evaluations (FSAL), the last two at tn exactly
            dopri5.stage_state(2, h, y, f0, k2, k3, k4, k5, yt)
            RHS(t + dopri5.C2 * h, tref, yt, args, k2)
            dopri5.stage_state(3, h, y, f0, k2, k3, k4, k5, yt)
            RHS(t + dopri5.C3 * h, tref, yt, args, k3)
            dopri5.stage_state(4, h, y, f0, k2, k3, k4, k5, yt)
            RHS(t + dopri5.C4 * h, tref, yt, args, k4)
            dopri5.stage_state(5, h, y, f0, k2, k3, k4, k5, yt)
            RHS(t + dopri5.C5 * h, tref, yt, args, k5)
            dopri5.stage_state(6, h, y, f0, k2, k3, k4, k5, yt)
            RHS(tn, tref, yt, args, k6)
            dopri5.solution(h, y, f0, k3, k4, k5, k6, y1)
            RHS(tn, tref, y1, args, k7)
            dopri5.error(h, f0, k3, k4, k5, k6, k7, err)
            n_rhs += 6
            order = dopri5.ORDER
        else:
            # k4-k6 (DOPRI5's stages) serve as the Rosenbrock step's work vectors
            n_rhs += rosenbrock_step(args, t, tref, h, tn, y, f0, rtol, atol, wts, jac,
                                     piv, yt, k2, k3, k7, fdt, y1, err, k4, k5, k6)
            n_jac += 1
            order = rosenbrock.ORDER
        finite = True
        for i in range(n):
            if not math.isfinite(y1[i]) or not math.isfinite(err[i]):
                finite = False
        en = err_norm(err, y, y1, rtol, atol, wts) if finite else 1e10
        if en <= 1.0:
            n_steps += 1
            if stiff == 0 and method == METHOD_AUTO:
                if dopri5.stiff_hlambda(h, k6, k7, y1, yt, wts) > dopri5.STIFF_HLAMBDA:
                    nonsti = 0
                    iasti += 1
                    if iasti == STIFF_COUNT and h < stiff_h:
                        stiff = 1
                        n_stiff += 1
                else:
                    nonsti += 1
                    if nonsti == 6:
                        iasti = 0
            if store_steps:
                _store(ts, trefs, ys, nstore, tn, tref, y1)
                nstore += 1
            elif jout < ngrid and grid[jout] <= tn:
                hs = tn - t
                if order == dopri5.ORDER:
                    dopri5.dense_coefficients(hs, y, f0, k3, k4, k5, k6, k7, y1, rc)
                while jout < ngrid and grid[jout] <= tn:
                    tg = grid[jout]
                    if tg == tn:
                        _store(ts, trefs, ys, nstore, tg, tref, y1)
                    elif order == dopri5.ORDER:
                        dopri5.dense_eval(rc, (tg - t) / hs, yint)
                        _store(ts, trefs, ys, nstore, tg, tref, yint)
                    else:
                        rosenbrock.hermite(t, hs, y, f0, y1, k7, tg, yint)
                        _store(ts, trefs, ys, nstore, tg, tref, yint)
                    nstore += 1
                    jout += 1
            for i in range(n):
                y[i] = y1[i]
                f0[i] = k7[i]
            t = tn
            fac, log_errold = accepted_factor(en, log_errold, order, rejected_last != 0)
            h = hprop if last else h * fac
            rejected_last = 0
            nonfinite = 0
        else:
            n_rej += 1
            h = h * rejected_factor(en, order, finite)
            rejected_last = 1
            nonfinite = 0 if finite else 1
    st.t, st.h, st.log_errold = t, h, log_errold
    st.jout, st.nstore = jout, nstore
    st.stiff, st.iasti, st.nonsti = stiff, iasti, nonsti
    st.rejected_last, st.nonfinite = rejected_last, nonfinite
    cnt.steps, cnt.rejected, cnt.rhs, cnt.jac, cnt.stiff = n_steps, n_rej, n_rhs, n_jac, n_stiff
    return status


def advance(args, y, f0, seg, grid, ts, trefs, ys, store_steps, method, stiff_h, rtol, atol,
            wts, max_steps, t_pause, budget, st_arr, cnt_arr):
    """Integrate from the state in ``st_arr`` until done, paused, full or failed.

    The RHS is the global ``RHS`` of the compiled copy (:func:`hydrodrive.integrate.bind.
    bind`), called as ``RHS(t, t_ref, y, args, dydt)``.

    Parameters
    ----------
    args : tuple of ndarray
        Passed to the RHS unchanged.
    y, f0 : ndarray
        State [state units] at ``st.t`` and, once the segment started, dy/dt there; both
        updated in place.
    seg : ndarray, shape (m, 3)
        Restart segments (t_a, t_b, t_ref) [s], contiguous and increasing.
    grid : ndarray
        Sorted output times [s] (unused if ``store_steps``).
    ts, trefs, ys : ndarray
        Output buffer: times [s], their t_ref [s], states; rows from ``st.nstore`` on.
    store_steps : bool
        Store every accepted step instead of the grid.
    method : int
        METHOD_AUTO, METHOD_DOPRI5 or METHOD_ROSENBROCK.
    stiff_h : float
        METHOD_AUTO switches to the Rosenbrock pair only when DOPRI5 is held at its
        stability limit at steps below this [s] (:data:`STIFF_H` for the drive).
    rtol : float
        Relative tolerance [-].
    atol, wts : ndarray
        Absolute tolerance per state [state units]; weight > 0 marks the states in use.
    max_steps : int
        Limit on all attempted steps (accepted + rejected) of the run.
    t_pause : float
        Return PAUSE once t >= t_pause [s] (between two steps).
    budget : int
        Return PAUSE after this many attempted steps in this call.
    st_arr, cnt_arr : ndarray
        One-record arrays of :data:`LOOP` and :data:`COUNTERS`, updated in place.

    Returns
    -------
    int
        DONE, PAUSE, FULL, MAX_STEPS, STEP_TOO_SMALL or NOT_FINITE.
    """
    st = st_arr[0]
    cnt = cnt_arr[0]
    n = y.shape[0]
    rc = np.empty((5, n))
    jac = np.zeros((n, n))
    piv = np.zeros(n, dtype=np.int64)
    while st.seg < seg.shape[0]:
        t_a = seg[st.seg, 0]
        t_b = seg[st.seg, 1]
        tref = seg[st.seg, 2]
        if st.started == 0:
            st.t = t_a
            RHS(t_a, tref, y, args, f0)
            cnt.rhs += 1
            if not _all_finite(f0):
                return NOT_FINITE
            if st.h <= 0.0:
                st.h = initial_step(args, t_a, y, f0, tref, rtol, atol, wts, t_b - t_a)
                cnt.rhs += 1
            st.stiff = 1 if method == METHOD_ROSENBROCK else 0
            st.iasti = 0
            st.nonsti = 0
            st.log_errold = LOG_ERR_FLOOR
            st.rejected_last = 0
            st.nonfinite = 0
            if not store_steps:
                st.jout = np.searchsorted(grid, t_a, side="right")
            st.started = 1
        status = _segment(args, y, f0, t_b, tref, grid, ts, trefs, ys, store_steps,
                          method, stiff_h, rtol, atol, wts, max_steps, t_pause, budget, st,
                          cnt, rc, jac, piv)
        if status != DONE:
            return status
        st.seg += 1
        st.started = 0
        st.h = -1.0
    return DONE

