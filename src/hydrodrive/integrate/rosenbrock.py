"""Shampine & Reichelt's L-stable Rosenbrock 2(3) pair (the method of MATLAB's ode23s).

L. F. Shampine and M. W. Reichelt, "The MATLAB ODE Suite", *SIAM J. Sci. Comput.* 18(1),
1997, §3.1: d = 1/(2 + √2), e32 = 6 + √2; the Jacobian and ∂f/∂t by forward differences.
Output between steps of this pair is cubic Hermite (:func:`hermite`, third order).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

RD = 1.0 / (2.0 + math.sqrt(2.0))
RE32 = 6.0 + math.sqrt(2.0)
ORDER = 3.0
#: the RHS (placeholder; set per compiled copy by hydrodrive.integrate.bind)
RHS = None
#: forward-difference increment as a fraction of the state [-]: √(float64 eps)
DIFF_REL = 1.4901161193847656e-08


def step(args, t, t_ref, h, tn, y, f0, rtol, atol, wts, jac, eye, yt, k2, k3, k7, fdt,
         y1, err):
    """One Rosenbrock 2(3) step of size h [s] from (t, y) with f0 = dy/dt there.

    Fills y1 (2nd-order solution at tn), k7 = dy/dt(tn, y1) and err (3rd-order error estimate
    [state units]); returns the number of RHS evaluations (n_in_use + 3). Unused states
    (wts = 0) get a zero Jacobian column.
    """
    n = y.shape[0]
    nf = 0
    for j in range(n):
        if wts[j] > 0.0:
            dj = DIFF_REL * max(abs(y[j]), atol[j] / rtol * 1e-3, 1e-12)
            for i in range(n):
                yt[i] = y[i]
            yt[j] += dj
            RHS(t, t_ref, yt, args, k2)
            nf += 1
            for i in range(n):
                jac[i, j] = (k2[i] - f0[i]) / dj
        else:
            for i in range(n):
                jac[i, j] = 0.0
    dt = DIFF_REL * max(abs(t), h, 1e-300)  # > 0 for a sliver at t = 0
    RHS(t + dt, t_ref, y, args, k2)
    for i in range(n):
        fdt[i] = (k2[i] - f0[i]) / dt
    W = eye - (h * RD) * jac
    k1v = np.linalg.solve(W, f0 + (h * RD) * fdt)
    for i in range(n):
        yt[i] = y[i] + 0.5 * h * k1v[i]
    RHS(t + 0.5 * h, t_ref, yt, args, k3)
    k2v = np.linalg.solve(W, k3 - k1v) + k1v
    for i in range(n):
        y1[i] = y[i] + h * k2v[i]
    RHS(tn, t_ref, y1, args, k7)
    k3v = np.linalg.solve(W, k7 - RE32 * (k2v - k3) - 2.0 * (k1v - f0) + (h * RD) * fdt)
    for i in range(n):
        err[i] = h / 6.0 * (k1v[i] - 2.0 * k2v[i] + k3v[i])
    return nf + 3


@njit(cache=True, error_model="numpy", _nrt=False)
def hermite(t0, h, y0, f0, y1, f1, t, out):
    """Cubic Hermite interpolant of one step at time t [s] (t0 <= t <= t0 + h)."""
    th = (t - t0) / h
    h00 = (1.0 + 2.0 * th) * (1.0 - th) ** 2
    h10 = th * (1.0 - th) ** 2
    h01 = th * th * (3.0 - 2.0 * th)
    h11 = th * th * (th - 1.0)
    for i in range(y0.shape[0]):
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i]
