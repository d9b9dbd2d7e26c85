"""Benchmark of the sweep engine (timing, not tests): ``hydrodrive bench sweep``.

The case: 10,000 one-second closed-loop position steps of the default rig (moog76-102, the
reference steps by ``level`` at 0.1 s from 125 mm, P control), a 10 × 10 × 10 × 10 grid of
supply pressure, proportional gain, load mass and step size, with the default closed-loop
metrics (docs/sweeps.md).

Figures, each measured once (a sweep of thousands of cases is its own average):

* ``sim_ms`` — ``simulate()`` alone per case, in this process, on prebuilt objects (the
  best of 3 per case over a sample of the cases);
* ``case_ms`` — one case as a worker runs it (build the case through the scenario layer,
  simulate, metrics, the row), same sample; ``overhead_in_process`` = case_ms / sim_ms − 1;
* for 1 and 2 workers: ``wall_s`` (including the LocalCluster start), ``start_s`` (cluster
  start and worker warm-up), ``cases_per_s`` (after the start), and ``overhead_sweep`` =
  (run time × workers / cases) / sim_ms − 1, everything above simulate() included
  (scheduling, transfers, the DataFrame); ``engine_share`` = 1 − (the cases' own wall
  times) / (run time × workers): the share of the workers' time not spent in cases
  (scheduling, transfers, idle workers at the end); ``load_average`` the machine's 1-minute
  load when the run ended (other processes share the cores).

Targets (docs/sweeps.md): ≤ 30 s wall with 2 workers including the cluster start; 2 workers ≥ 1.8×
the cases/s of 1; overhead above simulate() ≤ 20 %.
"""

from __future__ import annotations

import time
from typing import Any

from hydrodrive.timing import load1

SCENARIO = """
[drive]
preset = "moog76-102"

[command]
type = "position_control"
kp = "500 V/m"
u_max = "10 V"

[command.reference]
type = "sum"

[[command.reference.terms]]
type = "constant"
level = "125 mm"

[[command.reference.terms]]
type = "step"
level = "50 mm"
t0 = "0.1 s"

[simulation]
t_end = "1 s"
rtol = 1e-6
output_dt = "1 ms"
"""


def space(side: int = 10) -> dict[str, Any]:
    """The 4-parameter grid, `side` values each (side**4 cases)."""
    return {"grid": {
        "supply.ps": {"start": "50 bar", "stop": "200 bar", "num": side},
        "command.kp": {"start": "200 V/m", "stop": "2000 V/m", "num": side},
        "load.mass": {"start": "10 kg", "stop": "100 kg", "num": side},
        "command.reference.terms.1.level": {"start": "5 mm", "stop": "80 mm", "num": side},
    }}


def _plan(n: int) -> Any:
    from hydrodrive.scenario import loads_scenario
    from hydrodrive.sweep.api import plan

    side = max(1, round(n ** 0.25))
    p = plan(loads_scenario(SCENARIO), space(side))
    p.space.cases = p.space.cases[:n]
    return p


def in_process(p: Any, sample: int = 200, repeats: int = 3) -> dict[str, float]:
    """sim_ms and case_ms per case over the first `sample` cases, each the best of `repeats`
    runs, interleaved; the steady state of a worker (its scenario cache holds the cases'
    command values, as after the first chunk of a long sweep)."""
    from hydrodrive.simulation import simulate
    from hydrodrive.sweep.keys import CaseBuilder
    from hydrodrive.sweep.runner import _BUILDERS, run_case

    picked = list(enumerate(p.space.cases))[:sample]
    run_case(p.job, *picked[0])  # load the compiled kernels
    objs = [CaseBuilder(p.job.base, list(p.job.keys)).build(c) for _, c in picked]
    sims = [float("inf")] * len(picked)
    cases = [float("inf")] * len(picked)
    _BUILDERS.clear()
    for i, c in picked:
        run_case(p.job, i, c)
    for _ in range(repeats):
        for j, (i, c) in enumerate(picked):
            drive, command, t_end, kw = objs[j]
            t0 = time.perf_counter()
            simulate(drive, command, t_end, **kw)
            t1 = time.perf_counter()
            run_case(p.job, i, c)
            t2 = time.perf_counter()
            sims[j] = min(sims[j], t1 - t0)
            cases[j] = min(cases[j], t2 - t1)
    n = len(picked)
    return {"sample": n, "sim_ms": sum(sims) / n * 1e3, "case_ms": sum(cases) / n * 1e3,
            "overhead_in_process": sum(cases) / sum(sims) - 1.0}


