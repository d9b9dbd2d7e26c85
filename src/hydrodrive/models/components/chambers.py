"""The fundamental two-chamber actuator: P1 and P2 as states (paper eqs 6-7, 10-15).

Each chamber has the effective bulk modulus at its own pressure and the cavitation
relaxation of physics/fluid.py, which returns a pressure an integration step drove below
p_cav back to it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hydrodrive.models.component import Component
from hydrodrive.models.components import cylinder, fluid, ports
from hydrodrive.physics.chambers import chamber_flows, chamber_rhs
from hydrodrive.physics.fluid import cavitation_relaxation

CHAMBERS = Component(
    "chambers",
    params=("supply.ps", "supply.pt", "cylinder.ae"),
    states=("p1", "p2"),
    outputs=("X", "p1", "p2", "ple", "q1", "q2"),
    scales=lambda d, mode: (d.supply.ps, d.supply.ps),
)
_PS = CHAMBERS.param("supply.ps")
_PT = CHAMBERS.param("supply.pt")
_AE = CHAMBERS.param("cylinder.ae")
_P1 = CHAMBERS.state("p1")
_P2 = CHAMBERS.state("p2")


@njit(cache=True, error_model="numpy", inline="always")
def chambers_rhs(xs, x, v, y, s, P, p, pp, pf, pc, dy):
    """Write dP1/dt, dP2/dt [Pa/s] at ``y[s:]`` (eqs 10-15) for spool position xs [m] and
    piston position x [m], velocity v [m/s]; ``pp``, ``pf``, ``pc``: the parameter blocks
    of the ports, the fluid and the cylinder.

    Returns av1, av2 [m^2], X (NaN: this model has none), p1, p2, ple [Pa] (eq 16), q1, q2
    [m^3/s] and the hydraulic force on the piston [N].
    """
    ps, pt = P[p + _PS], P[p + _PT]
    p1 = y[s + _P1]
    p2 = y[s + _P2]
    v1, v2 = cylinder.volumes(x, P, pc)
    a_pa, a_bt, a_at, a_pb = ports.areas(xs, P, pp)
    av1 = 0.5 * (a_pa + a_bt)
    av2 = 0.5 * (a_at + a_pb)
    cd, rho, ptr, kre = P[pf + fluid.CD], P[pf + fluid.RHO], P[pf + fluid.PTR], P[pf + fluid.KRE]
    if kre > 0.0:  # each opening's Reynolds-number transition (one test per call, not per edge)
        q1, q2 = chamber_flows(p1, p2, a_pa, a_bt, a_at, a_pb, ps, pt, cd, rho, ptr, kre)
    else:  # eqs 6-7
        q1, q2 = chamber_flows(p1, p2, a_pa, a_bt, a_at, a_pb, ps, pt, cd, rho, ptr)
    b1 = fluid.bulk(p1, P, pf)
    b2 = fluid.bulk(p2, P, pf)
    a1, a2 = P[pc + cylinder.A1], P[pc + cylinder.A2]
    ql = P[pc + cylinder.KLEAK] * (p1 - p2)
    dpa, dpb = chamber_rhs(q1, q2, v, a1, a2, v1, v2, b1, b2, ql)
    pcav = P[pf + fluid.PCAV]
    dy[s + _P1] = dpa + cavitation_relaxation(p1, pcav)
    dy[s + _P2] = dpb + cavitation_relaxation(p2, pcav)
    ple = ((p1 - pt) * a1 - (p2 - pt) * a2) / P[p + _AE]
    force = p1 * a1 - p2 * a2
    return av1, av2, np.nan, p1, p2, ple, q1, q2, force
