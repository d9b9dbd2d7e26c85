"""SUNDIALS CVODE (through scikit-sundae) on hydrodrive's compiled RHS, for benchmarks only.

:func:`simulate_cvode` does what :func:`hydrodrive.simulate` does — link the drive, start
from the same initial state, restart at every breakpoint of the command (the ``(t_a, t_b,
t_ref)`` segments of ``simulation._segments``), compute the algebraic outputs, check the
model's validity and return a :class:`~hydrodrive.result.Result` — with CVODE's variable-order
BDF or Adams-Moulton method (Hindmarsh et al., ACM TOMS 31, 2005, doi:10.1145/1089014.1089020)
in place of the compiled integrator. The right-hand side is the same compiled function,
called from Python exactly as the scipy path of ``simulate`` calls it
(``rhs(t, t_ref, y, args, dydt)``, writing straight into CVODE's output vector), with the
same absolute tolerance (``atol · scale`` per state, 1 for the unused states). CVODE's stop
time is set to each segment's end (scikit-sundae sets ``CVodeSetStopTime`` to the last
output time), so it never steps across a jump of the forcing. The Newton iteration of BDF
uses CVODE's dense difference-quotient Jacobian, as LSODA's does.

scikit-sundae is an optional dependency (``pip install hydrodrive[bench]``); :func:`available`
says whether it is installed.
"""

from __future__ import annotations

import time

import numpy as np

from hydrodrive.errors import ParameterError, SimulationError

METHODS = ("BDF", "Adams")
"""CVODE's linear multistep methods (scikit-sundae's ``method`` option)."""
MAX_NUM_STEPS = 2_000_000
"""CVODE's step limit per output interval (as ``simulate``'s ``max_steps``)."""


def available() -> bool:
    """Whether scikit-sundae (``import sksundae``) is installed."""
    try:
        import sksundae  # noqa: F401
    except ImportError:
        return False
    return True


def simulate_cvode(drive, command, t_end: float, *, model: str = "generalised",
                   x_factor: str = "exact", rtol: float = 1e-6, atol: float | None = None,
                   output_dt: float | None = None, method: str = "BDF",
                   calls: list | None = None):
    """Simulate like :func:`hydrodrive.simulate`, integrating with SUNDIALS CVODE.

    Parameters
    ----------
    drive : Drive
        Parameters [SI].
    command : Signal, Controller or float
        Valve input voltage [V] or a controller.
    t_end : float
        End time [s].
    model : {"generalised", "fundamental"}
    x_factor : str
        X-factor method of the generalised model (as ``simulate``).
    rtol : float
        Relative tolerance [-].
    atol : float or None
        Absolute tolerance as a fraction of each state's scale [-]; None = ``rtol``.
    output_dt : float or None
        Output interval [s] (CVODE interpolates its Nordsieck history to the grid);
        None = every internal step.
    method : {"BDF", "Adams"}
    calls : list or None
        If given, a one-element list ``[n]`` whose ``n`` is increased at every call of the
        right-hand side (difference-quotient Jacobian included); for counting runs, not
        timed ones.

    Returns
    -------
    Result
        As ``simulate``; ``stats.solver`` is ``"cvode-BDF"`` or ``"cvode-Adams"``,
        ``stats.n_rhs`` CVODE's own count (without the Jacobian's difference quotients),
        ``stats.n_steps`` the internal steps when ``output_dt`` is None (else 0: CVODE
        reports only its output times), ``stats.wall_time`` the integration only [s].
    """
    from hydrodrive.limits import ATOL_MAX, ATOL_MIN, RTOL_MAX, RTOL_MIN
    from hydrodrive.models.system import build
    from hydrodrive.result import SolverStats
    from hydrodrive.simulation import _bounded, _positive, _segments, output_grid, result_of

    if method not in METHODS:
        raise ParameterError("method", method, "must be one of " + ", ".join(METHODS))
    t_end = _positive("t_end", t_end, "s")
    rtol = _bounded("rtol", rtol, RTOL_MIN, RTOL_MAX)
    atol_frac = rtol if atol is None else _bounded("atol", atol, ATOL_MIN, ATOL_MAX)
    if output_dt is not None:
        output_dt = _positive("output_dt", output_dt, "s")
    import sksundae  # optional (hydrodrive[bench]): imported once the arguments are known good
    system = build(drive, command, model=model, x_factor=x_factor)
    y0 = system.initial_state()
    atol_s = np.where(system.weights > 0, atol_frac * system.scales, 1.0)
    grid = None if output_dt is None else output_grid(t_end, output_dt)
    segments = _segments(system, t_end)
    rhs, args = system.rhs, system.args
    tref = [0.0]

    if calls is None:
        def f(t, y, yp):
            rhs(t, tref[0], y, args, yp)
    else:
        def f(t, y, yp):
            calls[0] += 1
            rhs(t, tref[0], y, args, yp)

    wall0 = time.perf_counter()
    solver = sksundae.cvode.CVODE(f, method=method, rtol=rtol, atol=atol_s,
                                  max_num_steps=MAX_NUM_STEPS)
    y = y0.copy()
    ts_l, tr_l, ys_l = [np.zeros(1)], [np.zeros(1)], [y0[None, :].copy()]
    nfev = njev = nsteps = 0
    for a, b, t_ref in segments:
        tref[0] = t_ref
        want = None if grid is None else grid[(grid > a) & (grid <= b)]
        if b - a <= 1e-14 * max(abs(a), 1.0):  # a sliver: nothing to integrate (as simulate)
            if want is not None:
                ts_l.append(want)
                ys_l.append(np.repeat(y[None, :], want.size, axis=0))
                tr_l.append(np.full(want.shape, t_ref))
            continue
        inner = np.empty(0) if want is None else want[want < b]
        sol = solver.solve(np.concatenate([[a], inner, [b]]), y)
        if not sol.success:
            raise SimulationError(f"CVODE {method} failed: {sol.message} "
                                  f"(segment {a:.6g}..{b:.6g} s of t_end = {t_end:.6g} s)")
        nfev += sol.nfev
        njev += sol.njev
        if want is None:
            nsteps += len(sol.t) - 1
            ts_l.append(sol.t[1:])
            ys_l.append(sol.y[1:])
        else:
            # rows 1.. are the inner output times (several of them: CVODE's normal mode);
            # the last row is b (with no inner time scikit-sundae returns every step)
            keep = sol.y[1:1 + inner.size]
            if want.size > inner.size:
                keep = np.concatenate([keep, sol.y[-1:]])
            ts_l.append(want)
            ys_l.append(keep)
        tr_l.append(np.full(ts_l[-1].shape, t_ref))
        y = sol.y[-1].copy()
    wall = time.perf_counter() - wall0
    ts, trefs, ys = np.concatenate(ts_l), np.concatenate(tr_l), np.concatenate(ys_l)
    # the rest is simulate()'s own tail, so that the whole call does the same work
    stats = SolverStats(solver=f"cvode-{method}", n_steps=nsteps, n_rhs=nfev, n_rejected=0,
                        n_jac=njev, wall_time=wall, rtol=rtol, atol=atol_frac,
                        n_restarts=segments.shape[0] - 1)
    return result_of(system, ts, trefs, ys, stats, {
        "x_factor": x_factor, "t_end": t_end, "output_dt": output_dt,
        "solver": f"cvode-{method}"})
