"""Benchmark of the simulator on the paper's Table 3 cases (timing, not tests).

For each case of :data:`hydrodrive.paper.TABLE3_CASES` (square wave, sawtooth with
2.31 % of the spool travel in the underlap, sine inside a 20 % underlap) and each
variant:

========================  ============  ==========  =========
variant                   model         X factor    solver
========================  ============  ==========  =========
``generalised-exact``     generalised   exact       auto
``generalised-numerical`` generalised   numerical   auto
``fundamental``           fundamental   (none)      auto
``generalised-exact-scipy``  generalised  exact     scipy solve_ivp (LSODA by default)
``fundamental-scipy``     fundamental   (none)      scipy solve_ivp
========================  ============  ==========  =========

every variant is run once untimed (numba compilation or cache load, scipy import), then
``repeats`` times; each figure is the best of the runs. ``wall_s`` is
``Result.stats.wall_time`` (the integration only); ``call_s`` is the whole ``simulate()``
call (linking the system, integration, outputs, the Result). The final piston position is
compared with a reference of the same model and X method at ``rtol = 1e-11`` with the plain
compiled DOPRI5 (``solver="rk45"``), computed once per case, model and X method; a second
reference at ``rtol = 1e-10`` gives ``ref_uncertainty_m``, how far the reference itself can
be trusted.

Targets (docs/benchmarks.md): ≥ 2,000× real time on one core at ``rtol = 1e-6`` and the
final position within 1 µm of the reference, for every case and both models — the rows with
``target = True`` (the compiled runs with the exact X and the fundamental model; the
numerical-X rows and the scipy baseline are there for comparison). See :func:`meets_targets`.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable, Iterable

from hydrodrive.errors import ParameterError
from hydrodrive.paper import PAPER_RATIO, PAPER_TABLE3, TABLE3_CASES
from hydrodrive.timing import machine  # noqa: F401  (re-exported for the CLI)

TARGET_REALTIME = 2000.0
"""Target real-time factor t_end / wall [-] (docs/benchmarks.md)."""
TARGET_ERROR = 1e-6
"""Target error of the final position against the tight reference [m] (docs/benchmarks.md)."""
REF_RTOL = 1e-11
"""Relative tolerance of the reference runs [-]."""
REF_CHECK_RTOL = 1e-10
"""Relative tolerance of the second reference that bounds the reference's own error [-]."""
REF_SOLVER = "rk45"

# (variant, model, x_factor, solver is scipy, target row)
VARIANTS = (
    ("generalised-exact", "generalised", "exact", False, True),
    ("generalised-numerical", "generalised", "numerical", False, False),
    ("fundamental", "fundamental", "exact", False, True),
    ("generalised-exact-scipy", "generalised", "exact", True, False),
    ("fundamental-scipy", "fundamental", "exact", True, False),
)

ROW_KEYS = (
    "case", "figure", "variant", "model", "x_factor", "solver", "target", "t_end", "rtol",
    "repeats", "wall_s", "wall_median_s", "call_s", "cpu_s", "realtime_factor",
    "realtime_factor_call", "n_steps", "n_rhs", "n_rejected", "n_jac", "n_restarts",
    "stiff_switches", "us_per_step", "ns_per_rhs", "x_final_m", "x_ref_m", "err_final_m",
    "ref_uncertainty_m", "paper_s", "ratio_numerical_exact", "paper_ratio_numerical_exact",
    "ratio_scipy_compiled", "meets_realtime", "meets_error",
)
"""Keys of every row of :func:`table3`, in this order (None where not applicable)."""


def _case_factories(cases) -> list:
    known = {f().name: f for f in TABLE3_CASES}
    if cases is None:
        return [known[n] for n in known]
    if isinstance(cases, str):
        cases = [cases]
    out = []
    for c in cases:
        name = c if isinstance(c, str) else getattr(c, "name", c)
        if name not in known:
            raise ParameterError("cases", c, "must be one of " + ", ".join(known))
        if known[name] not in out:
            out.append(known[name])
    if not out:
        raise ParameterError("cases", cases, "must name at least one case")
    return out


