"""The numbers behind the report: every table and figure of the paper, recomputed now.

Each ``compute_*`` function goes through the public API only (``hydrodrive.xfactor``,
``hydrodrive.simulation.simulate`` on the cases of :mod:`hydrodrive.paper`, the timing
helpers of :mod:`hydrodrive.timing`) and returns a dict with two parts:

``numbers``
    Plain JSON-able numbers (SI unless the key names another unit), written to
    ``report.json`` and quoted in the captions.
``series``
    numpy arrays for the figure (not written to JSON).

Nothing here draws or writes files.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from hydrodrive import paper as cases

__all__ = [
    "FIG_OUTPUT_DT",
    "STEADY_WINDOW",
    "TARGET_VELOCITY",
    "compute_fig10",
    "compute_fig11",
    "compute_fig14_15",
    "compute_fig16_18",
    "compute_table1",
    "compute_table2",
    "compute_table3",
    "preset_summary",
    "run_case",
    "steady_velocity",
    "velocity_90_volts",
]

TARGET_VELOCITY = cases.TARGET_VELOCITY
"""Steady extending velocity of the paper's Figs 14-15 test [m/s]."""
STEADY_WINDOW = (0.55, 1.05)
"""Window [s] over which the steady velocity is averaged: the second half of the 1 s valve
step of :func:`hydrodrive.reproduce.cases.velocity_90` (on at 0.05 s, off at 1.05 s)."""
VOLTS_DECIMALS = 4
"""The tuned valve voltage is rounded to 0.1 mV (a settable value, not a float artefact)."""
CREEP_WINDOW = (3.0, 3.5)
"""Window [s] after the step of the 90 mm/s test (valve back at null) over which the creep
velocity is averaged: the spool's null is not the hydraulic null (docs/xfactor.md). It ends
the 3.5 s run, 1.95 s after the valve closed: by then the creep has settled in both models
(the fundamental model needs ~1 s; :data:`CREEP_EARLY_WINDOW` shows it still settling)."""
CREEP_EARLY_WINDOW = (1.3, 1.5)
"""An earlier creep window [s], 0.25-0.45 s after the valve closed (still settling)."""
X_METHODS = ("numerical", "quartic", "quartic-polished", "exact")
"""The generalised model's X methods simulated and timed side by side: the paper's
reference (numerical eq 25), the paper's analytical route (Ferrari + eq 48) in float64 and
without its rounding (Newton-polished), and the exact closed form."""
FIG_OUTPUT_DT = 5e-4
"""Output interval [s] of the 2 s runs of Figs 14-18 (a common grid, so that the numerical-X
and exact-X runs can be compared sample by sample)."""
FIG10_OUTPUT_DT = 2e-5
"""Output interval [s] of the Fig 10 run (0.035 s long)."""


def run_case(case: cases.Case, model: str, x_factor: str = "exact",
             output_dt: float | None = None):
    """``simulate()`` one case of the paper with the report's settings (rtol = 1e-6)."""
    from hydrodrive.simulation import simulate

    dt = output_dt if output_dt is not None else (case.output_dt or FIG_OUTPUT_DT)
    return simulate(case.drive, case.command, case.t_end, model=model, x_factor=x_factor,
                    output_dt=dt)


def steady_velocity(result, window: tuple[float, float] = STEADY_WINDOW) -> float:
    """Mean piston velocity [m/s] of `result` over the samples with t in `window` [s]."""
    t = np.asarray(result.t)
    sel = (t >= window[0]) & (t <= window[1])
    if not np.any(sel):
        raise ValueError(f"no samples in the window {window} s")
    return float(np.mean(np.asarray(result.v)[sel]))


def _steady(result, name: str, window: tuple[float, float] = STEADY_WINDOW) -> float:
    t = np.asarray(result.t)
    sel = (t >= window[0]) & (t <= window[1])
    return float(np.mean(np.asarray(getattr(result, name))[sel]))


