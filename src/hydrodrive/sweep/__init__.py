"""Sweeps, Monte Carlo and design studies on dask.distributed (docs/sweeps.md).

``hydrodrive.sweep`` is this package and also the function :func:`hydrodrive.sweep.api.sweep`
(the module is callable): ``hydrodrive.sweep(base, space, metrics=..., out=...)`` runs every
case of a parameter space and returns one row per case as a pandas DataFrame.

Modules: :mod:`~hydrodrive.sweep.keys` (what a swept key means: exactly ``--set``),
:mod:`~hydrodrive.sweep.space` (grid, cases, random, lhs), :mod:`~hydrodrive.sweep.metrics`,
:mod:`~hydrodrive.sweep.runner` (a chunk of cases in one process),
:mod:`~hydrodrive.sweep.engine` (dask.distributed), :mod:`~hydrodrive.sweep.store` (the
Parquet dataset, marker and resume), :mod:`~hydrodrive.sweep.plot`.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from hydrodrive.sweep.api import load_sweep_file, plan, sweep
from hydrodrive.sweep.store import read_dataset

__all__ = ["load_sweep_file", "plan", "read_dataset", "sweep"]


class _CallableModule(types.ModuleType):
    """Lets ``hydrodrive.sweep(...)`` call :func:`sweep` although ``hydrodrive.sweep`` is
    also this package (``import hydrodrive.sweep.x`` binds the package on ``hydrodrive``)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
