"""Independent steady states of the drive, for the model validation tests.

Written from the equations (docs/specification.md §2-3, paper eqs 6-7, 17-22, 27) with
scipy's brentq, sharing
no code with hydrodrive's kernels: if a kernel or the linking in ``models/assemblies.py`` is wrong,
these disagree with ``simulate()``.

Steady state at constant spool xs and load F: dP/dt = 0, so the flows equal the displacement
flows, Q1 = A1·v and Q2 = A2·v (eqs 10-15; B and the volumes drop out), and the force balance
eq 27 holds with a = 0: P1·A1 − P2·A2 = F_friction(v) + F.
"""

from __future__ import annotations

import math

from scipy.optimize import brentq


def phi(dp: float, p_tr: float) -> float:
    """Signed orifice law per unit Cd·A·√(2/ρ): dp/(dp² + p_tr²)^¼ (p_tr = 0: sign·√|dp|)."""
    return dp / (dp * dp + p_tr * p_tr) ** 0.25


def phi_inv(y: float, p_tr: float) -> float:
    """Inverse of :func:`phi` for y >= 0 [Pa]."""
    if p_tr == 0.0 or y == 0.0:
        return math.copysign(y * y, y)
    hi = y * y + 2.0 * p_tr
    return brentq(lambda d: phi(d, p_tr) - y, 0.0, hi, xtol=1e-14, rtol=1e-15, maxiter=200)


def friction(v: float, load) -> float:
    """Friction force [N] (load.py's model written out: Stribeck + tanh sign + viscous)."""
    fs = load.coulomb if load.static is None else load.static
    g = load.coulomb + (fs - load.coulomb) * math.exp(-((v / load.v_stribeck) ** 2))
    return g * math.tanh(v / load.v_smooth) + load.viscous * v


def steady(drive, xs: float, force: float, model: str, p_tr: float | None = None):
    """Steady (v [m/s], P1 [Pa], P2 [Pa]) at spool xs outside the underlap (|xs| >= u).

    ``model`` "fundamental": eqs 6-7 for each chamber; "generalised": eqs 21-22 with X = 1
    (extending) or γ² (retracting) and eq 26 (= (1+γ)/2·Q2). ``p_tr`` None uses the drive's
    transition pressure; 0 gives the pure square-root law of the paper (eqs 17-20).
    PT = 0, zero radial clearance and symmetric laps are assumed (as in the tests).
    """
    cyl, fl, su = drive.cylinder, drive.fluid, drive.supply
    assert su.pt == 0.0 and drive.ports.radial_clearance == 0.0 and drive.ports.symmetric
    ptr = fl.p_transition if p_tr is None else p_tr
    a1, a2, ps = cyl.a1, cyl.a2, su.ps
    g = a1 / a2
    u = drive.ports.underlap
    k = fl.cd * math.sqrt(2.0 / fl.rho)
    w = drive.ports.w
    fric = drive.load

    if xs >= u:  # extending: Av1 = w(xs + u), Av2 = 0
        kav = k * w * (xs + u)

        def pressures(v):
            p2 = phi_inv(a2 * v / kav, ptr)  # Q2 = K·Av1·φ(P2) = A2·v
            if model == "fundamental":
                p1 = ps - phi_inv(a1 * v / kav, ptr)  # Q1 = K·Av1·φ(Ps − P1) = A1·v
            else:
                p1 = ps - g * g * p2  # eq 21-22 with X = 1 (eqs 17-18)
            return p1, p2

        v_hi = kav * phi(ps / (g * g), ptr) / a2  # P2 = Ps/γ²: P1 ≈ 0
        lo, hi = 1e-15, v_hi
    elif xs <= -u:  # retracting: Av1 = 0, Av2 = w(u − xs)
        kav = k * w * (u - xs)

        def pressures(v):
            p2 = ps - phi_inv(-a2 * v / kav, ptr)  # Q2 = −K·Av2·φ(Ps − P2) = A2·v
            if model == "fundamental":
                p1 = phi_inv(-a1 * v / kav, ptr)  # Q1 = −K·Av2·φ(P1) = A1·v
            else:
                p1 = g * g * (ps - p2)  # eq 21-22 with X = γ² (eqs 19-20)
            return p1, p2

        v_lo = -kav * phi(ps, ptr) / a2  # P2 = 0
        lo, hi = v_lo, -1e-15
    else:
        raise ValueError("steady() covers the spool outside the underlap only")

    def residual(v):
        p1, p2 = pressures(v)
        return p1 * a1 - p2 * a2 - friction(v, fric) - force

    v = brentq(residual, lo, hi, xtol=1e-16, rtol=1e-14, maxiter=500)
    p1, p2 = pressures(v)
    return v, p1, p2


def blend_deviation(dp: float, p_tr: float) -> float:
    """Relative deficit of the blended orifice flow against the turbulent law, ≈ ¼(p_tr/dp)²."""
    return 1.0 - (1.0 + (p_tr / dp) ** 2) ** -0.25
