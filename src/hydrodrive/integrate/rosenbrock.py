"""Shampine & Reichelt's L-stable Rosenbrock 2(3) pair (the method of MATLAB's ode23s).

L. F. Shampine and M. W. Reichelt, "The MATLAB ODE Suite", *SIAM J. Sci. Comput.* 18(1),
1997, §3.1: d = 1/(2 + √2), e32 = 6 + √2; the Jacobian and ∂f/∂t by forward differences.
Output between steps of this pair is cubic Hermite (:func:`hermite`, third order).

The three linear systems of a step share W = I − h·d·J: it is factored once per step
(:func:`lu_factor`, Gaussian elimination with partial pivoting) and each system is two
triangular solves (:func:`lu_solve`), in plain loops — the drive has at most 8 states.
LAPACK through ``np.linalg.solve`` refactored W three times a step (the pair was 2.2-2.4×
slower) and its numba bindings added ~4 s to the first compile (docs/benchmarks.md,
"Start-up").
"""

from __future__ import annotations

import math

from numba import njit

RD = 1.0 / (2.0 + math.sqrt(2.0))
RE32 = 6.0 + math.sqrt(2.0)
ORDER = 3.0
#: the RHS (placeholder; set per compiled copy by hydrodrive.integrate.bind)
RHS = None
#: forward-difference increment as a fraction of the state [-]: √(float64 eps)
DIFF_REL = 1.4901161193847656e-08


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def lu_factor(a, piv):
    """Factor the square matrix ``a`` in place as P·a = L·U (unit lower L below the
    diagonal, U on and above it), row interchanges in ``piv``.

    Golub & Van Loan, *Matrix Computations* (4th ed., 2013), Algorithm 3.4.1 (Gaussian
    elimination with partial pivoting). A zero pivot is left in place: the solve then gives
    inf/NaN, which the step control rejects as a non-finite trial state.
    """
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        d = a[k, k]
        for i in range(k + 1, n):
            a[i, k] /= d
            m = a[i, k]
            for j in range(k + 1, n):
                a[i, j] -= m * a[k, j]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def lu_solve(lu, piv, x):
    """Solve (P·a)·z = P·x in place in ``x`` with the factors of :func:`lu_factor`
    (forward then back substitution; Golub & Van Loan, Algorithms 3.1.1-3.1.2)."""
    n = lu.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = x[k]
            x[k] = x[p]
            x[p] = tmp
    for i in range(n):
        acc = x[i]
        for j in range(i):
            acc -= lu[i, j] * x[j]
        x[i] = acc
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, n):
            acc -= lu[i, j] * x[j]
        x[i] = acc / lu[i, i]


def step(args, t, t_ref, h, tn, y, f0, rtol, atol, wts, jac, piv, yt, k2, k3, k7, fdt,
         y1, err, k1v, k2v, k3v):
    """One Rosenbrock 2(3) step of size h [s] from (t, y) with f0 = dy/dt there.

    Fills y1 (2nd-order solution at tn), k7 = dy/dt(tn, y1) and err (3rd-order error estimate
    [state units]); returns the number of RHS evaluations (n_in_use + 3). Unused states
    (wts = 0) get a zero Jacobian column. ``jac`` is overwritten by the factors of
    W = I − h·d·J, ``piv`` by its row interchanges; k1v, k2v, k3v are work vectors.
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
    for i in range(n):  # W = I - h d J, in place of J
        for j in range(n):
            jac[i, j] = (1.0 if i == j else 0.0) - (h * RD) * jac[i, j]
    lu_factor(jac, piv)
    for i in range(n):
        k1v[i] = f0[i] + (h * RD) * fdt[i]
    lu_solve(jac, piv, k1v)
    for i in range(n):
        yt[i] = y[i] + 0.5 * h * k1v[i]
    RHS(t + 0.5 * h, t_ref, yt, args, k3)
    for i in range(n):
        k2v[i] = k3[i] - k1v[i]
    lu_solve(jac, piv, k2v)
    for i in range(n):
        k2v[i] += k1v[i]
        y1[i] = y[i] + h * k2v[i]
    RHS(tn, t_ref, y1, args, k7)
    for i in range(n):
        k3v[i] = k7[i] - RE32 * (k2v[i] - k3[i]) - 2.0 * (k1v[i] - f0[i]) + (h * RD) * fdt[i]
    lu_solve(jac, piv, k3v)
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
