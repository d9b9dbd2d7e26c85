"""Pure physics kernels, one module per component (SPEC §1-3, §7).

Every kernel is a ``numba.njit(cache=True)`` function of plain float64 scalars in SI
units, citing its equation. The models in :mod:`hydrodrive.models` link them once.
"""
