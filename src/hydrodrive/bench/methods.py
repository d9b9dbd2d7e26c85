"""Which explicit (or Rosenbrock) pair integrates the drive fastest at equal accuracy.

For each case (the paper's Table 3 cases on the generalised model, and "the Hopsan rig":
the 2-s square wave on the fundamental model started at 35/35 bar) and each method, a
work-precision sweep over rtol (atol = rtol·scales, as ``simulate()`` does):

* the pairs of :mod:`hydrodrive.bench.tableaus` in the one generic loop of
  :mod:`hydrodrive.bench.stepper` (``dopri5`` there is the fair baseline);
* ``<pair>-unrolled``: the same loop written out per pair with its coefficients inlined
  (:mod:`hydrodrive.bench.unrolled`), as the production DOPRI5 is written, compared with
  the production DOPRI5 ("today's DOPRI5");
* ``dopri5-production``: the production loop (:mod:`hydrodrive.integrate.loop`, plain
  DOPRI5), to show that the generic loop is representative;
* ``rosenbrock``: the production loop's Rosenbrock 2(3) pair, at loose tolerances too.

Accuracy of a run: at every accepted step the state is compared with a tight reference
(the production DOPRI5 at ``REF_RTOL``, whose order-4 dense output is evaluated at exactly
the run's step times, so no interpolation error of the run enters), giving the final
position error and the RMS errors of v, p1 and p2 over the run's steps; ``error`` is the
largest of the four, each divided by its scale (stroke, stroke/0.1 s, supply pressure).
The accuracy to match is that of the production DOPRI5 at the default rtol 1e-6; each
method's wall time (and RHS evaluations) at that accuracy is read off its work-precision
curve (:func:`at_accuracy`: where it crosses that accuracy for the last time, log-log
interpolation between the two runs around the crossing). Wall time
is the compiled call only, best of ``repeats``, methods and tolerances alternated.

Stability (the "why"): the eigenvalue of largest modulus of the finite-difference Jacobian
at a sample of the matched-accuracy run's steps gives h·|λ| and its damping; each pair's
stability boundary along that ray and on the imaginary axis
(:meth:`hydrodrive.bench.tableaus.Tableau.stability_boundary`) divided by its RHS
evaluations per step is how far one evaluation can advance a stability-limited run.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable, Iterable

import numpy as np

from hydrodrive.errors import ParameterError
from hydrodrive.timing import load1

#: rtol of the reference [-]
REF_RTOL = 1e-12
#: rtol of the production DOPRI5 whose accuracy the methods must match [-]
TARGET_RTOL = 1e-6
#: speed-up over DOPRI5 at equal accuracy asked for by the issue [-]
GOAL = 1.5
#: sweep of the explicit pairs: rtol = 10^-3 .. 10^-10 in half decades [-]
RTOLS = tuple(10.0 ** (-k / 2) for k in range(6, 21))
#: sweep of the Rosenbrock pair (the production loop clips nothing; simulate() allows 1e-3)
RTOLS_ROSENBROCK = tuple(10.0 ** (-k / 2) for k in range(4, 17))
CASES = ("square", "sawtooth", "underlap-sine", "hopsan-rig")
EXPLICIT = ("dopri5", "tsit5", "bs5", "vern6", "vern7", "dop853")
UNROLLED = tuple(f"{m}-unrolled" for m in EXPLICIT)
METHODS = EXPLICIT + UNROLLED + ("dopri5-production", "rosenbrock")
#: the rig's initial chamber pressures [Pa] (examples/start_35bar.toml)
RIG_P0 = 35e5


def _case(name: str):
    """(system, y0, seg, t_end, model) of case ``name``."""
    from hydrodrive.models.system import build
    from hydrodrive.paper import TABLE3_CASES
    from hydrodrive.simulation import _segments

    makers = {m().name: m for m in TABLE3_CASES}
    if name == "hopsan-rig":
        c, model, initial = makers["square"](), "fundamental", {"p1": RIG_P0, "p2": RIG_P0}
    else:
        c, model, initial = makers[name](), "generalised", None
    system = build(c.drive, c.command, model=model)
    y0 = system.initial_state(None, initial)
    return system, y0, _segments(system, c.t_end), c.t_end, model


def _production(system, y0, seg, rtol, method, grid=None, cap=400_000):
    """The production loop on preallocated buffers; (status, ts, trefs, ys, counters, wall)."""
    from hydrodrive import integrate as I
    from hydrodrive.integrate.loop import STIFF_H

    kern = I.bind(system.rhs)
    y = np.array(y0, dtype=np.float64)
    n = y.shape[0]
    store = grid is None
    grid = np.empty(0) if store else grid
    cap = cap if store else grid.shape[0] + 1
    ts, trefs, ys = np.empty(cap), np.empty(cap), np.empty((cap, n))
    ts[0], trefs[0], ys[0] = seg[0, 0], seg[0, 0], y
    st, cnt = I.new_state()
    st[0]["nstore"] = 1
    f0 = np.empty(n)
    atol = rtol * system.scales
    t0 = time.perf_counter()
    status = kern(system.args, y, f0, seg, grid, ts, trefs, ys, store, I.METHODS[method],
                  STIFF_H, float(rtol), atol, system.weights, 2_000_000, np.inf, 2 ** 62, st,
                  cnt)
    wall = time.perf_counter() - t0
    k = int(st[0]["nstore"])
    c = cnt[0]
    counters = np.array([c["steps"], c["rejected"], c["rhs"], k], dtype=np.int64)
    return int(status), ts[:k], trefs[:k], ys[:k], counters, wall


def _runner(method: str):
    """``run(system, y0, seg, rtol) -> (status, ts, trefs, ys, counters, wall)``."""
    if method == "dopri5-production":
        return lambda s, y0, seg, rtol: _production(s, y0, seg, rtol, "rk45")
    if method == "rosenbrock":
        return lambda s, y0, seg, rtol: _production(s, y0, seg, rtol, "rosenbrock")
    from hydrodrive.bench import stepper, unrolled
    from hydrodrive.bench.tableaus import TABLEAUS

    name, _, kind = method.partition("-")
    tb = TABLEAUS[name]()
    loop = unrolled.run if kind == "unrolled" else stepper.run
    return lambda s, y0, seg, rtol: loop(s.rhs, s.args, y0, seg, tb, rtol=rtol,
                                         atol=rtol * s.scales, weights=s.weights)


def _outputs(system, ts, trefs, ys) -> dict:
    cols = system.outputs_many(ts, trefs, ys)
    return {k: cols[:, system.outputs.index(k)] for k in ("x", "v", "p1", "p2")}


def accuracy(system, y0, seg, ts, trefs, ys) -> dict:
    """Errors of a run against the reference at its own step times.

    Returns final-position error [m], RMS errors of v [m/s], p1 and p2 [Pa] over the steps,
    and ``error`` [-], the largest of them divided by stroke, stroke/0.1 s and supply
    pressure.
    """
    status, _, rtr, rys, _, _ = _production(system, y0, seg, REF_RTOL, "rk45", grid=ts[1:])
    if status != 0:
        raise RuntimeError(f"reference run failed with status {status}")
    got = _outputs(system, ts[1:], trefs[1:], ys[1:])
    ref = _outputs(system, ts[1:], rtr[1:], rys[1:])
    d = system.drive
    stroke, ps = d.cylinder.stroke, d.supply.ps
    out = {"x_final_err_m": float(abs(got["x"][-1] - ref["x"][-1]))}
    for k in ("v", "p1", "p2"):
        out[f"{k}_rms_err"] = float(np.sqrt(np.mean((got[k] - ref[k]) ** 2)))
    out["error"] = max(out["x_final_err_m"] / stroke, out["v_rms_err"] / (stroke / 0.1),
                       out["p1_rms_err"] / ps, out["p2_rms_err"] / ps)
    return out


def hlambda(system, ts, trefs, ys, samples: int = 120) -> dict:
    """h·|λ_max| [-] at a sample of the run's steps (λ_max: eigenvalue of largest modulus of
    the forward-difference Jacobian at the step's start); median, 95th percentile, and the
    median damping ratio −Re λ/|λ| [-] and |λ| [1/s] of that eigenvalue."""
    rhs, args, w = system.rhs, system.args, system.weights
    h = np.diff(ts)
    # step k (ts[k] -> ts[k+1]) inside one segment, neither its first (from the starting-step
    # estimate; its start was stored by the segment before) nor its last (cut short at t_b)
    same = trefs[1:] == trefs[:-1]
    idx = np.nonzero(same[:-1] & same[1:])[0]
    if idx.size == 0:
        return {"hl_median": math.nan, "hl_p95": math.nan, "zeta": math.nan,
                "lam_abs": math.nan}
    idx = idx[np.linspace(0, idx.size - 1, min(samples, idx.size)).astype(int)]
    n = ys.shape[1]
    f0, f1 = np.empty(n), np.empty(n)
    hl, zeta, lam = [], [], []
    for k in idx:
        t, tr, y = ts[k], trefs[k + 1], ys[k].copy()
        rhs(t, tr, y, args, f0)
        jac = np.zeros((n, n))
        for j in range(n):
            if w[j] > 0:
                dj = 1.49e-8 * max(abs(y[j]), system.scales[j] * 1e-6)
                yy = y.copy()
                yy[j] += dj
                rhs(t, tr, yy, args, f1)
                jac[:, j] = (f1 - f0) / dj
        ev = np.linalg.eigvals(jac)
        lm = ev[np.argmax(np.abs(ev))]
        hl.append(h[k] * abs(lm))
        zeta.append(-lm.real / abs(lm) if abs(lm) > 0 else math.nan)
        lam.append(abs(lm))
    return {"hl_median": float(np.median(hl)), "hl_p95": float(np.percentile(hl, 95)),
            "zeta": float(np.median(zeta)), "lam_abs": float(np.median(lam))}


def at_accuracy(errors, values, target: float) -> tuple[float, bool]:
    """``values`` (wall time, RHS count, rtol) at error ``target`` on a work-precision sweep.

    ``errors`` and ``values`` are ordered from the loosest tolerance to the tightest. The
    target is taken where the curve crosses it for the last time (from there on every
    tighter run is at least as accurate), interpolating log(value) linearly in log(error)
    between the two runs around that crossing. Returns (value, extrapolated): extrapolated
    is True when no run of the sweep is below (or none above) the target, and the value
    then comes from the line through the two runs nearest to it.
    """
    e = np.asarray(errors, float)
    v = np.asarray(values, float)
    ok = (e > 0) & np.isfinite(e) & (v > 0)
    e, v = e[ok], v[ok]
    if e.size < 2:
        return math.nan, True
    above = np.nonzero(e > target)[0]
    j = int(above[-1]) if above.size else -1
    extrapolated = j < 0 or j == e.size - 1
    i0 = 0 if j < 0 else (e.size - 2 if extrapolated else j)
    le0, le1 = math.log(e[i0]), math.log(e[i0 + 1])
    if le0 == le1:
        return float(v[i0 + 1]), extrapolated
    w = (math.log(target) - le0) / (le1 - le0)
    return float(math.exp((1 - w) * math.log(v[i0]) + w * math.log(v[i0 + 1]))), extrapolated


def _check(cases, methods, repeats):
    for c in cases:
        if c not in CASES:
            raise ParameterError("--case", c, "must be one of " + ", ".join(CASES))
    for m in methods:
        if m not in METHODS:
            raise ParameterError("--method", m, "must be one of " + ", ".join(METHODS))
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ParameterError("--repeats", repeats, "must be an integer >= 1")


def sweep(case: str, methods: Iterable[str] = METHODS, repeats: int = 5,
          rtols: Iterable[float] = RTOLS, rtols_rosenbrock: Iterable[float] = RTOLS_ROSENBROCK,
          progress: Callable[[str], None] | None = None) -> dict:
    """The work-precision sweep of one case: per method, per rtol, errors, RHS evaluations,
    steps and the best wall time [s]."""
    system, y0, seg, t_end, model = _case(case)
    # the baseline (generic-loop dopri5) and the production run that sets the target
    # accuracy are always measured
    methods = [m for m in ("dopri5",) if m not in methods] + list(methods)
    if "dopri5-production" not in methods:
        methods.append("dopri5-production")
    rtols = sorted(set(rtols) | {TARGET_RTOL}, reverse=True)
    points = {}
    for m in methods:
        run = _runner_cached(m)
        run(system, y0, seg, 1e-3)  # compile or load from cache, untimed
        for rt in (rtols_rosenbrock if m == "rosenbrock" else rtols):
            st, ts, trefs, ys, cnt, wall = run(system, y0, seg, rt)
            if st != 0:
                continue
            p = {"rtol": rt, "steps": int(cnt[0]), "rejected": int(cnt[1]),
                 "rhs": int(cnt[2]), "wall_s": [wall]}
            p.update(accuracy(system, y0, seg, ts, trefs, ys))
            points[(m, rt)] = p
        if progress:
            progress(f"{case}: {m} errors")
    keys = list(points)
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for r in range(repeats):
            for m, rt in keys:  # methods and tolerances alternated within every round
                points[(m, rt)]["wall_s"].append(_runner_cached(m)(system, y0, seg, rt)[-1])
            if progress:
                progress(f"{case}: timing round {r + 1}/{repeats}")
    finally:
        if gc_was:
            gc.enable()
    for p in points.values():
        p["wall_s"] = min(p["wall_s"][1:]) if len(p["wall_s"]) > 1 else p["wall_s"][0]
    return {"case": case, "model": model, "t_end": t_end, "system": system, "y0": y0,
            "seg": seg, "points": points, "methods": methods}


_RUNNERS: dict = {}


def _runner_cached(method: str):
    r = _RUNNERS.get(method)
    if r is None:
        r = _RUNNERS[method] = _runner(method)
    return r


def summarise(sw: dict) -> list[dict]:
    """One row per method of a sweep: wall time and RHS evaluations at the accuracy of the
    production DOPRI5 at rtol 1e-6, the speed-up over the like-for-like DOPRI5 (generic
    loop: the generic dopri5; written-out and production loops: the production DOPRI5), the
    stability figures."""
    from hydrodrive.bench.tableaus import TABLEAUS

    pts = sw["points"]
    target = pts[("dopri5-production", TARGET_RTOL)]
    e_star = target["error"]
    rows = []
    for m in sw["methods"]:
        mine = sorted((p for (mm, _), p in pts.items() if mm == m), key=lambda p: -p["rtol"])
        if not mine:
            continue
        errs = [p["error"] for p in mine]
        wall, extra = at_accuracy(errs, [p["wall_s"] for p in mine], e_star)
        rhs, _ = at_accuracy(errs, [p["rhs"] for p in mine], e_star)
        rt, _ = at_accuracy(errs, [p["rtol"] for p in mine], e_star)
        near = min(mine, key=lambda p: abs(math.log(p["error"] / e_star))
                   if p["error"] > 0 else math.inf)
        row = {"case": sw["case"], "model": sw["model"], "method": m, "target_error": e_star,
               "wall_ms": wall * 1e3, "rhs": rhs, "rtol_needed": rt, "extrapolated": extra,
               "near_rtol": near["rtol"], "near_steps": near["steps"],
               "near_rhs": near["rhs"], "near_error": near["error"],
               "near_wall_ms": near["wall_s"] * 1e3}
        _, ts, trefs, ys, _, _ = _runner_cached(m)(sw["system"], sw["y0"], sw["seg"],
                                                   near["rtol"])
        row.update(hlambda(sw["system"], ts, trefs, ys))
        name = m.partition("-")[0]
        if name in TABLEAUS:
            tb = TABLEAUS[name]()
            angle = math.pi - math.acos(min(1.0, max(0.0, row["zeta"])))
            row["evals_per_step"] = tb.evals_per_step
            row["imag_interval"] = tb.stability_boundary()
            row["ray_boundary"] = tb.stability_boundary(angle)
            row["reach_per_eval"] = row["ray_boundary"] / tb.evals_per_step
        else:
            row.update(evals_per_step=math.nan, imag_interval=math.inf,
                       ray_boundary=math.inf, reach_per_eval=math.nan)
        rows.append(row)
    by = {r["method"]: r for r in rows}
    generic, prod = by.get("dopri5"), by["dopri5-production"]
    for r in rows:
        # the like-for-like baseline: the generic loop's dopri5 for the generic loop, the
        # production DOPRI5 ("today's") for the written-out loops and the production loop
        base = generic if r["method"] in EXPLICIT else prod
        r["baseline"] = base["method"] if base is not None else None
        r["speedup"] = base["wall_ms"] / r["wall_ms"] if base is not None else math.nan
        r["speedup_vs_production"] = prod["wall_ms"] / r["wall_ms"]
        r["rhs_ratio"] = r["rhs"] / prod["rhs"]
        r["goal_met"] = bool(r["speedup"] >= GOAL)
    return rows


def run(cases: Iterable[str] | None = None, methods: Iterable[str] | None = None,
        repeats: int = 5, rtols: Iterable[float] = RTOLS,
        rtols_rosenbrock: Iterable[float] = RTOLS_ROSENBROCK,
        progress: Callable[[str], None] | None = None) -> dict:
    """The whole benchmark: ``{"rows": [...], "reference_check": [...], "load_average":
    (before, after), "sweeps": {case: [points]}}``.

    ``reference_check``: per case, the error (same measure) of DOP853 at rtol 1e-12 in the
    generic loop against the reference, which bounds the reference's own error.
    """
    cases = list(cases or CASES)
    methods = list(methods or METHODS)
    _check(cases, methods, repeats)
    load0 = load1()
    rows, checks, sweeps = [], [], {}
    for c in cases:
        sw = sweep(c, methods, repeats, rtols, rtols_rosenbrock, progress)
        rows += summarise(sw)
        st, ts, trefs, ys, _, _ = _runner_cached("dop853")(sw["system"], sw["y0"], sw["seg"],
                                                           1e-12)
        acc = accuracy(sw["system"], sw["y0"], sw["seg"], ts, trefs, ys)
        checks.append({"case": c, "dop853_1e-12_error": acc["error"],
                       "target_error": rows[-1]["target_error"]})
        sweeps[c] = [{"method": m, **{k: v for k, v in p.items()}}
                     for (m, _), p in sw["points"].items()]
    load_end = load1()
    return {"rows": rows, "reference_check": checks, "load_average": (load0, load_end),
            "sweeps": sweeps}
