"""Start-up benchmark (timing, not tests): ``hydrodrive bench startup``.

What a user waits for, each in a fresh Python process (so imports and the numba cache load
count), the best of ``repeats`` wall times:

* ``help`` — ``hydrodrive --help``;
* ``check`` — ``hydrodrive check examples/square.toml``;
* ``simulate`` — ``python -c "import hydrodrive as hd; hd.simulate(...)"``: the square
  example's drive and command (moog76-102, square 5 V at 1 Hz, 2 s, 0.5-ms output);
* ``run`` — ``hydrodrive run examples/square.toml -o OUT --force`` (time series, PNG figure,
  summary);
* ``cold-run`` (only with ``cold=True``: it takes about half a minute) — the same ``run``
  with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new empty folder, so it compiles
  every kernel the run needs, as the first run after installing does), timed once per tree;
  its row also gives the process's CPU time (user + system), which the machine's load
  changes less than the wall time.

The commands are timed in turn, round after round (not all repeats of one, then the next),
so that a change in the machine's load spreads over all of them. The first round warms the
numba cache and the file-system cache and is not counted. Targets (docs/benchmarks.md,
"Start-up"): help and check ≤ 0.5 s, simulate ≤ 1.2 s, run ≤ 1.5 s with a warm cache,
the first run ever ≤ 30 s.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from hydrodrive.timing import load1

__all__ = ["COLD_TARGET", "TARGETS", "commands", "run"]

#: target wall time of each command [s]
TARGETS = {"help": 0.5, "check": 0.5, "simulate": 1.2, "run": 1.5}
#: target wall time of the first run, with an empty numba cache [s]
COLD_TARGET = 30.0

_SIMULATE = (
    "import hydrodrive as hd; "
    "hd.simulate(hd.presets.moog76_102(), hd.commands.square(5.0, 1.0), 2.0, output_dt=5e-4)"
)


def _examples() -> Path:
    """The repository's examples/ folder (beside src/)."""
    return Path(__file__).resolve().parents[3] / "examples"


def commands(out: Path, scenario: Path | None = None) -> dict[str, list[str]]:
    """The timed command lines, by name; ``out`` is the run's output folder."""
    scenario = scenario or _examples() / "square.toml"
    cli = [sys.executable, "-m", "hydrodrive"]
    return {
        "help": [*cli, "--help"],
        "check": [*cli, "check", str(scenario)],
        "simulate": [sys.executable, "-c", _SIMULATE],
        "run": [*cli, "run", str(scenario), "-o", str(out), "--force"],
    }


def _children_cpu() -> float:
    """CPU time [s] (user + system) of the finished child processes so far (0.0 where the
    platform does not say)."""
    try:
        import resource
    except ImportError:  # pragma: no cover - not on POSIX
        return 0.0
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def _time(cmd: list[str], env: dict[str, str]) -> float:
    """Wall time [s] of one subprocess; a failing command raises RuntimeError."""
    return _time_cpu(cmd, env)[0]


def _time_cpu(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall, CPU) time [s] of one subprocess; a failing command raises RuntimeError."""
    cpu0 = _children_cpu()
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                          text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited with {proc.returncode}: "
                           f"{proc.stderr.strip()[-500:]}")
    return wall, _children_cpu() - cpu0


def _cold(cmd: list[str], env: dict[str, str], tmp: Path) -> tuple[float, float]:
    """(wall, CPU) [s] of `cmd` with an empty numba cache (a new NUMBA_CACHE_DIR, removed
    afterwards)."""
    cache = Path(tempfile.mkdtemp(prefix="numba-cache-", dir=tmp))
    try:
        return _time_cpu(cmd, dict(env, NUMBA_CACHE_DIR=str(cache)))
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def _env(src: Path | None) -> dict[str, str]:
    """The environment of a timed process: `src` (if given) first on PYTHONPATH."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join(
            [str(Path(src).resolve()), *filter(None, [env.get("PYTHONPATH")])])
    return env