def velocity_90_volts(target: float = TARGET_VELOCITY, *, model: str = "generalised",
                      output_dt: float = 1e-3) -> dict:
    """The valve step [V] whose steady extending velocity is `target` [m/s] (brentq).

    The steady velocity is :func:`steady_velocity` of the simulated
    :func:`~hydrodrive.reproduce.cases.velocity_90` case. Returns ``volts`` (rounded to
    :data:`VOLTS_DECIMALS`), ``volts_unrounded``, ``evaluations`` (simulations run) and
    ``bracket`` [V].
    """
    from scipy.optimize import brentq

    n = 0

    def f(volts: float) -> float:
        nonlocal n
        n += 1
        res = run_case(cases.velocity_90(volts=volts), model, output_dt=output_dt)
        return steady_velocity(res) - target

    lo, hi = 2.0, 6.0  # 20 % and 60 % of the spool stroke; more reaches the end stop
    root = brentq(f, lo, hi, xtol=1e-7, rtol=1e-10)
    return {"volts": round(float(root), VOLTS_DECIMALS), "volts_unrounded": float(root),
            "evaluations": n, "bracket": [lo, hi]}


# ------------------------------------------------------------------------------ tables
def compute_table1() -> dict:
    """Table 1 (X against xs, every method, the paper's fsolve values beside), with the
    quartic's error split into its rounding (float64 vs polished) and its root choice
    (polished vs exact)."""
    from hydrodrive.xfactor import paper, table1

    rows = table1()
    worst = max(r["rel_err_exact"] for r in rows)
    disagree = [r["xs_mm"] for r in rows if r["paper_root"] != r["exact_root"]]

    def rel(a: str, b: str) -> list[float]:
        return [abs(r[a] - r[b]) / r[b] for r in rows]

    q_err, rnd, choice = (rel("X_quartic", "X_exact"), rel("X_quartic", "X_quartic-polished"),
                          rel("X_quartic-polished", "X_exact"))
    i_rnd = int(np.argmax(rnd))
    return {"rows": rows, "numbers": {
        "gamma": paper.GAMMA, "underlap_m": paper.UNDERLAP,
        "max_rel_err_exact_vs_paper": worst,
        "paper_fsolve_rtol": paper.TABLE1_RTOL,
        "max_rel_err_quartic_eq48_vs_exact": max(q_err),
        "max_rel_rounding_quartic": rnd[i_rnd],
        "max_abs_rounding_quartic": abs(rows[i_rnd]["X_quartic"]
                                        - rows[i_rnd]["X_quartic-polished"]),
        "xs_mm_max_rounding_quartic": rows[i_rnd]["xs_mm"],
        "max_rel_root_choice_quartic": max(choice),
        "xs_mm_where_paper_root_differs_from_exact_switch": disagree,
    }}


def compute_table2() -> dict:
    """Table 2 (root shares against γ): the paper, eq 48 and the exact 1/(1+√γ)."""
    from hydrodrive.xfactor import table2

    rows = table2()
    return {"rows": rows, "numbers": {
        "max_abs_diff_paper_vs_exact_share_x4": max(
            abs(r["paper_share_x4"] - r["exact_share_x4"]) for r in rows),
        "max_abs_diff_eq48_vs_exact_share_x4": max(
            abs(r["eq48_share_x4"] - r["exact_share_x4"]) for r in rows),
    }}


def _variants() -> list[tuple[str, str, str]]:
    """(variant, model, X method) of the report's Table 3, in column order."""
    return [*((f"generalised-{m}", "generalised", m) for m in X_METHODS),
            ("fundamental", "fundamental", "exact")]


