"""Benchmark of the measured frequency response (timing, not a test).

A 30-point stepped-sine sweep (:func:`hydrodrive.frequency_response`), frequencies log-spaced
from 1 Hz to 0.8·ω_h/2π (ω_h the lowest hydraulic natural frequency over the stroke,
:func:`hydrodrive.natural_frequency`), valve voltage → piston velocity, on the preset rig at
the null (1 mV amplitude) and extending at 50 mm/s (50 mV), for both models. Each sweep is
run once untimed (numba cache load), then ``repeats`` times; the best wall time is kept. The
target (docs/linear.md) is ≤ 10 s per sweep on one core: where the OS allows it the process is
pinned to one CPU for the timed runs (and unpinned after), so no BLAS thread helps.
"""

from __future__ import annotations

import contextlib
import os
import time

import numpy as np

TARGET_S = 10.0
"""Target wall time of one 30-point sweep [s] (docs/linear.md)."""

CASES = (("null", {}, 1e-3), ("extending", {"v": 0.05}, 0.05))


@contextlib.contextmanager
def one_core():
    """Pin this process to one of its CPUs (Linux), restoring the affinity afterwards."""
    if not hasattr(os, "sched_setaffinity"):
        yield None
        return
    old = os.sched_getaffinity(0)
    cpu = min(old)
    os.sched_setaffinity(0, {cpu})
    try:
        yield cpu
    finally:
        os.sched_setaffinity(0, old)


def run(repeats: int = 3, points: int = 30, models=("fundamental", "generalised")) -> list[dict]:
    """Rows (dicts) with the best wall time [s] of each sweep and whether it meets the target.

    Parameters
    ----------
    repeats : int
        Timed sweeps per case, >= 1.
    points : int
        Frequencies per sweep, >= 2.
    models : iterable of str
    """
    import hydrodrive as hd
    from hydrodrive.linear.freqresp import frequency_response

    d = hd.presets.moog76_102()
    rows = []
    for model in models:
        f_max = 0.8 * hd.natural_frequency(d, model=model).omega_min / (2 * np.pi)
        freqs = np.geomspace(1.0, f_max, points)
        for name, op, amp in CASES:
            def sweep(op=op, amp=amp, freqs=freqs, model=model):
                return frequency_response(d, amplitude=amp, frequencies=freqs,
                                          operating_point=op, model=model)
            fr = sweep()
            best = float("inf")
            with one_core() as cpu:
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    sweep()
                    best = min(best, time.perf_counter() - t0)
            rows.append({"model": model, "case": name, "points": points,
                         "f_min_hz": 1.0, "f_max_hz": float(f_max), "amplitude": amp,
                         "wall_s": best, "max_distortion": float(np.max(fr.distortion)),
                         "min_coherence": float(np.min(fr.coherence)),
                         "cpu": cpu, "target_s": TARGET_S, "met": best <= TARGET_S})
    return rows
