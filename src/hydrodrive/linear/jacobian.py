"""Jacobians of the compiled (float64-only) model: central differences, Richardson-extrapolated.

The compiled kernels cannot be evaluated in complex or dual numbers, so the derivative of
each column is Ridders' method (C. J. F. Ridders, *Accurate computation of F'(x) and
F'(x)F''(x)*, Adv. Eng. Software 4 (1982) 75-76; Press et al., *Numerical Recipes*, 3rd ed.,
§5.7): central differences at steps h, h/c, h/c², … are extrapolated to h → 0 in a
Neville tableau (Richardson extrapolation, each column removing the next even power of h),
and for each entry the estimate with the smallest error estimate is kept. The error estimate
is returned with the derivative; ``tests/test_linear_jacobian.py`` measures the true error
against a 50-digit evaluation of the same model.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

CON = 1.6  # step reduction per tableau row
NTAB = 12  # tableau rows: the smallest step is h0 / CON**(NTAB-1) ≈ h0 / 175


def ridders(fun: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, j: int,
            h0: float, even: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Derivative of the vector function ``fun`` with respect to ``x0[j]``.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> ndarray`` (any units).
    x0 : ndarray
        Point of evaluation.
    j : int
        Index of the variable differentiated.
    h0 : float
        First (largest) step [unit of x0[j]], > 0: a fraction of the length over which
        ``fun`` is smooth.
    even : bool
        True where ``fun`` is smooth (C-infinity) at x0: the central difference's error has
        even powers of h only. False at a point where only the first derivative is
        continuous (the second jumps): each side is smooth, so the error is a series in all
        powers of h, and each tableau column removes the next one.

    Returns
    -------
    (derivative, error_estimate) : ndarray, ndarray
        Per entry of ``fun``'s output, [output unit / unit of x0[j]].
    """
    x0 = np.asarray(x0, dtype=float)

    def central(h: float) -> np.ndarray:
        xp = x0.copy()
        xm = x0.copy()
        xp[j] += h
        xm[j] -= h
        return (fun(xp) - fun(xm)) / (xp[j] - xm[j])

    h = h0
    prev = [central(h)]
    best = prev[0].copy()
    err = np.full(best.shape, np.inf)
    step = CON * CON if even else CON
    for _ in range(1, NTAB):
        h /= CON
        row = [central(h)]
        fac = step
        for k in range(1, len(prev) + 1):
            row.append((row[k - 1] * fac - prev[k - 1]) / (fac - 1.0))
            fac *= step
            e = np.maximum(np.abs(row[k] - row[k - 1]), np.abs(row[k] - prev[k - 1]))
            better = e <= err
            err = np.where(better, e, err)
            best = np.where(better, row[k], best)
        prev = row
    return best, err


def jacobian(fun: Callable[[np.ndarray], np.ndarray], x0: np.ndarray,
             h0: np.ndarray, even=None) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian ``d fun / d x`` at ``x0`` by :func:`ridders`, one column per variable.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> ndarray`` of length m.
    x0 : ndarray
        Point, length n.
    h0 : ndarray
        First step per variable (length n), > 0.
    even : sequence of bool or None
        Per variable, see :func:`ridders`; None = all True.

    Returns
    -------
    (J, err) : ndarray, ndarray
        Both shape (m, n).
    """
    ev = [True] * len(x0) if even is None else list(even)
    cols = [ridders(fun, x0, j, float(h0[j]), ev[j]) for j in range(len(x0))]
    return (np.column_stack([c[0] for c in cols]), np.column_stack([c[1] for c in cols]))