def compute_table3(repeats: int, progress: Callable[[int, int, str], None] | None = None
                   ) -> dict:
    """Table 3 timed now: every X method of the generalised model and the fundamental model.

    Each variant is run once untimed (compilation or cache load), then ``repeats`` times;
    the integration time ``Result.stats.wall_time`` is reported as best, median and worst
    of the runs, and their spread worst/best says how noisy the machine was.
    """
    from hydrodrive.simulation import simulate
    from hydrodrive.timing import best_of, machine

    variants = _variants()
    total = len(cases.TABLE3_CASES) * len(variants)
    rows, summary = [], []
    done = 0
    for factory in cases.TABLE3_CASES:
        case = factory()
        by: dict[str, dict] = {}
        for name, model, xf in variants:
            def run(model=model, xf=xf, case=case):
                return simulate(case.drive, case.command, case.t_end, model=model,
                                x_factor=xf, output_dt=case.output_dt)

            res = run()  # warm-up: compile or load the cache
            t = best_of(lambda run=run: run().stats.wall_time, repeats)
            row = {"case": case.name, "variant": name, "model": model,
                   "x_factor": xf if model == "generalised" else None,
                   "solver": res.stats.solver, "t_end": float(case.t_end),
                   "repeats": repeats, "wall_s": t.best, "wall_median_s": t.median,
                   "wall_worst_s": t.worst, "spread": t.spread,
                   "realtime_factor": case.t_end / t.best if t.best > 0 else math.inf,
                   "n_steps": res.stats.n_steps, "n_rejected": res.stats.n_rejected,
                   "x_final_m": float(res.x[-1])}
            by[name] = row
            rows.append(row)
            done += 1
            if progress is not None:
                progress(done, total, f"{case.name}: {name}")
        pn, pa = cases.PAPER_TABLE3[case.name]
        g = {m: by[f"generalised-{m}"] for m in X_METHODS}
        summary.append({
            "case": case.name,
            "paper_numerical_s": pn, "paper_analytical_s": pa,
            "paper_ratio_numerical_analytical": cases.PAPER_RATIO[case.name],
            **{f"{m}_s": g[m]["wall_s"] for m in X_METHODS},
            "fundamental_s": by["fundamental"]["wall_s"],
            "ratio_numerical_quartic": g["numerical"]["wall_s"] / g["quartic"]["wall_s"],
            "ratio_numerical_exact": g["numerical"]["wall_s"] / g["exact"]["wall_s"],
            "ratio_quartic_exact": g["quartic"]["wall_s"] / g["exact"]["wall_s"],
            "max_spread": max(r["spread"] for r in by.values()),
            "steps": "/".join(str(by[v]["n_steps"]) for v, _, _ in variants),
        })
    spreads = [r["spread"] for r in rows]
    return {"rows": rows, "summary": summary, "machine": machine(),
            "numbers": {"repeats": repeats, "rtol": 1e-6, "variants": [v for v, _, _ in variants],
                        "min_spread": min(spreads), "max_spread": max(spreads),
                        "median_spread": float(np.median(spreads))}}


# ----------------------------------------------------------------------------- figures
def _crossings(t: np.ndarray, xs: np.ndarray, level: float) -> float:
    """First time the (increasing) spool passes `level` [m], linearly interpolated."""
    idx = np.nonzero((xs[:-1] < level) & (xs[1:] >= level))[0]
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    return float(t[i] + (level - xs[i]) * (t[i + 1] - t[i]) / (xs[i + 1] - xs[i]))


