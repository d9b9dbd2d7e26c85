"""Timing helpers shared by the benchmarks and the report: the machine, and best-of-N runs.

Speed is measured by benchmarks, never by tests; these helpers say how noisy a measurement
was (the spread of the repeats) beside its best value.
"""

from __future__ import annotations

import gc
import os
import time
from collections.abc import Callable
from dataclasses import dataclass


def cpu_model() -> str | None:
    """The CPU's model name (from /proc/cpuinfo on Linux, platform.processor() elsewhere)."""
    import platform

    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def load_average() -> list[float] | None:
    """The 1-, 5- and 15-minute load averages (rounded to 0.01), None where the system has
    none (Windows)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def load1() -> float | None:
    """The 1-minute load average, None where the system has none."""
    load = load_average()
    return None if load is None else load[0]


def machine() -> dict:
    """The machine and versions a measurement ran on (platform, CPU model and count, Python,
    hydrodrive, numba, numpy, scipy) and the load average when it was taken."""
    import platform

    import numba
    import numpy
    import scipy

    from hydrodrive import __version__

    try:
        affinity = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        affinity = None
    load = load_average()
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or None,
        "cpu_model": cpu_model(),
        "node": platform.node(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "cpu_affinity": affinity,
        "load_average": load,
        "hydrodrive": __version__,
        "numba": numba.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
    }


@dataclass(frozen=True)
class Timing:
    """Seconds of ``repeats`` runs of one thing.

    Attributes
    ----------
    runs : tuple of float
        Every measured time [s], in run order.
    best, median, worst : float
        Smallest, median and largest of them [s].
    spread : float
        worst / best [-]: 1 for a quiet machine; how noisy the measurement was.
    """

    runs: tuple[float, ...]

    @property
    def best(self) -> float:
        return min(self.runs)

    @property
    def worst(self) -> float:
        return max(self.runs)

    @property
    def median(self) -> float:
        r = sorted(self.runs)
        n = len(r)
        return r[n // 2] if n % 2 else 0.5 * (r[n // 2 - 1] + r[n // 2])

    @property
    def spread(self) -> float:
        return self.worst / self.best if self.best > 0 else float("inf")


def best_of(run: Callable[[], float | None], repeats: int) -> Timing:
    """Run ``run()`` ``repeats`` times with the garbage collector off; time each run.

    ``run`` may return its own measured time [s] (e.g. ``Result.stats.wall_time``), which is
    then used instead of the wall time of the call.

    Examples
    --------
    >>> t = best_of(lambda: 0.5, 3)
    >>> t.best, t.spread
    (0.5, 1.0)
    """
    enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    runs = []
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            own = run()
            runs.append(float(own) if own is not None else time.perf_counter() - t0)
    finally:
        if enabled:
            gc.enable()
    return Timing(tuple(runs))
