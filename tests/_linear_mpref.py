"""A 50-digit pure-Python (mpmath) copy of the model equations, for checking Jacobians.

Written from docs/models.md and the paper's equations (fundamental: eqs 6-7, 10-15, 27;
generalised: eqs 21-27 with the exact X closed form of docs/xfactor.md), independently of
the compiled kernels: the linear analysis differentiates the compiled RHS in float64, and
this copy, differentiated by mpmath at 50 digits, is the reference its error is measured
against. No end-stop contact, first-order valve, no X-rate term.
"""

from __future__ import annotations

import mpmath as mp

mp.mp.dps = 50
ALPHA_NUCLEI = mp.mpf("1e-5")
P_SMOOTH = mp.mpf(100)


def _orifice(a, dp, cd, rho, ptr):
    return cd * a * mp.sqrt(2 / rho) * dp / mp.sqrt(mp.sqrt(dp * dp + ptr * ptr))


def _bulk(p, d):
    pc = mp.mpf(d.fluid.p_cav)
    z = (p - pc) / P_SMOOTH
    pg = p - pc if z > 30 else P_SMOOTH * mp.log1p(mp.exp(z))
    c = (mp.mpf(d.fluid.air_fraction) + ALPHA_NUCLEI) * (-pc)
    return pg * (pg + c) / (pg * pg / mp.mpf(d.fluid.bulk) + c)


def _edge(o, w, c):
    # docs/models.md (physics/ports.py): w·max(o, 0) without clearance; with clearance c,
    # w·√(o² + c²) open and w·c²/√(o² + c²) overlapped
    if c == 0:
        return w * max(o, 0)
    h = mp.sqrt(o * o + c * c)
    return w * h if o >= 0 else w * c * c / h


def _areas(xs, d):
    w, c = mp.mpf(d.ports.w), mp.mpf(d.ports.radial_clearance)
    la, lb, lc, ld = (mp.mpf(e) for e in d.ports.edge_laps)
    return [_edge(o, w, c) for o in (xs + la, xs + lb, lc - xs, ld - xs)]


def x_exact(r, gamma):
    t = mp.sqrt(gamma)
    num = (r**4 * (t**6 + 1) + 2 * r**3 * t**3 + r**2 * (t**6 - 1) * (t**4 - 1)
           + 2 * r * t**7 + t**10 + t**4
           + 2 * r * t**2 * (r * t**3 + 1)
           * mp.sqrt(r**2 * (t**6 - t**2 + 1) + 2 * r * t**3 + t**6 - t**4 + 1))
    return num / ((r**2 + 1) * (r**2 * (t**6 + 1) + 4 * r * t**3 + t**6 + 1))


def rhs(d, model, z, w):
    """dz/dt for z = (xs, x, v, p1, p2) or (xs, x, v, ple), w = (u, force)."""
    z = [mp.mpf(a) for a in z]
    u, fext = (mp.mpf(a) for a in w)
    cy, lo, fl, su = d.cylinder, d.load, d.fluid, d.supply
    a1, a2 = mp.mpf(cy.a1), mp.mpf(cy.a2)
    ps, pt = mp.mpf(su.ps), mp.mpf(su.pt)
    cd, rho, ptr = mp.mpf(fl.cd), mp.mpf(fl.rho), mp.mpf(fl.p_transition)
    xs, x, v = z[0], z[1], z[2]
    smax = mp.mpf(d.valve.stroke)
    xc = min(max(mp.mpf(d.valve.gain) * u, -smax), smax)
    dxs = (xc - xs) / mp.mpf(d.valve.tau)
    v1 = mp.mpf(cy.v01) + a1 * x
    v2 = mp.mpf(cy.v02) + a2 * (mp.mpf(cy.stroke) - x)
    a_pa, a_bt, a_at, a_pb = _areas(xs, d)
    kl = mp.mpf(cy.leakage)
    gamma = a1 / a2
    if model == "fundamental":
        p1, p2 = z[3], z[4]
        q1 = _orifice(a_pa, ps - p1, cd, rho, ptr) - _orifice(a_at, p1 - pt, cd, rho, ptr)
        q2 = _orifice(a_bt, p2 - pt, cd, rho, ptr) - _orifice(a_pb, ps - p2, cd, rho, ptr)
        ql = kl * (p1 - p2)
        dp = [_bulk(p1, d) / v1 * (q1 - a1 * v - ql), _bulk(p2, d) / v2 * (a2 * v - q2 + ql)]
        force = p1 * a1 - p2 * a2
    else:
        ple = z[3]
        av1, av2 = (a_pa + a_bt) / 2, (a_at + a_pb) / 2
        X = 1 if av2 == 0 else (gamma**2 if av1 == 0 else x_exact(av1 / av2, gamma))
        g3 = 1 + gamma**3
        h = (1 + gamma) / 2 * ple
        p1r, p2r = (X * (ps - pt) + gamma**2 * h) / g3, (X * gamma * (ps - pt) - h) / g3
        b1, b2 = _bulk(pt + p1r, d), _bulk(pt + p2r, d)
        qle = (1 + gamma) / 2 * (_orifice(av1, p2r, cd, rho, ptr)
                                 - _orifice(av2, ps - pt - p2r, cd, rho, ptr)) - kl * (p1r - p2r)
        ae = (a1 + a2) / 2
        # eqs 23-24 with each chamber's own bulk modulus (V1/B1, V2/B2)
        c1, c2 = v1 / b1, v2 / b2
        dp = [4 * g3 * (qle - ae * v) / ((1 + gamma) * (gamma**2 * c1 + c2))]
        force = ple * ae + pt * (a1 - a2)
    ff = mp.mpf(lo.coulomb) * mp.tanh(v / mp.mpf(lo.v_smooth)) + mp.mpf(lo.viscous) * v
    dv = (force - ff - fext) / mp.mpf(lo.mass)
    return [dxs, v, dv, *dp]


def jacobian(d, model, z, w):
    """50-digit Jacobian d rhs / d (z, w) by mpmath.diff (columns: states, then inputs)."""
    zw = [mp.mpf(float(a)) for a in (*z, *w)]
    n = len(z)
    out = []
    for i in range(n):
        row = []
        for j in range(len(zw)):
            def fj(t, i=i, j=j):
                arg = list(zw)
                arg[j] = t
                return rhs(d, model, arg[:n], arg[n:])[i]
            row.append(mp.diff(fj, zw[j]))
        out.append(row)
    return out
