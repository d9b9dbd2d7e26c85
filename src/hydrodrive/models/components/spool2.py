"""Second-order spool stage: d²x/dt² = wn²·(x_in − x) − 2·zeta·wn·dx/dt.

The paper's eq 2 applied to the spool, as Moog's catalogues give wide-band servovalves. Alone
it is ``valve.order = 2``; after a :mod:`~hydrodrive.models.components.lag` it is the
two-stage valve ``valve.stages = ("lag", "second-order")``: the first-order lag stands for the
pilot (torque motor and flapper-nozzle) and this stage for the main spool, as in Hopsan's
4/3 servovalve (a first-order lag in series with a second-order spool).
"""

from __future__ import annotations

from numba import njit

from hydrodrive.models.component import Component

SPOOL2 = Component(
    "second-order", params=("valve.wn", "valve.zeta"), states=("xs", "vs"),
    scales=lambda d, mode: (d.valve.stroke,
                            d.valve.stroke * max(d.valve.wn, 1.0 / d.valve.tau)),
)
_WN = SPOOL2.param("valve.wn")
_ZETA = SPOOL2.param("valve.zeta")
_XS = SPOOL2.state("xs")
_VS = SPOOL2.state("vs")


@njit(cache=True, error_model="numpy", inline="always")
def spool2_rhs(x_in, y, s, P, p, dy):
    """Write the derivatives of (xs [m], vs [m/s]) at ``y[s:]``; return xs [m], vs [m/s]."""
    xs = y[s + _XS]
    vs = y[s + _VS]
    wn = P[p + _WN]
    dy[s + _XS] = vs
    dy[s + _VS] = wn * wn * (x_in - xs) - 2.0 * P[p + _ZETA] * wn * vs
    return xs, vs
