"""Run the hydrodrive benchmark suite and write one JSON record of it.

    python benchmarks/run.py                 # full: bench xfactor, bench sim (+ scipy), cold start
    python benchmarks/run.py --quick         # 1 repeat, no scipy, fewer cold-start runs
    python benchmarks/run.py --output x.json # somewhere else than benchmarks/results/

Each part runs in a fresh subprocess (``python -m hydrodrive ...`` for the CLI
benchmarks), so one part's warm caches and threads do not flatter the next. The record goes
to ``benchmarks/results/<YYYY-MM-DD>-<host>.json`` (written atomically; a second run on the
same day and host replaces it). See ``benchmarks/README.md`` for what each number means.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent

# A first simulate() in a fresh interpreter: import time and the call, measured inside.
_FIRST_SIM = r"""
import json, time
t0 = time.perf_counter()
import hydrodrive as hd
from hydrodrive.reproduce.cases import square
case = square()
t1 = time.perf_counter()
res = hd.simulate(case.drive, case.command, case.t_end)
t2 = time.perf_counter()
res2 = hd.simulate(case.drive, case.command, case.t_end, model="fundamental")
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_simulate_s": t2 - t1,
                  "first_fundamental_s": t3 - t2, "integration_s": res.stats.wall_time,
                  "x_final_m": float(res.x[-1])}))
"""


def _cli() -> list[str]:
    """The console script next to this interpreter, else ``python -m hydrodrive``."""
    exe = Path(sys.executable).with_name("hydrodrive")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("hydrodrive")
    return [found] if found else [sys.executable, "-m", "hydrodrive"]


def _run(cmd: list[str], env: dict | None = None, timeout: float = 3600) -> tuple[float, str, str]:
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout,
                       cwd=REPO)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}:\n{p.stderr}")
    return dt, p.stdout, p.stderr


def _stats(xs: list[float]) -> dict:
    return {"min_s": min(xs), "median_s": statistics.median(xs), "max_s": max(xs),
            "runs": len(xs)}


def cold_start(runs: int = 5) -> dict:
    """Fresh-process timings with the numba cache warm, and one cold-cache compile."""
    cli = _cli()
    out: dict = {"cli": " ".join(cli)}
    # make sure the cache is warm (and the code compiled) before timing
    _run(cli + ["xfactor", "table", "--format", "json"])
    _run([sys.executable, "-c", _FIRST_SIM])
    for key, args in (("help", ["--help"]), ("xfactor_table", ["xfactor", "table"])):
        times = [_run(cli + args)[0] for _ in range(runs)]
        out[key] = {"command": " ".join(["hydrodrive", *args]), **_stats(times)}
    procs, inner = [], []
    for _ in range(runs):
        dt, stdout, _ = _run([sys.executable, "-c", _FIRST_SIM])
        procs.append(dt)
        inner.append(json.loads(stdout))
    out["first_simulate_warm_cache"] = {
        "command": "python -c 'import hydrodrive; simulate(square case)' (fresh process)",
        "process": _stats(procs),
        "import_s": statistics.median(r["import_s"] for r in inner),
        "first_simulate_s": _stats([r["first_simulate_s"] for r in inner]),
        "first_fundamental_s": _stats([r["first_fundamental_s"] for r in inner]),
        "integration_s": statistics.median(r["integration_s"] for r in inner),
    }
    with tempfile.TemporaryDirectory(prefix="hydrodrive-numba-cold-") as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        dt, stdout, _ = _run([sys.executable, "-c", _FIRST_SIM], env=env)
        r = json.loads(stdout)
        out["first_simulate_cold_cache"] = {
            "command": "NUMBA_CACHE_DIR=<empty temp dir> python -c '...simulate(square)...'",
            "process_s": dt, "import_s": r["import_s"],
            "first_simulate_s": r["first_simulate_s"],
            "first_fundamental_s": r["first_fundamental_s"],
            "note": "compiles every kernel the simulator uses (one run; the cache dir is "
                    "then deleted)",
        }
    return out


def _git() -> dict:
    def git(*a):
        try:
            return subprocess.run(["git", *a], capture_output=True, text=True, cwd=REPO,
                                  timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    return {"commit": git("rev-parse", "HEAD") or None,
            "dirty_files": len([x for x in git("status", "--porcelain").splitlines() if x])}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="1 repeat, no scipy, small X-factor runs, 2 cold-start runs")
    ap.add_argument("--repeats", type=int, default=None, help="bench sim --repeats (5)")
    ap.add_argument("--cold-runs", type=int, default=None, help="fresh processes per timing (5)")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-start timings")
    ap.add_argument("--output", type=Path, default=None, help="JSON file to write")
    a = ap.parse_args(argv)
    repeats = a.repeats or (1 if a.quick else 5)
    cold_runs = a.cold_runs or (2 if a.quick else 5)
    cli = [sys.executable, "-m", "hydrodrive"]

    xf_args = ["bench", "xfactor", "--format", "json"]
    if a.quick:
        xf_args += ["--n", "100000", "--n-fsolve", "200", "--repeat", "2"]
    sim_args = ["bench", "sim", "--format", "json", "--repeats", str(repeats)]
    if a.quick:
        sim_args.append("--no-scipy")

    print("hydrodrive " + " ".join(xf_args), file=sys.stderr, flush=True)
    _, xf_out, _ = _run(cli + xf_args)
    print("hydrodrive " + " ".join(sim_args), file=sys.stderr, flush=True)
    _, sim_out, sim_err = _run(cli + sim_args)
    sim_rows = json.loads(sim_out)

    from hydrodrive.bench.sim import machine, meets_targets

    record = {
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "host": platform.node(),
        "machine": machine(),
        "git": _git(),
        "env": {k: os.environ[k] for k in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS",
                                          "OPENBLAS_NUM_THREADS", "NUMBA_CACHE_DIR")
                if k in os.environ},
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "commands": {"xfactor": "hydrodrive " + " ".join(xf_args),
                     "sim": "hydrodrive " + " ".join(sim_args)},
        "xfactor": json.loads(xf_out),
        "sim": sim_rows,
        "sim_summary": sim_err.strip().splitlines(),
        "sim_targets": meets_targets(sim_rows),
    }
    if not a.no_cold:
        print("cold start", file=sys.stderr, flush=True)
        record["cold_start"] = cold_start(cold_runs)

    from hydrodrive._io import atomic_write_text

    out = a.output
    if out is None:
        day = _dt.date.today().isoformat()
        host = "".join(c if c.isalnum() or c in "-_." else "_" for c in platform.node()) or "host"
        out = HERE / "results" / f"{day}-{host}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(record, indent=1) + "\n")
    t = record["sim_targets"]
    print(f"wrote {out}", file=sys.stderr)
    print(f"sim targets {'met' if t['met'] else 'NOT met'}: min real-time factor "
          f"{t['min_realtime_factor']:.0f}×, max final-position error "
          f"{t['max_err_final_m'] * 1e6:.3g} µm", file=sys.stderr)
    if "cold_start" in record:
        c = record["cold_start"]
        print(f"cold start (median): --help {c['help']['median_s']:.3f} s, xfactor table "
              f"{c['xfactor_table']['median_s']:.3f} s, first simulate() "
              f"{c['first_simulate_warm_cache']['first_simulate_s']['median_s']:.3f} s "
              f"(import {c['first_simulate_warm_cache']['import_s']:.3f} s); cold cache "
              f"{c['first_simulate_cold_cache']['first_simulate_s']:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
