"""The fundamental two-chamber model (source paper eqs 6-7, 10-15).

Flows into chamber 1 and out of chamber 2, with signed orifice laws so that a pressure above
supply or below tank reverses the flow instead of giving NaN (eqs 6-7 with AV1..AV4 kept
separate, so unequal laps per edge are allowed):

    Q1 = q(A_PA, Ps − P1) − q(A_AT, P1 − PT)
    Q2 = q(A_BT, P2 − PT) − q(A_PB, Ps − P2)

and the pressure build-up (eqs 10-15 written as derivatives, B the effective bulk modulus
of each chamber at its own pressure):

    dP1/dt = B1/V1·(Q1 − A1·v − QL)      dP2/dt = B2/V2·(A2·v − Q2 + QL)

with QL = KL·(P1 − P2) the cross-piston leakage.
"""

from __future__ import annotations

from numba import njit

from hydrodrive.physics.orifice import orifice_flow, transition_pressure


@njit(cache=True, error_model="numpy")
def chamber_flows(
    p1: float,
    p2: float,
    a_pa: float,
    a_bt: float,
    a_at: float,
    a_pb: float,
    ps: float,
    pt: float,
    cd: float,
    rho: float,
    p_tr: float,
    k_re: float = 0.0,
) -> tuple[float, float]:
    """Valve flows Q1 into chamber 1 and Q2 out of chamber 2 [m^3/s] (eqs 6-7).

    Parameters
    ----------
    p1, p2 : float
        Chamber pressures, gauge [Pa].
    a_pa, a_bt, a_at, a_pb : float
        Edge areas P→A, B→T, A→T, P→B [m^2].
    ps, pt : float
        Supply and tank pressure [Pa].
    cd, rho, p_tr : float
        Discharge coefficient [-], density [kg/m^3], laminar transition pressure [Pa].
    k_re : float
        Reynolds-number transition coefficient [Pa·m^4] (physics/orifice.py
        ``transition_pressure``); 0: the fixed ``p_tr`` for every edge.
    """
    if k_re == 0.0:
        q1 = (orifice_flow(a_pa, ps - p1, cd, rho, p_tr)
              - orifice_flow(a_at, p1 - pt, cd, rho, p_tr))
        q2 = (orifice_flow(a_bt, p2 - pt, cd, rho, p_tr)
              - orifice_flow(a_pb, ps - p2, cd, rho, p_tr))
        return q1, q2
    q1 = (orifice_flow(a_pa, ps - p1, cd, rho, transition_pressure(a_pa, p_tr, k_re))
          - orifice_flow(a_at, p1 - pt, cd, rho, transition_pressure(a_at, p_tr, k_re)))
    q2 = (orifice_flow(a_bt, p2 - pt, cd, rho, transition_pressure(a_bt, p_tr, k_re))
          - orifice_flow(a_pb, ps - p2, cd, rho, transition_pressure(a_pb, p_tr, k_re)))
    return q1, q2


@njit(cache=True, error_model="numpy")
def chamber_rhs(
    q1: float,
    q2: float,
    v: float,
    a1: float,
    a2: float,
    v1: float,
    v2: float,
    b1: float,
    b2: float,
    ql: float,
) -> tuple[float, float]:
    """Pressure derivatives dP1/dt, dP2/dt [Pa/s] (eqs 10-15).

    Parameters
    ----------
    q1, q2 : float
        Valve flow into chamber 1 and out of chamber 2 [m^3/s].
    v : float
        Piston velocity [m/s], > 0 extending.
    a1, a2 : float
        Piston and annulus areas [m^2].
    v1, v2 : float
        Chamber volumes [m^3].
    b1, b2 : float
        Effective bulk moduli of the two chambers [Pa].
    ql : float
        Cross-piston leakage from chamber 1 to chamber 2 [m^3/s].
    """
    return b1 / v1 * (q1 - a1 * v - ql), b2 / v2 * (a2 * v - q2 + ql)


@njit(cache=True, error_model="numpy", inline="always")
def chamber_volumes(
    x: float, a1: float, a2: float, stroke: float, v01: float, v02: float
) -> tuple[float, float]:
    """Chamber volumes V1 = V01 + A1·x and V2 = V02 + A2·(stroke − x) [m^3] (eqs 10-15).

    Beyond the stroke (the piston pressing into an end stop) a volume is kept at a floor of
    1e-3·(V01 + V02) + 1e-9 m^3 so that it stays positive.

    Parameters
    ----------
    x : float
        Piston position [m], 0 at the cap end.
    a1, a2 : float
        Piston and annulus areas [m^2].
    stroke : float
        Piston stroke [m].
    v01, v02 : float
        Dead volumes [m^3].
    """
    v1 = v01 + a1 * x
    v2 = v02 + a2 * (stroke - x)
    floor = 1e-3 * (v01 + v02) + 1e-9
    return max(v1, floor), max(v2, floor)
