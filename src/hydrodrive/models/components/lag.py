"""First-order spool stage (paper eq 5): tau * dx/dt = x_in - x."""

from __future__ import annotations

from numba import njit

from hydrodrive.models.component import Component

LAG = Component(
    "lag", params=("valve.tau",), states=("xs",),
    scales=lambda d, mode: (d.valve.stroke,),
)
_TAU = LAG.param("valve.tau")
_XS = LAG.state("xs")


@njit(cache=True, error_model="numpy", inline="always")
def lag_rhs(x_in, y, s, P, p, dy):
    """Write d(xs)/dt [m/s] of the stage at ``y[s]``; return its position [m] and velocity
    [m/s]. ``x_in`` [m] is the position it follows (the command or the stage before)."""
    xs = y[s + _XS]
    d = (x_in - xs) * (1.0 / P[p + _TAU])
    dy[s + _XS] = d
    return xs, d
