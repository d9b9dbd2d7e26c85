"""Pure physics kernels, one module per component (docs/models.md, "Components").

Every kernel is a ``numba.njit(cache=True)`` function of plain float64 scalars in SI
units, citing its equation. The models in :mod:`hydrodrive.models` link them once.
"""