def compute_fig10() -> dict:
    """Fig 10: P1, P2, PLE while the spool crosses the underlap at constant speed, 70 bar.

    Both models on :func:`~hydrodrive.reproduce.cases.null_crossing`, and the quasi-static
    P1, P2 of eqs 21-22 with PLE = 0 and the exact X(xs).
    """
    from hydrodrive.xfactor import x_factor
    from hydrodrive.xfactor.tables import port_openings

    case = cases.null_crossing()
    d = case.drive
    g, ps, pt, u = d.gamma, d.supply.ps, d.supply.pt, d.ports.underlap
    res = {m: run_case(case, m, output_dt=FIG10_OUTPUT_DT) for m in ("generalised",
                                                                      "fundamental")}
    r = res["generalised"]
    i0 = int(np.argmin(r.xs))  # from here on the spool moves up through the underlap
    seg = {m: slice(int(np.argmin(rr.xs)), None) for m, rr in res.items()}
    xs_seg = r.xs[i0:]
    t_lo, t_hi = _crossings(r.t[i0:], xs_seg, -u), _crossings(r.t[i0:], xs_seg, u)
    speed = 2.0 * u / (t_hi - t_lo)
    xs_qs = np.linspace(float(xs_seg.min()), float(xs_seg.max()), 801)
    av1, av2 = port_openings(xs_qs, u)
    X_qs = x_factor(av1, av2, g, "exact")
    k = (ps - pt) / (1.0 + g ** 3)
    p1_qs, p2_qs = pt + X_qs * k, pt + X_qs * g * k
    numbers: dict = {
        "ps_bar": ps / 1e5, "gamma": g, "underlap_um": u * 1e6,
        "spool_speed_mm_s": speed * 1e3,
        "crossing_time_ms": (t_hi - t_lo) * 1e3,
        "quasi_static_p1_bar_at_minus_u": (pt + g * g * k) / 1e5,
        "quasi_static_p1_bar_at_plus_u": (pt + k) / 1e5,
        "quasi_static_p2_bar_at_minus_u": (pt + g ** 3 * k) / 1e5,
        "quasi_static_p2_bar_at_plus_u": (pt + g * k) / 1e5,
        "gamma_squared": g * g,
    }
    for m, rr in res.items():
        s = seg[m]
        xs, p1, p2 = rr.xs[s], rr.p1[s], rr.p2[s]
        inside = np.abs(xs) < u
        p1_at = np.interp([-u, u], xs, p1)
        p2_at = np.interp([-u, u], xs, p2)
        q1 = pt + x_factor(*port_openings(xs[inside], u), g, "exact") * k
        numbers[m] = {
            "p1_bar_at_minus_u": float(p1_at[0]) / 1e5,
            "p1_bar_at_plus_u": float(p1_at[1]) / 1e5,
            "p2_bar_at_minus_u": float(p2_at[0]) / 1e5,
            "p2_bar_at_plus_u": float(p2_at[1]) / 1e5,
            "p1_jump_ratio": float(p1_at[0] / p1_at[1]),
            "max_abs_p1_minus_quasi_static_bar_inside": float(np.max(np.abs(p1[inside] - q1)))
            / 1e5,
            "max_abs_ple_bar_inside": float(np.max(np.abs(rr.ple[s][inside]))) / 1e5,
        }
    return {"case": case, "numbers": numbers, "series": {
        "results": res, "seg": seg, "xs_qs": xs_qs, "p1_qs": p1_qs, "p2_qs": p2_qs,
        "X_qs": X_qs, "underlap": u}}


