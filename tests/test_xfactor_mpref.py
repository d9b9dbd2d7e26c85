"""High-precision references for the X-factor tests (mpmath, 40 digits)."""

from __future__ import annotations

import mpmath as mp

DPS = 40


def mp_eq25(av1: float, av2: float, gamma: float) -> mp.mpf:
    """Root of eq 25 in [1, γ²] by a bracketed 40-digit solve (the fsolve reference)."""
    with mp.workdps(DPS):
        a1, a2, g = mp.mpf(av1), mp.mpf(av2), mp.mpf(gamma)
        if a2 == 0:
            return mp.mpf(1)
        if a1 == 0:
            return g**2
        lo, hi = sorted((mp.mpf(1), g**2))
        if lo == hi:
            return lo
        w1, w2 = (1, a2 / a1) if a1 >= a2 else (a1 / a2, 1)
        k = 1 + g**3

        def f(x):
            return (
                w1 * mp.sqrt(k - x)
                - w2 * mp.sqrt(x)
                - g * (w1 * mp.sqrt(x * g) - w2 * mp.sqrt(k - x * g))
            )

        flo, fhi = f(lo), f(hi)
        if flo == 0:
            return lo
        if fhi == 0:
            return hi
        # bisection to a coarse bracket, then Anderson's bracketing solver
        for _ in range(60):
            mid = (lo + hi) / 2
            fm = f(mid)
            if (fm > 0) == (flo > 0):
                lo, flo = mid, fm
            else:
                hi, fhi = mid, fm
        return mp.findroot(f, (lo, hi), solver="anderson", tol=mp.mpf(10) ** (-2 * DPS + 10))


def mp_ferrari(r, gamma):
    """Eq 40-45 and eq 43 (the package's sign convention) at 40 digits: (X1, X2, X3, X4)."""
    with mp.workdps(DPS):
        r, g = mp.mpf(r), mp.mpf(gamma)
        k = 1 + g**3
        m = k * (r / 2 - g**2 / (2 * r))
        n = k * (r / 2 - 1 / (2 * r))
        p = n * n + 1 + g**6
        q = 2 * m * n + (1 + g**5) * k
        h = m * m
        a4 = p * p - 4 * g**6
        a3 = 4 * g**5 * (1 + g) * k - 2 * p * q
        a2 = 2 * p * h + q * q - 4 * g**5 * k * k
        a1 = -2 * q * h
        a0 = h * h
        a, b, c, d = a3 / a4, a2 / a4, a1 / a4, a0 / a4
        u = a * a / 4 - 2 * b / 3
        z0 = b * b - 3 * a * c + 12 * d
        z1 = 2 * b**3 - 9 * a * b * c + 27 * a * a * d + 27 * c * c - 72 * b * d
        lz = mp.cbrt((z1 + mp.sqrt(mp.mpc(z1 * z1 - 4 * z0**3))) / 2)
        v = lz / 3 + z0 / (3 * lz)
        sq = mp.sqrt(u + v)
        w = (a**3 - 4 * a * b + 8 * c) / (4 * sq)
        rp, rm = mp.sqrt(2 * u - v + w), mp.sqrt(2 * u - v - w)
        return (
            -a / 4 + sq / 2 - rm / 2,
            -a / 4 + sq / 2 + rm / 2,
            -a / 4 - sq / 2 - rp / 2,
            -a / 4 - sq / 2 + rp / 2,
        )