def _stats(ts: list[float]) -> tuple[float, float, float]:
    ts = sorted(ts)
    return ts[0], ts[len(ts) // 2], ts[-1]


def run(repeats: int = 5, names: list[str] | None = None, src: Path | None = None,
        progress: Any = None, baseline: Path | None = None,
        cold: bool = False) -> list[dict[str, Any]]:
    """Time each command `repeats` times in fresh processes; one row per command.

    Parameters
    ----------
    repeats : int
        Counted rounds (after one warm-up round).
    names : list of str, optional
        Commands to time (``help``, ``check``, ``simulate``, ``run``); default all.
    src : path, optional
        A source tree to time instead of the installed hydrodrive (put first on
        ``PYTHONPATH``), e.g. an older checkout's ``src/`` for a before/after comparison.
    progress : callable, optional
        ``progress(text)`` before each round.
    baseline : path, optional
        A second source tree timed in the same rounds, each command right after the
        other tree's (before/after pairs, alternating, in one sitting).
    cold : bool
        Also time ``run`` once with an empty numba cache (the ``cold-run`` row, after the
        warm rounds; with a `baseline`, the baseline's right after). Takes about 30 s a tree.

    Returns
    -------
    list of dict
        ``name``, ``best_s``, ``median_s``, ``worst_s`` [s], ``repeats``, ``target_s`` [s],
        ``met`` (best ≤ target), ``load_average`` (the machine's 1-minute load at the end);
        with a `baseline`, also ``baseline_best_s``, ``baseline_median_s`` [s] and
        ``speedup`` (baseline best / best). The ``cold-run`` row (one timing: best, median
        and worst alike) also has ``cpu_s`` (and ``baseline_cpu_s``) [s], user + system.
    """
    trees = {"": _env(src)}
    if baseline is not None:
        trees["baseline_"] = _env(baseline)
    with tempfile.TemporaryDirectory(prefix="hydrodrive-bench-") as tmp:
        cmds = commands(Path(tmp) / "out")
        chosen = names or list(cmds)
        times: dict[str, list[float]] = {t + n: [] for t in trees for n in chosen}
        for k in range(repeats + 1):
            if progress is not None:
                progress("warm-up round" if k == 0 else f"round {k} of {repeats}")
            for name in chosen:
                order = list(trees.items())
                if k % 2:  # alternate which tree goes first
                    order.reverse()
                for tag, env in order:
                    wall = _time(cmds[name], env)
                    if k > 0:
                        times[tag + name].append(wall)
        colds = {}
        if cold:
            if progress is not None:
                progress("the first run, with an empty numba cache")
            for tag, env in trees.items():
                colds[tag] = _cold(cmds["run"], env, Path(tmp))
    load = load1()
    rows = []
    for name in chosen:
        best, median, worst = _stats(times[name])
        row = {"name": name, "best_s": best, "median_s": median, "worst_s": worst,
               "repeats": repeats, "target_s": TARGETS[name], "met": best <= TARGETS[name],
               "load_average": load}
        if baseline is not None:
            b_best, b_median, _ = _stats(times["baseline_" + name])
            row.update(baseline_best_s=b_best, baseline_median_s=b_median,
                       speedup=b_best / best)
        rows.append(row)
    if colds:
        wall, cpu = colds[""]
        row = {"name": "cold-run", "best_s": wall, "median_s": wall, "worst_s": wall,
               "repeats": 1, "target_s": COLD_TARGET, "met": wall <= COLD_TARGET,
               "load_average": load, "cpu_s": cpu}
        if baseline is not None:
            b_wall, b_cpu = colds["baseline_"]
            row.update(baseline_best_s=b_wall, baseline_median_s=b_wall, speedup=b_wall / wall,
                       baseline_cpu_s=b_cpu)
        rows.append(row)
    return rows