def compute_fig11() -> dict:
    """Fig 11: the four quartic roots across the underlap (real parts), the physical X, and
    the eq 48 band sampled densely (where the paper's rule takes the wrong root)."""
    from hydrodrive.xfactor import fig11_data, paper

    d = fig11_data()
    lo, hi = sorted((float(d["s_star"]), float(d["s_eq48"])))
    in_band = (d["s"] >= lo) & (d["s"] < hi)
    rnd = np.abs(d["X_quartic"] - d["X_quartic_polished"])
    i_rnd = int(np.argmax(rnd))
    band_err = np.abs(d["band_X_quartic_polished"] - d["band_X_exact"])
    i_band = int(np.argmax(band_err))
    grid_err = np.abs(d["X_quartic"] - d["X_exact"])
    i_grid = int(np.argmax(grid_err))
    return {"numbers": {
        "gamma": paper.GAMMA, "underlap_um": paper.UNDERLAP * 1e6, "points": int(d["s"].size),
        "band_points": int(d["band_s"].size), "grid_points_in_band": int(np.sum(in_band)),
        "s_star": float(d["s_star"]), "s_eq48": float(d["s_eq48"]),
        "xs_star_um": float(d["s_star"]) * paper.UNDERLAP * 1e6,
        "xs_eq48_um": float(d["s_eq48"]) * paper.UNDERLAP * 1e6,
        "band_width_share_of_underlap": (hi - lo) / 2.0,
        "max_abs_numerical_minus_exact": float(np.max(np.abs(d["X_numerical"] - d["X_exact"]))),
        "max_abs_quartic_eq48_minus_exact_on_grid": float(grid_err[i_grid]),
        "s_max_quartic_eq48_minus_exact_on_grid": float(d["s"][i_grid]),
        "max_abs_rounding_on_grid": float(rnd[i_rnd]),
        "s_max_rounding_on_grid": float(d["s"][i_rnd]),
        "max_abs_band_error": float(band_err[i_band]),
        "max_rel_band_error": float(np.max(band_err / d["band_X_exact"])),
        "s_max_band_error": float(d["band_s"][i_band]),
        "max_abs_band_rounding": float(np.max(np.abs(d["band_X_quartic"]
                                                     - d["band_X_quartic_polished"]))),
    }, "series": d}


def compute_fig14_15() -> dict:
    """Figs 14-15: the 90 mm/s test, the valve step tuned so the steady velocity is 90 mm/s."""
    tuned = velocity_90_volts()
    case = cases.velocity_90(volts=tuned["volts"])
    res = {m: run_case(case, m, output_dt=1e-3) for m in ("generalised", "fundamental")}
    numbers: dict = {"volts": tuned["volts"], "volts_unrounded": tuned["volts_unrounded"],
                     "tuning_simulations": tuned["evaluations"],
                     "spool_opening_percent": 100.0 * tuned["volts"] * case.drive.valve.gain
                     / case.drive.valve.stroke,
                     "target_velocity_mm_s": TARGET_VELOCITY * 1e3,
                     "steady_window_s": list(STEADY_WINDOW), "output_dt_s": 1e-3,
                     "tuned_with_model": "generalised", "zoom_s": [0.03, 0.25],
                     "creep_window_s": list(CREEP_WINDOW),
                     "creep_early_window_s": list(CREEP_EARLY_WINDOW)}
    for m, r in res.items():
        numbers[m] = {
            "steady_velocity_mm_s": steady_velocity(r) * 1e3,
            "steady_velocity_m_s": steady_velocity(r),
            "peak_velocity_mm_s": float(np.max(r.v)) * 1e3,
            "steady_ple_bar": _steady(r, "ple") / 1e5,
            "steady_p1_bar": _steady(r, "p1") / 1e5,
            "steady_p2_bar": _steady(r, "p2") / 1e5,
            "peak_ple_bar": float(np.max(r.ple)) / 1e5,
            "min_ple_bar": float(np.min(r.ple)) / 1e5,
            "creep_velocity_mm_s": steady_velocity(r, CREEP_WINDOW) * 1e3,
            "creep_velocity_early_mm_s": steady_velocity(r, CREEP_EARLY_WINDOW) * 1e3,
        }
    g_c, f_c = numbers["generalised"], numbers["fundamental"]
    numbers["creep_ratio_generalised_fundamental"] = (g_c["creep_velocity_mm_s"]
                                                      / f_c["creep_velocity_mm_s"])
    numbers["creep_ratio_early"] = (g_c["creep_velocity_early_mm_s"]
                                    / f_c["creep_velocity_early_mm_s"])
    return {"case": case, "numbers": numbers, "series": {"results": res}}


def _max_abs(a, b, scale: float) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) / scale


