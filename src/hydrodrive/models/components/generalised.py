"""Leaney's generalised actuator: one pressure state PLE and the X factor (paper eqs 16-26).

The chamber pressures are algebraic (eqs 21-22) in PLE and X; X comes from the port openings
(eq 25, by the method chosen with the switch ``x_method``, :mod:`hydrodrive.xfactor`). The
method "loaded" solves the same flow balance with the run's own load kept, c = ½(1+γ)·PLE/Ps
at the current PLE (:mod:`hydrodrive.xfactor.loaded`; docs/xfactor.md, "The X factor under
load"), so that the steady state is the fundamental model's. The switch ``x_rate`` adds the
compressibility flow of the moving X (docs/models.md, "X-rate term"; not in the paper); with
"loaded" it differentiates the loaded X along the spool at fixed PLE.
"""

from __future__ import annotations

from numba import njit

from hydrodrive.models.component import Component
from hydrodrive.models.components import cylinder, fluid, ports
from hydrodrive.physics.actuator import chamber_pressures, load_flow, ple_rhs
from hydrodrive.xfactor.kernels import LOADED, x_by_method_loaded

GENERALISED = Component(
    "generalised",
    params=("supply.ps", "supply.pt", "cylinder.gamma", "cylinder.ae"),
    states=("ple",),
    outputs=("X", "p1", "p2", "ple", "q1", "q2"),
    switches=("x_method", "x_rate"),
    scales=lambda d, mode: (d.supply.ps,),
)
_PS = GENERALISED.param("supply.ps")
_PT = GENERALISED.param("supply.pt")
_GAMMA = GENERALISED.param("cylinder.gamma")
_AE = GENERALISED.param("cylinder.ae")
_PLE = GENERALISED.state("ple")
_XMETHOD = GENERALISED.switch("x_method")
_XRATE = GENERALISED.switch("x_rate")


@njit(cache=True, error_model="numpy", inline="always")
def _x_rate_at(xs, P, pp, gamma, code, c):
    """X [-] the X-rate term differentiates at spool position xs [m]: the loaded X at the
    fixed normalised load c [-] for "loaded", else the exact X (eq 25)."""
    a = ports.areas(xs, P, pp)
    return x_by_method_loaded(0.5 * (a[0] + a[1]), 0.5 * (a[2] + a[3]), gamma,
                              LOADED if code == LOADED else 0, c)


@njit(cache=True, error_model="numpy", inline="always")
def generalised_rhs(xs, dxs, x, v, y, s, P, p, pp, pf, pc, IP, i, dy):
    """Write dPLE/dt [Pa/s] at ``y[s]`` (eqs 23-24) for spool position xs [m] moving at
    dxs [m/s] and piston position x [m], velocity v [m/s]; ``pp``, ``pf``, ``pc`` are the
    parameter blocks of the ports, the fluid and the cylinder.

    Returns av1, av2 [m^2], X [-], p1, p2, ple [Pa], q1, q2 [m^3/s] and the hydraulic force
    on the piston [N].
    """
    ps, pt = P[p + _PS], P[p + _PT]
    psr = ps - pt
    gamma = P[p + _GAMMA]
    v1, v2 = cylinder.volumes(x, P, pc)
    cd, rho, ptr = P[pf + fluid.CD], P[pf + fluid.RHO], P[pf + fluid.PTR]
    ple = y[s + _PLE]
    a_pa, a_bt, a_at, a_pb = ports.areas(xs, P, pp)
    av1 = 0.5 * (a_pa + a_bt)
    av2 = 0.5 * (a_at + a_pb)
    code = IP[i + _XMETHOD]
    c = 0.5 * (1.0 + gamma) * ple / psr  # the load of the loaded balance (docs/xfactor.md)
    X = x_by_method_loaded(av1, av2, gamma, code, c)
    p1r, p2r = chamber_pressures(ple, X, gamma, psr)  # eqs 21-22
    p1 = pt + p1r
    p2 = pt + p2r
    b1 = fluid.bulk(p1, P, pf)
    b2 = fluid.bulk(p2, P, pf)
    a1, a2 = P[pc + cylinder.A1], P[pc + cylinder.A2]
    ql = P[pc + cylinder.KLEAK] * (p1 - p2)
    kre = P[pf + fluid.KRE]
    if kre > 0.0:  # each opening's Reynolds-number transition
        qle = load_flow(av1, av2, p2r, gamma, psr, cd, rho, ptr, kre) - ql
    else:
        qle = load_flow(av1, av2, p2r, gamma, psr, cd, rho, ptr) - ql  # eq 26
    dxdt = 0.0
    if IP[i + _XRATE] == 1:
        # dX/dt = dX/dxs · dxs/dt by a central difference over 1e-3 of the lap. A zero-lapped
        # valve has no length scale of its own (X jumps at null without clearance), nor in
        # effect has a lap far below the spool stroke (a 1e-58 m lap is a jump too): there
        # the span blends to 1e-3 of the spool stroke, which spreads the jump's impulse over
        # a resolvable 0.5 µm of spool travel. The blend is continuous in the lap and ends
        # at a lap of 1 % of the stroke (2.54 µm for the preset: its 4.5 µm underlap keeps
        # h = 1e-3·lap). The derivative is taken of the exact X whatever the X method: the
        # paper's quartic is off by ~1e-3 near the underlap ends (docs/xfactor.md), and the
        # 1/h of the difference would turn that into RHS noise that stalls the integrator.
        # "loaded" is differentiated itself, at fixed PLE: dX/dt = ∂X/∂xs·dxs/dt without the
        # ∂X/∂PLE·dPLE/dt part, which would make eq 23 implicit in dPLE/dt.
        lap = ports.largest_lap(P, pp)
        stroke = ports.spool_stroke(P, pp)
        h = 1e-3 * (lap + stroke * max(0.0, 1.0 - 100.0 * lap / stroke))
        xp = _x_rate_at(xs + h, P, pp, gamma, code, c)
        xm = _x_rate_at(xs - h, P, pp, gamma, code, c)
        dxdt = (xp - xm) / (2.0 * h) * dxs
    ae = P[p + _AE]
    dy[s + _PLE] = ple_rhs(qle, v, ae, gamma, v1, v2, b1, b2, psr, dxdt)  # eqs 23-24
    q2 = 2.0 * qle / (1.0 + gamma)
    q1 = gamma * q2
    force = ple * ae + pt * (a1 - a2)
    return av1, av2, X, p1, p2, ple, q1, q2, force
