"""Run a chunk of cases in one process: build, simulate, measure, one row per case.

This is what a dask worker executes (:func:`run_chunk`); it needs no dask. A :class:`Job` is
plain data (the scenario text, override strings, metric names, options), so nothing but
numbers and strings travels to the workers (a user metric function is pickled by dask).
A case that fails is a row with its status and message; the chunk goes on.

Status values: ``ok``; ``parameter_error`` (a value the scenario layer or the Drive refuses);
``simulation_error`` (step or wall-time limit, solver failure); ``nan`` (the run finished
with a non-finite state); ``metric_error`` (a metric raised); ``error`` (anything else);
``worker_died`` (set by the engine when a chunk kept killing its worker).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hydrodrive.sweep.keys import Base, CaseBuilder, KeyInfo

__all__ = ["FAILED", "STATUSES", "Job", "run_case", "run_chunk"]

STATUSES = ("ok", "parameter_error", "simulation_error", "nan", "metric_error", "error",
            "worker_died")
FAILED = STATUSES[1:]


@dataclass(frozen=True)
class Job:
    """Everything a worker needs besides the cases (plain data).

    Attributes
    ----------
    base : Base
        The base scenario.
    keys : tuple of KeyInfo
        The swept keys.
    metrics : tuple of str
        Metric names (:mod:`hydrodrive.sweep.metrics`).
    options : dict
        Metric options (band, t_track, tail) in SI.
    traces : tuple of str
        Result outputs stored as full traces (``"x"``, ``"p1"``).
    trace_dt : float or None
        Interval of the stored traces [s]; None: the run's own samples.
    custom : callable or None
        ``metric(result) -> dict`` of extra columns (numbers), from the Python API.
    """

    base: Base
    keys: tuple[KeyInfo, ...]
    metrics: tuple[str, ...]
    options: dict[str, float] = field(default_factory=dict)
    traces: tuple[str, ...] = ()
    trace_dt: float | None = None
    custom: Callable[[Any], dict[str, Any]] | None = None
    tag: str = ""


_BUILDERS: dict[str, CaseBuilder] = {}


def _builder(job: Job) -> CaseBuilder:
    """One CaseBuilder (with its scenario cache) per job and process."""
    b = _BUILDERS.get(job.tag)
    if b is None or b.base != job.base:
        if len(_BUILDERS) > 8:
            _BUILDERS.clear()
        b = CaseBuilder(job.base, list(job.keys))
        _BUILDERS[job.tag] = b
    return b


def run_case(job: Job, case_id: int, case: dict[str, Any]) -> dict[str, Any]:
    """One row: ``case_id``, the case's values, the metrics, status, message, validity."""
    from hydrodrive.errors import ModelValidityWarning, ParameterError, SimulationError
    from hydrodrive.simulation import simulate
    from hydrodrive.sweep import metrics as M

    t0 = time.perf_counter()
    row: dict[str, Any] = {"case_id": int(case_id), **case}
    status, message, validity = "ok", "", ""
    try:
        drive, command, t_end, kwargs = _builder(job).build(case)
    except ParameterError as exc:
        status, message = "parameter_error", str(exc)
    except Exception as exc:  # noqa: BLE001 - recorded in the row, the sweep goes on
        status, message = "error", f"{type(exc).__name__}: {exc}"
    result = None
    if status == "ok":
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ModelValidityWarning)
                result = simulate(drive, command, t_end, **kwargs)
            notes = [str(w.message) for w in caught
                     if issubclass(w.category, ModelValidityWarning)]
            notes += [n for n in result.meta.get("warnings", []) if n not in notes]
            validity = "; ".join(notes)
        except ParameterError as exc:
            status, message = "parameter_error", str(exc)
        except SimulationError as exc:
            status, message = "simulation_error", str(exc)
        except Exception as exc:  # noqa: BLE001
            status, message = "error", f"{type(exc).__name__}: {exc}"
    if result is not None:
        final = [result.x[-1], result.v[-1], result.p1[-1], result.p2[-1]]
        if not all(math.isfinite(float(f)) for f in final):
            status, message = "nan", "the run ended with a non-finite state (x, v, p1 or p2)"
        try:
            ctx = M.Context(command=command, options=job.options)
            row.update(M.compute(list(job.metrics), result, ctx))
            if job.custom is not None:
                row.update(_custom(job.custom, result, row))
            row.update(_traces(result, job.traces, job.trace_dt))
        except Exception as exc:  # noqa: BLE001
            status, message = "metric_error", f"{type(exc).__name__}: {exc}"
    row["status"] = status
    row["message"] = message
    row["validity"] = validity
    row["wall_time"] = time.perf_counter() - t0
    return row


def _custom(fn: Callable[[Any], dict[str, Any]], result: Any, row: dict[str, Any]
            ) -> dict[str, float]:
    values = fn(result)
    if not isinstance(values, dict):
        raise TypeError(f"the metric function must return a dict, got {type(values).__name__}")
    out = {}
    for k, v in values.items():
        if not isinstance(k, str) or k in row or k in ("status", "message", "validity"):
            raise ValueError(f"metric column {k!r} is not a new name")
        out[k] = float(v)
    return out


def _traces(result: Any, names: tuple[str, ...], dt: float | None) -> dict[str, list[float]]:
    if not names:
        return {}
    t = result.t
    if dt is None:
        grid = t
        return {"trace.t": grid.tolist(), **{f"trace.{n}": getattr(result, n).tolist()
                                             for n in names}}
    n = int(math.floor((t[-1] - t[0]) / dt + 1e-9))
    grid = t[0] + dt * np.arange(n + 1)
    out = {"trace.t": grid.tolist()}
    for name in names:
        out[f"trace.{name}"] = np.interp(grid, t, getattr(result, name)).tolist()
    return out


def run_chunk(job: Job, cases: list[tuple[int, dict[str, Any]]]) -> list[dict[str, Any]]:
    """Rows of a chunk of ``(case_id, case)`` pairs, in order."""
    return [run_case(job, i, c) for i, c in cases]