def compute_fig16_18() -> dict:
    """Figs 16-18: square, sawtooth, underlap sine; the generalised model with every X method
    of :data:`X_METHODS` and the fundamental model, on one output grid.

    The quartic's difference from the exact X is split into its rounding (``quartic`` vs
    ``quartic-polished``) and its root choice (``quartic-polished`` vs ``exact``).
    """
    out = {}
    for factory, key in ((cases.square, "fig16"), (cases.sawtooth, "fig17"),
                         (cases.underlap_sine, "fig18")):
        case = factory()
        u = case.drive.ports.underlap
        runs = {m: run_case(case, "generalised", m) for m in X_METHODS}
        runs["fundamental"] = run_case(case, "fundamental")
        ex, fu = runs["exact"], runs["fundamental"]
        inside = np.abs(ex.xs) < u
        enter = np.nonzero(~inside[:-1] & inside[1:] & (ex.t[1:] > 0.1))[0]
        if enter.size:  # the first entry into the underlap after the start
            zoom = [round(float(ex.t[enter[0]]) - 0.01, 3),
                    round(float(ex.t[enter[0]]) + 0.06, 3)]
        else:  # always inside: the first crossing of the eq 48 band (largest quartic error)
            i_b = int(np.argmax(np.abs(runs["quartic"].p2 - ex.p2)))
            zoom = [round(float(ex.t[i_b]) - 0.006, 4), round(float(ex.t[i_b]) + 0.006, 4)]
        diffs = {}
        pairs = {"numerical": ("numerical", "exact"), "quartic": ("quartic", "exact"),
                 "rounding": ("quartic", "quartic-polished"),
                 "root_choice": ("quartic-polished", "exact")}
        for label, (a, b) in pairs.items():
            ra, rb = runs[a], runs[b]
            diffs[label] = {
                "final_x_um": abs(float(ra.x[-1]) - float(rb.x[-1])) * 1e6,
                "max_x_um": _max_abs(ra.x, rb.x, 1e-6),
                "max_v_mm_s": _max_abs(ra.v, rb.v, 1e-3),
                "max_p1_bar": _max_abs(ra.p1, rb.p1, 1e5),
                "max_p2_bar": _max_abs(ra.p2, rb.p2, 1e5),
                "max_X": _max_abs(ra.X, rb.X, 1.0),
            }
        numbers = {
            "underlap_um": u * 1e6,
            "time_share_inside_underlap": float(np.mean(inside)),
            "spool_travel_share_inside_underlap": float(
                2 * u / (np.max(ex.xs) - np.min(ex.xs))) if np.ptp(ex.xs) > 2 * u else 1.0,
            "differences": diffs,
            "max_abs_v_fundamental_minus_generalised_mm_s": _max_abs(fu.v, ex.v, 1e-3),
            "max_abs_p1_fundamental_minus_generalised_bar": _max_abs(fu.p1, ex.p1, 1e5),
            "max_abs_p2_fundamental_minus_generalised_bar": _max_abs(fu.p2, ex.p2, 1e5),
            "peak_velocity_mm_s": float(np.max(np.abs(ex.v))) * 1e3,
            "extending_velocity_mm_s": float(np.max(ex.v)) * 1e3,
            "retracting_velocity_mm_s": float(np.min(ex.v)) * 1e3,
            "final_x_mm": float(ex.x[-1]) * 1e3,
            "x0_mm": float(ex.x[0]) * 1e3,
            "p1_range_bar": [float(np.min(ex.p1)) / 1e5, float(np.max(ex.p1)) / 1e5],
            "p2_range_bar": [float(np.min(ex.p2)) / 1e5, float(np.max(ex.p2)) / 1e5],
            "output_dt_s": FIG_OUTPUT_DT,
            "zoom_s": zoom,
            "steps": {k: r.stats.n_steps for k, r in runs.items()},
        }
        out[key] = {"case": case, "numbers": numbers, "series": {"results": runs,
                                                                   "underlap": u}}
    return out


