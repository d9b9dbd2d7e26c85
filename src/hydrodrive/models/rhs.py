"""The compiled right-hand side: valve → ports → actuator (generalised or fundamental) → load.

The components are linked here, once, into one numba function of the packed arrays of
:mod:`hydrodrive.models.layout` (built by :mod:`hydrodrive.models.system`). Each line calls
one component kernel of :mod:`hydrodrive.physics`, which names its equation.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hydrodrive.commands import controller_output, signal_value
from hydrodrive.models.layout import (
    I_FSIGNAL,
    I_MODEL,
    I_ORDER,
    I_XMETHOD,
    I_XRATE,
    O_AV1,
    O_AV2,
    O_P1,
    O_P2,
    O_PLE,
    O_POS,
    O_Q1,
    O_Q2,
    O_U,
    O_VEL,
    O_X,
    O_XS,
    P_A1,
    P_A2,
    P_AE,
    P_AIR,
    P_BULK,
    P_CD,
    P_CLEAR,
    P_COUL,
    P_CSTOP,
    P_FEXT,
    P_GAIN,
    P_GAMMA,
    P_KLEAK,
    P_KSTOP,
    P_LAP_AT,
    P_LAP_BT,
    P_LAP_PA,
    P_LAP_PB,
    P_MASS,
    P_PCAV,
    P_PS,
    P_PT,
    P_PTR,
    P_RHO,
    P_SSTROKE,
    P_STAT,
    P_STROKE,
    P_TAU,
    P_V01,
    P_V02,
    P_VISC,
    P_VSMOOTH,
    P_VSTR,
    P_W,
    P_WN,
    P_ZETA,
    S_IE,
    S_PA,
    S_PB,
    S_V,
    S_VS,
    S_X,
    S_XS,
)
from hydrodrive.physics.actuator import chamber_pressures, load_flow, ple_rhs
from hydrodrive.physics.chambers import chamber_flows, chamber_rhs
from hydrodrive.physics.fluid import bulk_modulus, cavitation_relaxation
from hydrodrive.physics.load import endstop, friction
from hydrodrive.physics.ports import port_areas
from hydrodrive.physics.valve import spool_command, valve_rhs
from hydrodrive.xfactor.kernels import x_by_method


@njit(cache=True, error_model="numpy", inline="always")
def _spool_areas(xs, P):
    """Edge areas at spool position xs (clipped to the spool stroke: the spool's stops)."""
    s = P[P_SSTROKE]
    xc = min(max(xs, -s), s)
    return port_areas(
        xc, P[P_W], P[P_LAP_PA], P[P_LAP_BT], P[P_LAP_AT], P[P_LAP_PB], P[P_CLEAR]
    )


@njit(cache=True, error_model="numpy", inline="always")
def _x_factor_at(xs, P, IP):
    """Av1, Av2 (averaged over the two edges of each pair) and X at spool position xs."""
    a_pa, a_bt, a_at, a_pb = _spool_areas(xs, P)
    av1 = 0.5 * (a_pa + a_bt)
    av2 = 0.5 * (a_at + a_pb)
    return av1, av2, x_by_method(av1, av2, P[P_GAMMA], IP[I_XMETHOD])


@njit(cache=True, error_model="numpy", inline="always")
def _command(t, t_ref, y, terms, table, ctrl):
    """Valve voltage u [V] and the controller-integral derivative."""
    ref = signal_value(t, t_ref, terms, table)
    mode = ctrl[0]
    meas = y[S_X] if mode == 1.0 else y[S_V]
    return controller_output(ctrl, ref, meas, y[S_IE])


@njit(cache=True, error_model="numpy", inline="always")
def _volumes(x, P):
    """Chamber volumes V1, V2 [m^3], kept positive beyond the stroke (end-stop penetration)."""
    v1 = P[P_V01] + P[P_A1] * x
    v2 = P[P_V02] + P[P_A2] * (P[P_STROKE] - x)
    floor = 1e-3 * (P[P_V01] + P[P_V02]) + 1e-9
    return max(v1, floor), max(v2, floor)


@njit(cache=True, error_model="numpy", inline="always")
def _hydraulics(t, t_ref, y, P, IP, terms, table, ctrl):
    """Everything algebraic at (t, y): command, areas, X, pressures, flows.

    Returns u, dIE, av1, av2, X, p1, p2, ple, q1, q2, dpa, dpb, force [N on the piston].
    """
    u, die = _command(t, t_ref, y, terms, table, ctrl)
    xs = y[S_XS]
    x = y[S_X]
    v = y[S_V]
    ps, pt = P[P_PS], P[P_PT]
    psr = ps - pt
    gamma = P[P_GAMMA]
    v1, v2 = _volumes(x, P)
    cd, rho, ptr = P[P_CD], P[P_RHO], P[P_PTR]
    if IP[I_MODEL] == 0:
        # generalised model (SPEC §3, eqs 21-26)
        ple = y[S_PA]
        av1, av2, X = _x_factor_at(xs, P, IP)
        p1r, p2r = chamber_pressures(ple, X, gamma, psr)
        p1 = pt + p1r
        p2 = pt + p2r
        b1 = bulk_modulus(p1, P[P_BULK], P[P_AIR], P[P_PCAV])
        b2 = bulk_modulus(p2, P[P_BULK], P[P_AIR], P[P_PCAV])
        ql = P[P_KLEAK] * (p1 - p2)
        qle = load_flow(av1, av2, p2r, gamma, psr, cd, rho, ptr) - ql
        dxdt = 0.0
        if IP[I_XRATE] == 1:
            # X-rate compressibility term (SPEC §3): dX/dt = dX/dxs · dxs/dt
            # central difference over 1e-3 of the lap. A zero-lapped valve has no length
            # scale of its own (X jumps at null without clearance), nor in effect has a lap
            # far below the spool stroke (a 1e-58 m lap is a jump too): there the span
            # blends to 1e-3 of the spool stroke, which spreads the jump's impulse over a
            # resolvable 0.5 µm of spool travel. The blend is continuous in the lap and
            # ends at a lap of 1 % of the stroke (2.54 µm for the preset: its 4.5 µm
            # underlap keeps h = 1e-3·lap).
            lap = max(abs(P[P_LAP_PA]), abs(P[P_LAP_AT]))
            stroke = P[P_SSTROKE]
            h = 1e-3 * (lap + stroke * max(0.0, 1.0 - 100.0 * lap / stroke))
            xc = spool_command(u, P[P_GAIN], P[P_SSTROKE])
            dxs, _ = valve_rhs(xc, xs, y[S_VS], IP[I_ORDER], P[P_TAU], P[P_WN], P[P_ZETA])
            # The derivative is taken of the exact X whatever the X method: the paper's
            # quartic is off by ~1e-3 near the underlap ends and more beyond them (r -> 0 or ∞
            # with a radial clearance; docs/xfactor.md), and the 1/h of this difference
            # turned that into RHS noise that stalled the integrator.
            pp = _spool_areas(xs + h, P)
            pm = _spool_areas(xs - h, P)
            xp = x_by_method(0.5 * (pp[0] + pp[1]), 0.5 * (pp[2] + pp[3]), gamma, 0)
            xm = x_by_method(0.5 * (pm[0] + pm[1]), 0.5 * (pm[2] + pm[3]), gamma, 0)
            dxdt = (xp - xm) / (2.0 * h) * dxs
        dpa = ple_rhs(qle, v, P[P_AE], gamma, v1, v2, b1, b2, psr, dxdt)
        dpb = 0.0
        q2 = 2.0 * qle / (1.0 + gamma)
        q1 = gamma * q2
        force = ple * P[P_AE] + pt * (P[P_A1] - P[P_A2])
    else:
        # fundamental two-chamber model (SPEC §2, eqs 6-7, 10-15)
        p1 = y[S_PA]
        p2 = y[S_PB]
        a_pa, a_bt, a_at, a_pb = _spool_areas(xs, P)
        av1 = 0.5 * (a_pa + a_bt)
        av2 = 0.5 * (a_at + a_pb)
        X = np.nan
        q1, q2 = chamber_flows(p1, p2, a_pa, a_bt, a_at, a_pb, ps, pt, cd, rho, ptr)
        b1 = bulk_modulus(p1, P[P_BULK], P[P_AIR], P[P_PCAV])
        b2 = bulk_modulus(p2, P[P_BULK], P[P_AIR], P[P_PCAV])
        ql = P[P_KLEAK] * (p1 - p2)
        dpa, dpb = chamber_rhs(q1, q2, v, P[P_A1], P[P_A2], v1, v2, b1, b2, ql)
        dpa += cavitation_relaxation(p1, P[P_PCAV])
        dpb += cavitation_relaxation(p2, P[P_PCAV])
        ple = ((p1 - pt) * P[P_A1] - (p2 - pt) * P[P_A2]) / P[P_AE]
        force = p1 * P[P_A1] - p2 * P[P_A2]
    return u, die, av1, av2, X, p1, p2, ple, q1, q2, dpa, dpb, force


# _nrt=False: rhs allocates nothing, so it needs no reference counting; without it every call
# from the integrator paid an atomic incref/decref per array argument (8 arrays), which
# profiling (perf + gdb sampling) showed as ~45 % of the run time.
@njit(cache=True, error_model="numpy", _nrt=False)
def rhs(t, t_ref, y, P, IP, terms, table, fterms, ftable, ctrl, dy):
    """dy/dt of the linked drive at time t [s] (``t_ref`` selects the command's piece).

    Load (eq 27): m·dv/dt = P1·A1 − P2·A2 − F_friction(v) − F_ext + F_endstop(x, v).
    """
    u, die, av1, av2, X, p1, p2, ple, q1, q2, dpa, dpb, force = _hydraulics(
        t, t_ref, y, P, IP, terms, table, ctrl
    )
    xc = spool_command(u, P[P_GAIN], P[P_SSTROKE])
    dxs, dvs = valve_rhs(xc, y[S_XS], y[S_VS], IP[I_ORDER], P[P_TAU], P[P_WN], P[P_ZETA])
    x = y[S_X]
    v = y[S_V]
    fext = P[P_FEXT]
    if IP[I_FSIGNAL] == 1:
        fext += signal_value(t, t_ref, fterms, ftable)
    ff = friction(v, P[P_COUL], P[P_VISC], P[P_STAT], P[P_VSTR], P[P_VSMOOTH])
    fs = endstop(x, v, P[P_STROKE], P[P_KSTOP], P[P_CSTOP])
    dy[S_XS] = dxs
    dy[S_VS] = dvs
    dy[S_X] = v
    dy[S_V] = (force - ff - fext + fs) * (1.0 / P[P_MASS])
    dy[S_PA] = dpa
    dy[S_PB] = dpb
    dy[S_IE] = die


@njit(cache=True, error_model="numpy", inline="always")
def outputs(t, t_ref, y, P, IP, terms, table, ctrl, out):
    """Fill ``out`` (layout.OUTPUTS order) with the algebraic outputs at (t, y)."""
    u, die, av1, av2, X, p1, p2, ple, q1, q2, dpa, dpb, force = _hydraulics(
        t, t_ref, y, P, IP, terms, table, ctrl
    )
    out[O_U] = u
    out[O_XS] = y[S_XS]
    out[O_AV1] = av1
    out[O_AV2] = av2
    out[O_X] = X
    out[O_POS] = y[S_X]
    out[O_VEL] = y[S_V]
    out[O_P1] = p1
    out[O_P2] = p2
    out[O_PLE] = ple
    out[O_Q1] = q1
    out[O_Q2] = q2


@njit(cache=True, error_model="numpy")
def outputs_many(ts, trefs, ys, P, IP, terms, table, ctrl):
    """Outputs for every row of ``ys`` (shape (n, N_STATES)) → array (n, N_OUT)."""
    n = ts.shape[0]
    res = np.empty((n, 12))
    for i in range(n):
        outputs(ts[i], trefs[i], ys[i], P, IP, terms, table, ctrl, res[i])
    return res


@njit(cache=True, error_model="numpy", _nrt=False)
def rhs_packed(t, t_ref, y, args, dy):
    """:func:`rhs` in the integrator's contract ``rhs(t, t_ref, y, args, dydt)``
    (:mod:`hydrodrive.integrate`), ``args`` = ``System.args``."""
    rhs(t, t_ref, y, args[0], args[1], args[2], args[3], args[4], args[5], args[6], dy)
