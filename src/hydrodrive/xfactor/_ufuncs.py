"""numpy ufuncs over the scalar kernels (one implementation of each formula).

``numba.vectorize`` with an explicit float64 signature: broadcasting and scalar inputs are
numpy's, the loop body is the compiled kernel of :mod:`hydrodrive.xfactor.kernels`.
"""

from __future__ import annotations

import numba

from hydrodrive.xfactor import kernels as _k

_SIG = ["float64(float64, float64, float64)"]


@numba.vectorize(_SIG, cache=True)
def exact_ufunc(av1, av2, gamma):  # pragma: no cover - compiled
    return _k.x_exact(av1, av2, gamma)


@numba.vectorize(_SIG, cache=True)
def quartic_ufunc(av1, av2, gamma):  # pragma: no cover - compiled
    return _k.x_quartic(av1, av2, gamma)


@numba.vectorize(_SIG, cache=True)
def quartic_exact_ufunc(av1, av2, gamma):  # pragma: no cover - compiled
    return _k.x_quartic_exact(av1, av2, gamma)


@numba.vectorize(_SIG, cache=True)
def numerical_ufunc(av1, av2, gamma):  # pragma: no cover - compiled
    return _k.x_numerical(av1, av2, gamma)


UFUNCS = {
    "exact": exact_ufunc,
    "quartic": quartic_ufunc,
    "quartic-exact": quartic_exact_ufunc,
    "numerical": numerical_ufunc,
}