# ------------------------------------------------------------------ beyond the paper
LOAD_FORCES = np.linspace(-2000.0, 2000.0, 41)
"""External forces [N] (opposing extension) of the creep-against-load figure."""
LOAD_CHECK_FORCE = 1000.0
"""The load [N] at which the steady states are checked against long simulations."""


def _steady_creep(drive, force: float, model: str, x_of_ple=None) -> dict:
    """Steady piston velocity [m/s] and pressures [Pa] with the valve at null, under the
    external force ``force`` [N], from the model's own equations at rest (dv/dt = 0 and
    dP/dt = 0): paper eqs 6-7 and 27 (fundamental), eqs 21-22, 23, 26 and 27 (generalised,
    X = ``x_of_ple(PLE)``), with the simulator's kernels (orifice, friction, eqs 21-22)."""
    from scipy.optimize import brentq

    from hydrodrive.physics.actuator import chamber_pressures, load_flow
    from hydrodrive.physics.load import friction
    from hydrodrive.physics.orifice import orifice_flow

    cy, fl, lo, po = drive.cylinder, drive.fluid, drive.load, drive.ports
    ps = drive.supply.ps - drive.supply.pt
    lap_pa, lap_bt, lap_at, lap_pb = po.edge_laps
    w = po.w
    av1, av2 = w * 0.5 * (lap_pa + lap_bt), w * 0.5 * (lap_at + lap_pb)  # spool at null
    a1, a2 = cy.a1, cy.a2
    ae, g = 0.5 * (a1 + a2), a1 / a2
    static = lo.coulomb if lo.static is None else lo.static
    cd, rho, ptr = fl.cd, fl.rho, fl.p_transition

    def fric(v):
        return friction(v, lo.coulomb, lo.viscous, static, lo.v_stribeck, lo.v_smooth)

    def orf(a, dp):
        return orifice_flow(a, dp, cd, rho, ptr)

    if model == "fundamental":
        def pressures(v):
            p2 = brentq(lambda p: orf(av1, p) - orf(av2, ps - p) - a2 * v, -20 * ps, 20 * ps,
                        xtol=1e-9)
            p1 = brentq(lambda p: orf(av1, ps - p) - orf(av2, p) - a1 * v, -20 * ps, 20 * ps,
                        xtol=1e-9)
            return p1, p2

        def resid(v):
            p1, p2 = pressures(v)
            return p1 * a1 - p2 * a2 - fric(v) - force
    else:
        def pressures(v):
            ple = (fric(v) + force) / ae
            return chamber_pressures(ple, x_of_ple(ple), g, ps)

        def resid(v):
            _, p2 = pressures(v)
            return load_flow(av1, av2, p2, g, ps, cd, rho, ptr) - ae * v

    v = brentq(resid, -5e-3, 5e-3, xtol=1e-13, rtol=1e-12)  # the underlap passes < 7 mm/s
    p1, p2 = pressures(v)
    return {"v": v, "p1": p1, "p2": p2}


