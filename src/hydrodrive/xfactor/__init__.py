"""The X factor of the generalised asymmetric-cylinder model, by every method.

Public API
----------
x_factor(av1, av2, gamma, method="exact")
    Vectorised X [-] (exact closed form, the paper's quartic in float64 and Newton-polished,
    quartic with the exact switch, compiled numerical solve of eq 25).
x_factor_loaded(av1, av2, gamma, ple, ps, pt=0)
    X of the loaded balance (eq 25 with the load pressure PLE kept): the generalised model's
    steady state is then the fundamental model's.
check_method(method, gamma, refuse=False), VALID_GAMMA
    The γ range each method is valid for; a warning (or, for the simulator, an error)
    outside it.
quartic_roots(av1, av2, gamma), root_switch(gamma), eq48_share(gamma)
    The paper's quartic route (eqs 40-45, 48) and the exact switch point (docs/xfactor.md).
table1(...), table2(), fig11_data(...)
    The paper's Table 1, Table 2 and Fig 11 recomputed beside the published numbers.

Compiled kernels for numba code (plain float64 in/out, no validation):
``x_exact, x_quartic, x_quartic_polished, x_quartic_exact, x_numerical, x_by_method``
and ``METHOD_CODES``.
"""

from __future__ import annotations

from hydrodrive.xfactor.core import METHODS, VALID_GAMMA, check_method, x_factor
from hydrodrive.xfactor.kernels import (
    METHOD_CODES,
    NUMERICAL_RTOL,
    eq25_residual,
    ferrari_roots,
    x_by_method,
    x_exact,
    x_numerical,
    x_quartic,
    x_quartic_exact,
    x_quartic_polished,
)
from hydrodrive.xfactor.loaded import x_factor_loaded
from hydrodrive.xfactor.quartic import RootSwitch, eq48_share, quartic_roots, root_switch
from hydrodrive.xfactor.tables import fig11_data, table1, table2

__all__ = [
    "METHODS",
    "METHOD_CODES",
    "NUMERICAL_RTOL",
    "RootSwitch",
    "VALID_GAMMA",
    "check_method",
    "eq25_residual",
    "eq48_share",
    "ferrari_roots",
    "fig11_data",
    "quartic_roots",
    "root_switch",
    "table1",
    "table2",
    "x_by_method",
    "x_exact",
    "x_factor",
    "x_factor_loaded",
    "x_numerical",
    "x_quartic",
    "x_quartic_exact",
    "x_quartic_polished",
]
