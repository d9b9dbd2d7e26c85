"""Where the time of one ``simulate()`` goes, for the paper's Table 3 cases.

    python benchmarks/profile_sim.py [--repeats 20] [--json out.json]

For each case and model (generalised exact X, generalised numerical X, fundamental), at
rtol 1e-6 with ``solver="auto"``, it measures (best of ``--repeats``):

* ``call``      the whole ``simulate()`` call;
* ``build``     ``models.system.build()`` + ``initial_state()`` (linking, in Python);
* ``wall``      ``Result.stats.wall_time`` (``_run_compiled``: the compiled loop's calls);
* ``kernel``    ``integrate.integrate`` (the compiled loop bound to the assembly's RHS)
  alone, on the same segments, every step stored;
* ``outputs``   ``System.outputs_many`` on the stored steps;
* ``segments``  ``simulation._segments`` (breakpoints, restart segments; inside ``wall``);
* ``dispatch``  one ``integrate.integrate`` call over an empty span [µs] (the fixed cost of
  a call: buffers, the numba dispatcher);
* ``rhs``       one RHS evaluation in a compiled loop over the run's own states [ns];
* ``rhs_share`` n_rhs × rhs / kernel: the share of the kernel spent inside the RHS;
* the step-size statistics of the run (median h, and h·|λ_max| with λ_max the largest
  eigenvalue magnitude of a finite-difference Jacobian at the accepted states) — h·|λ| near
  3.3 means the step is held by DOPRI5's stability limit, not by the tolerance;
* the steps and the kernel time at rtol 1e-5 … 1e-8 (how the cost scales with rtol).

Nothing here is a test: it prints numbers for a person to read.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np
from numba import njit

from hydrodrive import integrate as I
from hydrodrive.models.system import build
from hydrodrive.reproduce.cases import TABLE3_CASES
from hydrodrive.simulation import _segments, simulate

MODELS = (("generalised", "exact"), ("generalised", "numerical"), ("fundamental", "exact"))


def _rhs_loop_for(rhs):
    """A compiled loop that evaluates ``rhs`` at every stored state ``reps`` times."""
    @njit(cache=False)
    def loop(ts, trefs, ys, args, reps):
        dy = np.empty(ys.shape[1])
        y = np.empty(ys.shape[1])
        acc = 0.0
        for _ in range(reps):
            for i in range(ts.shape[0]):
                for j in range(y.shape[0]):  # a copy, not a view: no reference counting
                    y[j] = ys[i, j]
                rhs(ts[i], trefs[i], y, args, dy)
                acc += dy[0]
        return acc

    return loop


def _best(fn, repeats):
    best = math.inf
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _kernel_only(system, y0, t_end, rtol):
    """The compiled loop of ``simulate()`` (``integrate.integrate`` on the assembly's RHS) in
    one call (no pauses), every step stored; returns the :class:`hydrodrive.integrate.Run`."""
    segs = _segments(system, t_end)
    atol_v = rtol * system.scales

    def run():
        return I.integrate(system.rhs, system.args, y0, segs, rtol=rtol, atol=atol_v,
                           weights=system.weights, budget=10**9)

    return run


def _jac_lambda(system, t, tref, y):
    """Largest |eigenvalue| of a central-difference Jacobian over the states in use."""
    idx = np.flatnonzero(system.weights > 0)
    n = y.shape[0]
    f1 = np.empty(n)
    f2 = np.empty(n)
    J = np.zeros((idx.size, idx.size))
    for k, j in enumerate(idx):
        d = 1e-7 * max(abs(y[j]), system.scales[j] * 1e-3)
        yp = y.copy()
        ym = y.copy()
        yp[j] += d
        ym[j] -= d
        system.rhs(t, tref, yp, system.args, f1)
        system.rhs(t, tref, ym, system.args, f2)
        J[:, k] = (f1[idx] - f2[idx]) / (2 * d)
    return float(np.max(np.abs(np.linalg.eigvals(J))))


def profile(repeats: int = 20, rtol: float = 1e-6) -> list[dict]:
    rows = []
    for factory in TABLE3_CASES:
        case = factory()
        for model, xf in MODELS:
            def call(case=case, model=model, xf=xf, rtol=rtol):
                return simulate(case.drive, case.command, case.t_end, model=model,
                                x_factor=xf, rtol=rtol)

            call()  # warm-up
            t_call, _ = _best(call, repeats)
            t_wall = min(call().stats.wall_time for _ in range(repeats))

            def link(case=case, model=model, xf=xf):
                s = build(case.drive, case.command, model=model, x_factor=xf)
                return s, s.initial_state(None)

            t_build, (system, y0) = _best(link, repeats)
            kern = _kernel_only(system, y0, case.t_end, rtol)
            kern()
            t_kernel, run = _best(kern, repeats)
            stats = run.counters
            ts, trefs, ys = run.ts, run.trefs, np.ascontiguousarray(run.ys)
            system.outputs_many(ts, trefs, ys)
            t_out, _ = _best(lambda ts=ts, trefs=trefs, ys=ys, s=system:
                             s.outputs_many(ts, trefs, ys), repeats)
            reps = max(1, 200_000 // ts.size)
            loop = _rhs_loop_for(system.rhs)
            loop(ts[:2], trefs[:2], ys[:2], system.args, 1)
            t_rhs, _ = _best(lambda ts=ts, trefs=trefs, ys=ys, s=system, r=reps, f=loop:
                             f(ts, trefs, ys, s.args, r), max(3, repeats // 4))
            ns_rhs = t_rhs / (reps * ts.size) * 1e9
            t_seg, _ = _best(lambda s=system, c=case: _segments(s, c.t_end), repeats)
            k0 = _kernel_only(system, y0, 1e-300, rtol)   # a span with nothing to do
            t_disp, _ = _best(k0, 50 * repeats)
            h = np.diff(ts)
            h = h[h > 0]
            sample = np.linspace(1, ts.size - 2, min(200, ts.size - 2)).astype(int)
            lam = np.array([_jac_lambda(system, ts[i], trefs[i], ys[i]) for i in sample])
            hl = h[np.minimum(sample, h.size - 1)] * lam
            n_rhs = int(stats["rhs"])
            n_steps = int(stats["steps"])
            scaling = {}
            for rt in (1e-5, 1e-6, 1e-7, 1e-8):
                k = _kernel_only(system, y0, case.t_end, rt)
                k()
                tk, rr = _best(k, max(3, repeats // 4))
                scaling[f"{rt:g}"] = {"steps": int(rr.counters["steps"]), "kernel_ms": tk * 1e3}
            rows.append({
                "case": case.name, "model": model, "x_factor": xf if model == "generalised"
                else None,
                "call_ms": t_call * 1e3, "build_ms": t_build * 1e3, "wall_ms": t_wall * 1e3,
                "kernel_ms": t_kernel * 1e3, "outputs_ms": t_out * 1e3,
                "python_in_wall_ms": (t_wall - t_kernel) * 1e3,
                "segments_ms": t_seg * 1e3, "dispatch_us": t_disp * 1e6,
                "n_steps": n_steps, "n_rhs": n_rhs, "n_rejected": int(stats["rejected"]),
                "n_segments": len(_segments(system, case.t_end)),
                "rhs_ns": ns_rhs, "kernel_ns_per_rhs": t_kernel / n_rhs * 1e9,
                "rhs_share": n_rhs * ns_rhs * 1e-9 / t_kernel,
                "us_per_step": t_kernel / n_steps * 1e6,
                "h_median_ms": float(np.median(h)) * 1e3,
                "h_lambda_median": float(np.median(hl)), "h_lambda_p90": float(
                    np.percentile(hl, 90)), "lambda_max_median": float(np.median(lam)),
                "rtol_scaling": scaling,
            })
            r = rows[-1]
            print(f"{case.name:14s} {model:11s} {r['x_factor'] or '':9s} "
                  f"call {r['call_ms']:.3f}  build {r['build_ms']:.3f}  wall {r['wall_ms']:.3f}"
                  f"  kernel {r['kernel_ms']:.3f}  outputs {r['outputs_ms']:.3f}  segments "
                  f"{r['segments_ms']:.3f} ms, dispatch {r['dispatch_us']:.1f} µs | "
                  f"{n_steps} steps, {n_rhs} RHS, rhs {ns_rhs:.0f} ns "
                  f"({r['rhs_share']:.0%} of kernel), {r['us_per_step']:.2f} µs/step | "
                  f"h med {r['h_median_ms']:.2f} ms, h·|λ| med {r['h_lambda_median']:.2f} "
                  f"p90 {r['h_lambda_p90']:.2f} | "
                  + " ".join(f"{k}:{v['steps']}/{v['kernel_ms']:.2f}ms"
                             for k, v in scaling.items()),
                  flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--json", default=None, help="also write the rows to this JSON file")
    a = ap.parse_args(argv)
    rows = profile(a.repeats, a.rtol)
    if a.json:
        from hydrodrive._io import atomic_write_text

        atomic_write_text(a.json, json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