def compute_creep_vs_load(forces=None) -> dict:
    """Creep at valve null against the external force: the fundamental model, the
    generalised model with eq 25's X (the paper's), and with the loaded X
    (:func:`hydrodrive.xfactor.x_factor_loaded`, which the simulator does not offer yet).

    Steady states from the models' equations (:func:`_steady_creep`); the two models the
    simulator runs are checked against long simulations at :data:`LOAD_CHECK_FORCE`.
    """
    from hydrodrive.presets import moog76_102
    from hydrodrive.xfactor import x_factor, x_factor_loaded

    d = moog76_102()
    f = LOAD_FORCES if forces is None else np.asarray(forces, dtype=float)
    g, ps, pt = d.gamma, d.supply.ps, d.supply.pt
    lap = d.ports.edge_laps
    av1, av2 = 0.5 * (lap[0] + lap[1]), 0.5 * (lap[2] + lap[3])
    x0 = x_factor(av1, av2, g)
    models = {
        "fundamental": ("fundamental", None),
        "generalised_paper_x": ("generalised", lambda ple: x0),
        "generalised_loaded_x": ("generalised",
                                 lambda ple: x_factor_loaded(av1, av2, g, ple, ps, pt)),
    }
    series = {k: [_steady_creep(d, float(fi), m, xf) for fi in f]
              for k, (m, xf) in models.items()}
    v = {k: np.array([r["v"] for r in rows]) for k, rows in series.items()}
    p1 = {k: np.array([r["p1"] for r in rows]) for k, rows in series.items()}
    i_chk = int(np.argmin(np.abs(f - LOAD_CHECK_FORCE)))
    at = {k: {"creep_mm_s": float(v[k][i_chk]) * 1e3, "p1_bar": float(p1[k][i_chk]) / 1e5}
          for k in models}
    # the simulator's steady state, run long (3 s) at the check load, for the two it offers
    from hydrodrive.simulation import simulate

    dl = d.replace(**{"load.force": float(f[i_chk])})
    sim = {}
    for k, m in (("fundamental", "fundamental"), ("generalised_paper_x", "generalised")):
        r = simulate(dl, 0.0, 3.0, model=m, output_dt=1e-3)
        sim[k] = {"creep_mm_s": steady_velocity(r, (2.5, 3.0)) * 1e3,
                  "p1_bar": float(np.mean(r.p1[r.t >= 2.5])) / 1e5}
    gap = {k: float(np.max(np.abs(v[k] - v["fundamental"]))) * 1e3
           for k in ("generalised_paper_x", "generalised_loaded_x")}
    return {"numbers": {
        "forces_N": [float(f[0]), float(f[-1])], "points": int(f.size),
        "check_force_N": float(f[i_chk]), "steady": at, "simulated": sim,
        "max_abs_diff_paper_x_vs_fundamental_mm_s": gap["generalised_paper_x"],
        "max_abs_diff_loaded_x_vs_fundamental_mm_s": gap["generalised_loaded_x"],
        "x_unloaded": float(x0),
    }, "series": {"forces": f, "v": v, "p1": p1}}


def compute_x_rate() -> dict:
    """The optional X-rate term (docs/models.md) on the square wave and the underlap sine:
    the largest velocity gap to the fundamental model without and with it."""
    out = {}
    for factory in (cases.square, cases.underlap_sine):
        case = factory()
        fu = run_case(case, "fundamental")
        gaps = {}
        runs = {}
        for x_rate in (False, True):
            from hydrodrive.simulation import simulate

            r = simulate(case.drive, case.command, case.t_end, model="generalised",
                         x_rate=x_rate, output_dt=FIG_OUTPUT_DT)
            runs[x_rate] = r
            gaps["with" if x_rate else "without"] = _max_abs(r.v, fu.v, 1e-3)
        i = int(np.argmax(np.abs(runs[True].v - fu.v)))
        out[case.name] = {"max_abs_v_gap_mm_s": gaps, "t_of_max_gap_s": float(fu.t[i]),
                          "series": {"t": fu.t, "fundamental": fu.v, "without": runs[False].v,
                                     "with": runs[True].v}}
    return out


def preset_summary(name: str = "moog76-102") -> dict:
    """Provenance of the preset the cases use: how many values are the paper's."""
    from hydrodrive import presets

    prov = presets.provenance(name)
    kinds: dict[str, int] = {}
    for _, _, source in prov.values():
        kind = source.split(":", 1)[0]
        kinds[kind] = kinds.get(kind, 0) + 1
    return {"name": name, "fields": len(prov), "counts": kinds,
            "from_paper": [p for p, (_, _, s) in prov.items() if s == "paper"]}


def timed(fn, *args, **kwargs) -> tuple[object, float]:
    """(fn(*args, **kwargs), seconds)."""
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0