def on_cluster(p: Any, workers: int) -> dict[str, float]:
    """One sweep of every case of `p` on a new LocalCluster with `workers` processes."""
    from hydrodrive.sweep.api import execute
    from hydrodrive.sweep.runner import FAILED

    marks: dict[str, float] = {}
    t0 = time.perf_counter()
    df = execute(p, workers=workers, progress=False,
                 on_ready=lambda: marks.setdefault("ready", time.perf_counter()))
    t1 = time.perf_counter()
    run = t1 - marks["ready"]
    return {"workers": workers, "cases": len(df), "failed": int(df["status"].isin(FAILED).sum()),
            "wall_s": t1 - t0, "start_s": marks["ready"] - t0, "run_s": run,
            "cases_per_s": len(df) / run, "compute_s": float(df["wall_time"].sum())}


def run(n: int = 10_000, workers: tuple[int, ...] = (1, 2), sample: int = 200,
        progress: Any = None) -> dict[str, Any]:
    """All figures of the benchmark (see the module docstring)."""
    from hydrodrive.bench.sim import machine

    p = _plan(n)
    if progress:
        progress("in-process sample")
    base = in_process(p, sample)
    rows = []
    for w in workers:
        if progress:
            progress(f"{len(p.space)} cases on {w} worker(s)")
        r = on_cluster(p, w)
        r["overhead_sweep"] = (r["run_s"] * w / r["cases"]) / (base["sim_ms"] * 1e-3) - 1.0
        r["engine_share"] = 1.0 - r["compute_s"] / (r["run_s"] * w)
        r["load_average"] = load1()
        rows.append(r)
    by = {r["workers"]: r for r in rows}
    out: dict[str, Any] = {"machine": machine(), "cases": len(p.space), **base, "runs": rows}
    if 1 in by and 2 in by:
        out["speedup_2_over_1"] = by[2]["cases_per_s"] / by[1]["cases_per_s"]
    if 2 in by:
        out["meets_wall_30s"] = by[2]["wall_s"] <= 30.0
    return out


def print_report(out: dict[str, Any], fmt: str, echo: Any) -> None:
    """The figures as a table (or JSON), with the targets."""
    if fmt == "json":
        import json

        echo(json.dumps(out, indent=2, default=str))
        return
    m = out["machine"]
    echo(f"machine: {m['platform']}, {m['cpu_model'] or 'CPU model unknown'}, "
         f"{m['cpu_count']} CPUs; python {m['python']}, hydrodrive {m['hydrodrive']}")
    echo(f"{out['cases']} one-second closed-loop position steps, 4 swept parameters")
    echo(f"in-process, {out['sample']} cases: simulate() {out['sim_ms']:.3f} ms, whole case "
         f"{out['case_ms']:.3f} ms: overhead {out['overhead_in_process'] * 100:.0f} % "
         "(target <= 20 %)")
    for r in out["runs"]:
        echo(f"{r['workers']} worker(s): wall {r['wall_s']:.1f} s (cluster start "
             f"{r['start_s']:.1f} s), {r['cases_per_s']:.0f} cases/s, "
             f"{r['compute_s'] / r['cases'] * 1e3:.2f} ms per case in the workers, engine "
             f"share {r['engine_share'] * 100:.1f} % (target < 5 %), overhead above "
             f"simulate() {r['overhead_sweep'] * 100:.0f} %, {r['failed']} failed; "
             f"load average {r['load_average']:.1f}")
    if "speedup_2_over_1" in out:
        echo(f"2 workers / 1 worker: {out['speedup_2_over_1']:.2f}x (target >= 1.8x)")
    if "meets_wall_30s" in out:
        echo("2 workers within 30 s wall including the cluster start: "
             + ("yes" if out["meets_wall_30s"] else "NO"))
