"""Dormand & Prince's explicit 5(4) pair: one step, its stiffness test and its dense output.

Coefficients of Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*
(2nd ed., Springer 1993), §II.5, Table 5.2 (FSAL: the 7th stage is dy/dt at the new state);
continuous extension of order 4 from §II.6 (Dormand & Prince 1986, Shampine 1986), in the
form of Hairer's code dopri5 (``CONTD5``); stiffness test of dopri5 (§IV.2 of part II:
h·|λ| estimated from stages 6 and 7).
"""

from __future__ import annotations

import math

from numba import njit

C2, C3, C4, C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = (
    9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
)
A71, A73, A74, A75, A76 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
E1, E3, E4, E5, E6, E7 = (
    71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0
)
# dense output of order 4 (dopri5's D1..D7; Hairer I, §II.6)
D1, D3, D4, D5, D6, D7 = (
    -12715105075.0 / 11282082432.0, 87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0, 701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0,
)
#: |h·λ| beyond which a step counts as stability-limited (dopri5: 3.25)
STIFF_HLAMBDA = 3.25
ORDER = 5.0


@njit(cache=True, error_model="numpy", inline="always")
def stage_state(j, h, y, f0, k2, k3, k4, k5, yt):
    """The state yt at which stage j (2..6) is evaluated, from the stages before it.

    A step of size h [s] from (t, y), f0 = dy/dt there: stage j is dy/dt at
    (t + c_j·h, yt) (c_6 = 1); the caller evaluates the RHS between the calls, so that the
    pieces here never see it (they stay ordinary compiled calls the compiler can inline).
    """
    n = y.shape[0]
    if j == 2:
        for i in range(n):
            yt[i] = y[i] + h * A21 * f0[i]
    elif j == 3:
        for i in range(n):
            yt[i] = y[i] + h * (A31 * f0[i] + A32 * k2[i])
    elif j == 4:
        for i in range(n):
            yt[i] = y[i] + h * (A41 * f0[i] + A42 * k2[i] + A43 * k3[i])
    elif j == 5:
        for i in range(n):
            yt[i] = y[i] + h * (A51 * f0[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
    else:
        for i in range(n):
            yt[i] = y[i] + h * (A61 * f0[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i]
                                + A65 * k5[i])


@njit(cache=True, error_model="numpy", inline="always")
def solution(h, y, f0, k3, k4, k5, k6, y1):
    """The 5th-order solution y1 after a step of size h [s] (stage 7 is dy/dt at it)."""
    for i in range(y.shape[0]):
        y1[i] = y[i] + h * (A71 * f0[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i]
                            + A76 * k6[i])


@njit(cache=True, error_model="numpy", inline="always")
def error(h, f0, k3, k4, k5, k6, k7, err):
    """Embedded local error estimate err [state units] (5th minus 4th order)."""
    for i in range(f0.shape[0]):
        err[i] = h * (E1 * f0[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i]
                      + E7 * k7[i])


@njit(cache=True, error_model="numpy", _nrt=False)
def stiff_hlambda(h, k6, k7, y1, yt, wts):
    """Estimate of h·|λ| [-] from the last two stages (dopri5's test); 0 if undefined."""
    stnum = 0.0
    stden = 0.0
    for i in range(y1.shape[0]):
        if wts[i] > 0.0:
            stnum += (k7[i] - k6[i]) ** 2
            stden += (y1[i] - yt[i]) ** 2
    if stden > 0.0:
        return h * math.sqrt(stnum / stden)
    return 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def dense_coefficients(h, y, f0, k3, k4, k5, k6, k7, y1, rc):
    """The five coefficient vectors rc[0..4] of the order-4 interpolant of the step (CONTD5)."""
    for i in range(y.shape[0]):
        ydiff = y1[i] - y[i]
        bspl = h * f0[i] - ydiff
        rc[0, i] = y[i]
        rc[1, i] = ydiff
        rc[2, i] = bspl
        rc[3, i] = ydiff - h * k7[i] - bspl
        rc[4, i] = h * (D1 * f0[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i]
                        + D7 * k7[i])


@njit(cache=True, error_model="numpy", _nrt=False)
def dense_eval(rc, theta, out):
    """Interpolated state at t_old + theta·h (0 <= theta <= 1) from :func:`dense_coefficients`:
    rc0 + θ(rc1 + (1−θ)(rc2 + θ(rc3 + (1−θ)rc4)))."""
    th1 = 1.0 - theta
    for i in range(out.shape[0]):
        out[i] = rc[0, i] + theta * (rc[1, i] + th1 * (rc[2, i] + theta * (rc[3, i]
                                                                          + th1 * rc[4, i])))