def _run(case, model: str, x_factor: str, solver: str, rtol: float, scipy_method: str):
    from hydrodrive.simulation import simulate

    return simulate(case.drive, case.command, case.t_end, model=model, x_factor=x_factor,
                    rtol=rtol, solver=solver, scipy_method=scipy_method,
                    output_dt=case.output_dt)


def _timed(case, model, x_factor, solver, rtol, scipy_method, repeats):
    """Best-of-``repeats`` timings; returns (last Result, walls, calls, cpus)."""
    walls, calls, cpus = [], [], []
    res = None
    enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        for _ in range(repeats):
            c0 = time.thread_time()
            t0 = time.perf_counter()
            res = _run(case, model, x_factor, solver, rtol, scipy_method)
            calls.append(time.perf_counter() - t0)
            cpus.append(time.thread_time() - c0)
            walls.append(res.stats.wall_time)
    finally:
        if enabled:
            gc.enable()
    return res, walls, calls, cpus


def table3(
    *,
    repeats: int = 5,
    rtol: float = 1e-6,
    cases: Iterable[str] | str | None = None,
    include_scipy: bool = True,
    scipy_method: str = "LSODA",
    progress: Callable[[int, int, str], None] | None = None,
) -> list[dict]:
    """Time the paper's Table 3 cases for both models, beside the paper's seconds.

    Parameters
    ----------
    repeats : int
        Timed runs per variant (>= 1); each time is the best of them.
    rtol : float
        Relative tolerance of the timed runs [-] (atol = rtol in scaled units).
    cases : str, iterable of str or None
        Case names ("square", "sawtooth", "underlap-sine"); None = all three, in the
        paper's order.
    include_scipy : bool
        Add the scipy ``solve_ivp`` baseline rows (generalised exact X and fundamental).
    scipy_method : str
        ``solve_ivp`` method of the baseline (LSODA, Radau, BDF, RK45, DOP853).
    progress : callable or None
        ``progress(done, total, label)`` after every timed variant and reference.

    Returns
    -------
    list of dict
        One row per case and variant, keys :data:`ROW_KEYS` (times [s], positions and
        errors [m]; None where a figure does not apply, e.g. ``paper_s`` for the
        fundamental model).
    """
    from hydrodrive.simulation import SCIPY_METHODS

    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ParameterError("repeats", repeats, "must be an integer >= 1")
    if isinstance(rtol, bool) or not (isinstance(rtol, int | float) and math.isfinite(rtol)
                                      and 0.0 < rtol <= 0.1):
        raise ParameterError("rtol", rtol, "must be a number in (0, 0.1]")
    if scipy_method not in SCIPY_METHODS:
        raise ParameterError("scipy_method", scipy_method,
                             "must be one of " + ", ".join(SCIPY_METHODS))
    factories = _case_factories(cases)
    variants = [v for v in VARIANTS if include_scipy or not v[3]]
    n_refs = len({(m, xf) for _, m, xf, _, _ in variants})
    total = len(factories) * (len(variants) + n_refs)
    done = 0

    def tick(label: str) -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total, label)

    rows: list[dict] = []
    for factory in factories:
        case = factory()
        refs: dict[tuple[str, str], tuple[float, float]] = {}
        for _, model, xf, _, _ in variants:
            if (model, xf) in refs:
                continue
            x_ref = float(_run(case, model, xf, REF_SOLVER, REF_RTOL, scipy_method).x[-1])
            x_chk = float(_run(case, model, xf, REF_SOLVER, REF_CHECK_RTOL, scipy_method).x[-1])
            refs[(model, xf)] = (x_ref, abs(x_ref - x_chk))
            tick(f"{case.name}: reference {model}" + (f" ({xf} X)" if model == "generalised"
                                                      else ""))
        paper_num, paper_exact = PAPER_TABLE3.get(case.name, (None, None))
        case_rows: dict[str, dict] = {}
        for name, model, xf, is_scipy, target in variants:
            solver = "scipy" if is_scipy else "auto"
            _run(case, model, xf, solver, rtol, scipy_method)  # warm-up: compile / load cache
            res, walls, calls, cpus = _timed(case, model, xf, solver, rtol, scipy_method,
                                             repeats)
            st = res.stats
            wall = min(walls)
            x_ref, ref_unc = refs[(model, xf)]
            x_fin = float(res.x[-1])
            err = abs(x_fin - x_ref)
            paper_s = None
            if model == "generalised" and not is_scipy:
                paper_s = paper_exact if xf == "exact" else paper_num
            row = {
                "case": case.name,
                "figure": case.figure,
                "variant": name,
                "model": model,
                "x_factor": xf if model == "generalised" else None,
                "solver": st.solver,
                "target": target,
                "t_end": float(case.t_end),
                "rtol": float(rtol),
                "repeats": repeats,
                "wall_s": wall,
                "wall_median_s": sorted(walls)[len(walls) // 2],
                "call_s": min(calls),
                "cpu_s": min(cpus),
                "realtime_factor": case.t_end / wall if wall > 0 else math.inf,
                "realtime_factor_call": case.t_end / min(calls),
                "n_steps": st.n_steps,
                "n_rhs": st.n_rhs,
                "n_rejected": st.n_rejected,
                "n_jac": st.n_jac,
                "n_restarts": st.n_restarts,
                "stiff_switches": int(res.meta.get("stiff_switches", 0)),
                "us_per_step": wall / st.n_steps * 1e6 if st.n_steps else None,
                "ns_per_rhs": wall / st.n_rhs * 1e9 if st.n_rhs else None,
                "x_final_m": x_fin,
                "x_ref_m": x_ref,
                "err_final_m": err,
                "ref_uncertainty_m": ref_unc,
                "paper_s": paper_s,
                "ratio_numerical_exact": None,
                "paper_ratio_numerical_exact": None,
                "ratio_scipy_compiled": None,
                "meets_realtime": case.t_end / wall >= TARGET_REALTIME if wall > 0 else True,
                "meets_error": err <= TARGET_ERROR,
            }
            case_rows[name] = row
            rows.append(row)
            tick(f"{case.name}: {name}")
        ex = case_rows.get("generalised-exact")
        num = case_rows.get("generalised-numerical")
        if ex is not None and num is not None:
            ratio = num["wall_s"] / ex["wall_s"]
            paper_ratio = PAPER_RATIO.get(case.name)
            for r in (ex, num):
                r["ratio_numerical_exact"] = ratio
                r["paper_ratio_numerical_exact"] = paper_ratio
        for name, r in case_rows.items():
            if name.endswith("-scipy"):
                base = case_rows.get(name[: -len("-scipy")])
                if base is not None:
                    r["ratio_scipy_compiled"] = r["wall_s"] / base["wall_s"]
    return rows


def meets_targets(
    rows: list[dict], *, realtime: float = TARGET_REALTIME, error: float = TARGET_ERROR
) -> dict:
    """Check the targets (docs/benchmarks.md) on the rows of :func:`table3` with ``target = True``.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`table3`.
    realtime : float
        Minimum real-time factor t_end / wall_s [-].
    error : float
        Maximum |final position − reference| [m].

    Returns
    -------
    dict
        ``met`` (bool: every target row meets both), ``checked`` (how many target rows),
        ``misses`` (list of {case, variant, realtime_factor, err_final_m, missed: [...]}),
        ``min_realtime_factor``, ``max_err_final_m`` over the target rows, ``realtime`` and
        ``error`` (the thresholds); ``min_realtime_factor_call`` (t_end over the whole
        ``simulate()`` call, for information: the target is on the integration time) and
        ``call_met`` (whether that one reaches ``realtime`` too).
    """
    checked = [r for r in rows if r.get("target")]
    misses = []
    for r in checked:
        missed = []
        if not r["realtime_factor"] >= realtime:
            missed.append(f"real time {r['realtime_factor']:.0f}× < {realtime:.0f}×")
        if not r["err_final_m"] <= error:
            missed.append(f"final position error {r['err_final_m']:.2e} m > {error:.0e} m")
        if missed:
            misses.append({"case": r["case"], "variant": r["variant"],
                           "realtime_factor": r["realtime_factor"],
                           "err_final_m": r["err_final_m"], "missed": missed})
    call_min = min((r["realtime_factor_call"] for r in checked if "realtime_factor_call" in r),
                   default=None)
    return {
        "met": bool(checked) and not misses,
        "call_met": call_min is not None and call_min >= realtime,
        "checked": len(checked),
        "misses": misses,
        "min_realtime_factor": min((r["realtime_factor"] for r in checked), default=None),
        "min_realtime_factor_call": call_min,
        "max_err_final_m": max((r["err_final_m"] for r in checked), default=None),
        "realtime": realtime,
        "error": error,
    }


DENSE_SAMPLES = 20_001
"""Output samples of the dense run of :func:`dense` (Hopsan's grid on the 2-s cases)."""


def dense(*, repeats: int = 7, cases: Iterable[str] | str | None = None) -> list[dict]:
    """Cost of output on a fine grid: a 20,001-sample run against a step-only run.

    For each case (generalised model, exact X, and the fundamental model), the same run is
    timed storing every accepted step (``output_dt=None``) and on a grid of
    :data:`DENSE_SAMPLES` samples (``output_dt = t_end / 20,000``), which the compiled loop
    fills from DOPRI5's own order-4 interpolant (Hairer I, §II.6). The steps are the same,
    so the difference of the integration times (``Result.stats.wall_time``, best of
    ``repeats``), divided by the samples, is the cost of one output sample; the whole
    ``simulate()`` call (outputs, Result) is given too.

    Returns
    -------
    list of dict
        One row per case and model: ``wall_steps_s``, ``wall_grid_s``, ``call_steps_s``,
        ``call_grid_s``, ``n_steps``, ``samples``, ``ns_per_sample`` (integration) and
        ``ns_per_sample_call`` (whole call).
    """
    from hydrodrive.simulation import simulate

    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ParameterError("repeats", repeats, "must be an integer >= 1")
    rows = []
    for factory in _case_factories(cases):
        case = factory()
        dt = case.t_end / (DENSE_SAMPLES - 1)
        for model in ("generalised", "fundamental"):
            def run(output_dt, _case=case, _model=model):
                return simulate(_case.drive, _case.command, _case.t_end, model=_model,
                                output_dt=output_dt)

            res = {}
            for output_dt in (None, dt):   # warm-up: compile / load the cache
                run(output_dt)
            best = {None: [math.inf, math.inf], dt: [math.inf, math.inf]}
            for _ in range(repeats):      # alternate the two runs, best of each
                for output_dt in (None, dt):
                    gc.collect()
                    t0 = time.perf_counter()
                    r = run(output_dt)
                    call = time.perf_counter() - t0
                    b = best[output_dt]
                    b[0] = min(b[0], r.stats.wall_time)
                    b[1] = min(b[1], call)
                    res[output_dt] = r
            n = res[dt].t.size
            assert res[dt].stats.n_steps == res[None].stats.n_steps
            rows.append({
                "case": case.name, "model": model, "samples": n,
                "n_steps": res[None].stats.n_steps,
                "wall_steps_s": best[None][0], "wall_grid_s": best[dt][0],
                "call_steps_s": best[None][1], "call_grid_s": best[dt][1],
                "ns_per_sample": (best[dt][0] - best[None][0]) / (n - 1) * 1e9,
                "ns_per_sample_call": (best[dt][1] - best[None][1]) / (n - 1) * 1e9,
            })
    return rows
