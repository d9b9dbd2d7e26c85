"""simulate(): one call from a Drive and a command to a Result."""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Mapping

import numpy as np

from hydrodrive import commands, validity
from hydrodrive.errors import ModelValidityWarning, ParameterError, SimulationError
from hydrodrive.models.system import System, build
from hydrodrive.params import Drive
from hydrodrive.result import Result, SolverStats

SOLVERS = ("auto", "rk45", "rosenbrock", "scipy")
SCIPY_METHODS = ("LSODA", "Radau", "BDF", "RK45", "DOP853")
_CHUNKS = 50  # progress / wall-time checks per run


def _positive(name: str, value, unit: str = "") -> float:
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "must be a number > 0", unit) from None
    if isinstance(value, bool) or not math.isfinite(f) or f <= 0.0:
        raise ParameterError(name, value, "must be a finite number > 0", unit)
    return f


def simulate(
    drive: Drive,
    command,
    t_end: float,
    *,
    model: str = "generalised",
    x_factor: str = "exact",
    x_rate: bool = False,
    rtol: float = 1e-6,
    atol: float | None = None,
    output_dt: float | None = None,
    x0: float | None = None,
    initial: Mapping[str, float] | None = None,
    solver: str = "auto",
    scipy_method: str = "LSODA",
    max_steps: int = 2_000_000,
    max_wall_time: float | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> Result:
    """Simulate the drive under ``command`` from t = 0 to ``t_end``.

    Parameters
    ----------
    drive : Drive
        Parameters [SI], e.g. ``hydrodrive.presets.moog76_102()``.
    command : Signal, Controller or float
        Valve input voltage [V] as a signal of time (open loop), or a position / velocity
        controller (``hydrodrive.commands.position_control``).
    t_end : float
        End time [s], > 0.
    model : {"generalised", "fundamental"}
        Leaney's one-pressure model (SPEC §3, eqs 21-27) or the two-chamber model (SPEC §2).
    x_factor : {"exact", "quartic", "quartic-exact", "numerical"}
        X-factor method of the generalised model (ignored by the fundamental one).
    x_rate : bool
        Add the compressibility flow of the moving X to eq 23 (SPEC §3; not in the paper).
    rtol : float
        Relative tolerance [-] of the local error, in (0, 0.1].
    atol : float or None
        Absolute tolerance as a fraction of each state's scale (spool stroke, piston stroke,
        stroke/0.1 s, supply pressure); None = ``rtol``.
    output_dt : float or None
        Output interval [s]; None = every accepted step.
    x0 : float or None
        Initial piston position [m]; None = mid-stroke. The run starts at rest with the
        spool at null and the chamber pressures of eqs 21-22 that balance the external force.
    initial : mapping or None
        Initial state, SI, any of ``x``, ``v``, ``xs``, ``vs``, ``p1``, ``p2`` (or ``ple``,
        generalised model), ``ie``; the rest takes the defaults above
        (:meth:`hydrodrive.models.system.System.initial_state`), e.g.
        ``initial={"p1": 35e5, "p2": 35e5}``.
    solver : {"auto", "rk45", "rosenbrock", "scipy"}
        Compiled Dormand-Prince 5(4) with stiffness switching ("auto"), plain DOPRI5,
        the compiled L-stable Rosenbrock 2(3), or scipy's ``solve_ivp`` (cross-check).
    scipy_method : str
        ``solve_ivp`` method when ``solver="scipy"``: LSODA, Radau, BDF, RK45, DOP853.
    max_steps : int
        Limit on accepted steps; exceeding it raises :class:`SimulationError`.
    max_wall_time : float or None
        Limit on the wall time [s]; checked about 50 times per run.
    progress : callable or None
        ``progress(t_done, t_end)`` called about 50 times per run.

    Returns
    -------
    Result
        Time series in SI (t, u, xs, av1, av2, X, x, v, p1, p2, ple, q1, q2, ref, error)
        and statistics.

    Examples
    --------
    >>> import hydrodrive as hd
    >>> res = hd.simulate(hd.presets.moog76_102(), hd.commands.step(5.0), 0.5)
    >>> round(res.v[-1] * 1e3)   # mm/s, extending
    94
    """
    t_end = _positive("t_end", t_end, "s")
    rtol = _positive("rtol", rtol)
    if rtol > 0.1:
        raise ParameterError("rtol", rtol, "must be <= 0.1")
    atol_frac = rtol if atol is None else _positive("atol", atol)
    if output_dt is not None:
        output_dt = _positive("output_dt", output_dt, "s")
        if output_dt > t_end:
            raise ParameterError("output_dt", output_dt, f"must be <= t_end = {t_end} s", "s")
    if solver not in SOLVERS:
        raise ParameterError("solver", solver, f"must be one of {', '.join(SOLVERS)}")
    if solver == "scipy" and scipy_method not in SCIPY_METHODS:
        raise ParameterError("scipy_method", scipy_method,
                             f"must be one of {', '.join(SCIPY_METHODS)}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, int | np.integer) or max_steps < 1:
        raise ParameterError("max_steps", max_steps, "must be an integer >= 1")
    if max_wall_time is not None:
        max_wall_time = _positive("max_wall_time", max_wall_time, "s")
    system = build(drive, command, model=model, x_factor=x_factor, x_rate=x_rate)
    y0 = system.initial_state(x0, initial)
    atol_v = atol_frac * system.scales
    t_grid = None
    if output_dt is not None:
        n = int(math.floor(t_end / output_dt + 1e-9))
        t_grid = np.arange(1, n + 1) * output_dt
        if t_grid.size == 0 or t_grid[-1] < t_end * (1 - 1e-12):
            t_grid = np.append(t_grid, t_end)
    runner = _run_scipy if solver == "scipy" else _run_compiled
    _warm(system, y0)
    segments = _segments(system, t_end, progress is not None or max_wall_time is not None)
    wall0 = time.perf_counter()
    ts, trefs, ys, counts, message, wall0 = runner(
        system, y0, segments, t_end, solver, scipy_method, rtol, atol_v, t_grid, max_steps,
        max_wall_time, progress, wall0,
    )
    wall = time.perf_counter() - wall0
    out = system.outputs_many(ts, trefs, ys)
    stats = SolverStats(
        solver=solver if solver != "scipy" else f"scipy-{scipy_method}",
        n_steps=int(counts[0]), n_rhs=int(counts[1]), n_rejected=int(counts[2]),
        n_jac=int(counts[3]), wall_time=wall, rtol=rtol, atol=atol_frac, success=True,
        message=message, n_restarts=int(counts[4]),
    )
    cols = {name: np.ascontiguousarray(out[:, i]) for i, name in enumerate(system.outputs)}
    if model == "fundamental":
        cols["X"] = np.full(ts.shape, np.nan)
    notes, contacts = validity.check(model, ts, cols, drive)
    for note in notes:
        warnings.warn(note, ModelValidityWarning, stacklevel=2)
    ref, error = commands.tracking(command, ts, trefs, cols["x"], cols["v"])
    control = command.mode if isinstance(command, commands.Controller) else "open loop"
    return Result(t=ts, **cols, stats=stats, model=model, drive=drive, ref=ref, error=error,
                  meta={"x_factor": x_factor, "x_rate": x_rate, "t_end": t_end,
                        "initial": {k: float(v) for k, v in (initial or {}).items()},
                        "output_dt": output_dt, "solver": solver, "control": control,
                        "stiff_switches": int(counts[5]), "warnings": notes,
                        "contacts": [c.to_dict() for c in contacts[:validity.MAX_CONTACTS]],
                        "n_contacts": len(contacts)})


def _warm(system: System, y0: np.ndarray) -> None:
    """Load (or compile) the compiled kernels outside the timed region: the first call in a
    process reads numba's on-disk cache, which would otherwise count as solver time."""
    from hydrodrive import integrate as I

    stats = np.zeros(I.N_STATS, dtype=np.int64)
    y = y0.copy()
    I.integrate_segment(y, 0.0, 0.0, 0.0, 1.0, I.METHOD_AUTO, *system.args, 1e-6,
                        system.scales * 1e-6, system.weights, np.empty(0), True, 1, stats)
    stats[:] = 0
    y = y0.copy()
    I.integrate_segments(y, np.array([[0.0, 1e-300, 0.0, 1.0]]), I.METHOD_AUTO, *system.args,
                         1e-6, system.scales * 1e-6, system.weights, np.empty(0), True, 1, stats)
    system.outputs_many(np.zeros(1), np.zeros(1), y0[None, :].copy())


def _segments(
    system: System, t_end: float, chunked: bool
) -> list[tuple[float, float, float, bool]]:
    """(t_a, t_b, t_ref, restart) chunks: restart segments between breakpoints, each split
    (when ``chunked``) into pieces of at most t_end/_CHUNKS for progress and wall-time
    checks; a chunk boundary keeps the step size, only a breakpoint restarts."""
    bps = np.concatenate([[0.0], system.breakpoints(t_end), [t_end]])
    chunk = t_end / _CHUNKS if chunked else math.inf
    out = []
    for a, b in zip(bps[:-1], bps[1:], strict=True):
        tref = 0.5 * (a + b)
        k = max(1, int(math.ceil((b - a) / chunk - 1e-9)))
        if k == 1:
            out.append((float(a), float(b), float(tref), True))
            continue
        edges = np.linspace(a, b, k + 1)
        for i in range(k):
            out.append((float(edges[i]), float(edges[i + 1]), float(tref), i == 0))
    return out


def _segment_failure(I, stats, t_last: float, a: float, b: float, max_steps: int,
                     t_end: float) -> SimulationError:
    """The error for a segment [a, b] [s] that stopped with ``stats[ST_STATUS]`` set or a
    non-finite state; ``t_last`` [s] is its last stored time (or a)."""
    status = int(stats[I.ST_STATUS])
    if status == I.MAX_STEPS:
        return _limit(f"step limit max_steps = {max_steps} reached (raise max_steps, or "
                      "loosen rtol)", t_last, t_end)
    if status == I.STEP_TOO_SMALL:
        return _limit("step size underflow: the solver cannot meet the tolerance "
                      "(try solver='rosenbrock')", a, t_end)
    return _limit("state became non-finite", b, t_end)


def _limit(msg: str, t: float, t_end: float) -> SimulationError:
    return SimulationError(f"{msg} at t = {t:.6g} s of t_end = {t_end:.6g} s")


def _checkpoint(progress, t: float, t_end: float, wall0: float, max_wall_time) -> float:
    """Report progress and enforce the wall-time limit between chunks; returns the start
    time shifted by the callback's own time (which is not solver time)."""
    if progress is not None:
        tp = time.perf_counter()
        progress(t, t_end)
        wall0 += time.perf_counter() - tp
    if max_wall_time is not None and time.perf_counter() - wall0 > max_wall_time:
        raise _limit(f"wall-time limit max_wall_time = {max_wall_time} s reached", t, t_end)
    return wall0


def _run_compiled(system, y0, segments, t_end, solver, _scipy_method, rtol, atol_v, t_grid,
                  max_steps, max_wall_time, progress, wall0):
    from hydrodrive import integrate as I

    method = I.METHODS[solver]
    y = y0.copy()
    stats = np.zeros(I.N_STATS, dtype=np.int64)
    if progress is None and max_wall_time is None:
        return _run_compiled_at_once(I, system, y, segments, t_end, method, rtol, atol_v,
                                     t_grid, max_steps, stats, wall0)
    ts_l, tr_l, ys_l = [np.zeros(1)], [np.zeros(1)], [y0[None, :].copy()]
    store = t_grid is None
    empty = np.empty(0)
    h = -1.0
    n_restart = -1
    args = system.args
    for a, b, tref, restart in segments:
        if restart:
            h = -1.0
            n_restart += 1
        t_out = empty if store else t_grid[(t_grid > a) & (t_grid <= b)]
        left = max_steps - int(stats[I.ST_STEPS])
        h, ts, ys, n = I.integrate_segment(
            y, a, b, tref, h, method, *args, rtol, atol_v, system.weights, t_out, store,
            left, stats,
        )
        ts_l.append(ts[:n])
        tr_l.append(np.full(n, tref))
        ys_l.append(ys[:n])
        if int(stats[I.ST_STATUS]) != I.OK or not np.all(np.isfinite(y)):
            raise _segment_failure(I, stats, float(ts[n - 1]) if n else a, a, b, max_steps,
                                   t_end)
        wall0 = _checkpoint(progress, b, t_end, wall0, max_wall_time)
    counts = (stats[I.ST_STEPS], stats[I.ST_RHS], stats[I.ST_REJECT], stats[I.ST_JAC],
              n_restart, stats[I.ST_STIFF])
    return (np.concatenate(ts_l), np.concatenate(tr_l), np.concatenate(ys_l), counts,
            "reached t_end", wall0)


def _run_compiled_at_once(I, system, y, segments, t_end, method, rtol, atol_v, t_grid,
                          max_steps, stats, wall0):
    """All segments in one compiled call (``integrate.integrate_segments``): no Python, and
    no numba dispatch (~8 µs each), between segments; used when no progress callback or
    wall-time limit needs control back between chunks. Same results and errors as the loop
    in :func:`_run_compiled`."""
    seg = np.array(segments, dtype=np.float64).reshape(-1, 4)
    store = t_grid is None
    grid = np.empty(0) if store else t_grid
    ts, trefs, ys, n, failed = I.integrate_segments(
        y, seg, method, *system.args, rtol, atol_v, system.weights, grid, store, max_steps,
        stats,
    )
    if failed >= 0:
        a, b = float(seg[failed, 0]), float(seg[failed, 1])
        # the last stored time, if the failed segment stored any (they are all > a)
        raise _segment_failure(I, stats, max(float(ts[n - 1]), a), a, b, max_steps, t_end)
    n_restart = int(np.count_nonzero(seg[:, 3])) - 1
    counts = (stats[I.ST_STEPS], stats[I.ST_RHS], stats[I.ST_REJECT], stats[I.ST_JAC],
              n_restart, stats[I.ST_STIFF])
    return ts[:n], trefs[:n], ys[:n], counts, "reached t_end", wall0


def _run_scipy(system, y0, segments, t_end, _solver, scipy_method, rtol, atol_v, t_grid,
               max_steps, max_wall_time, progress, wall0):
    """scipy.integrate.solve_ivp on the same compiled RHS, restarted at every breakpoint."""
    from scipy.integrate import solve_ivp

    from hydrodrive.models.rhs import rhs

    args = system.args
    atol_s = np.where(system.weights > 0, atol_v, 1.0)
    y = y0.copy()
    ts_l, tr_l, ys_l = [np.zeros(1)], [np.zeros(1)], [y0[None, :].copy()]
    nfev = njev = nsteps = 0
    n_restart = -1
    for a, b, tref, restart in segments:
        n_restart += int(restart)
        if b - a <= 1e-14 * max(abs(a), 1.0):
            # a sliver before a breakpoint closer than the time resolution (a step at
            # t0 = 5e-324 s): nothing to integrate, the state carries over (solve_ivp hangs
            # (LSODA) or fails (Radau) on such a span)
            if t_grid is not None:
                t_eval = t_grid[(t_grid > a) & (t_grid <= b)]
                ts_l.append(t_eval)
                ys_l.append(np.repeat(y[None, :], t_eval.size, axis=0))
                tr_l.append(np.full(t_eval.shape, tref))
            continue

        def f(t, yy, _tref=tref):
            dy = np.empty(y0.size)
            rhs(t, _tref, yy, *args, dy)
            return dy

        sol = solve_ivp(f, (a, b), y, method=scipy_method, rtol=rtol, atol=atol_s,
                        dense_output=t_grid is not None)
        if not sol.success:
            raise _limit(f"scipy {scipy_method} failed: {sol.message}", a, t_end)
        nfev += sol.nfev
        njev += sol.njev
        nsteps += len(sol.t) - 1
        if t_grid is None:
            keep = sol.t > a
            ts_l.append(sol.t[keep])
            ys_l.append(sol.y.T[keep])
        else:
            t_eval = t_grid[(t_grid > a) & (t_grid <= b)]
            ts_l.append(t_eval)
            ys_l.append(sol.sol(t_eval).T.reshape(-1, y0.size))
        tr_l.append(np.full(ts_l[-1].shape, tref))
        y = sol.y[:, -1].copy()
        if nsteps > max_steps:
            raise _limit(f"step limit max_steps = {max_steps} reached", b, t_end)
        wall0 = _checkpoint(progress, b, t_end, wall0, max_wall_time)
    counts = (nsteps, nfev, 0, njev, n_restart, 0)
    return (np.concatenate(ts_l), np.concatenate(tr_l), np.concatenate(ys_l), counts,
            "reached t_end", wall0)

