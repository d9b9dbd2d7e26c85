"""Load: friction and end stops (source paper eq 27; Armstrong-Hélouvry's Stribeck model).

Friction force opposing the velocity ``v`` (positive = extending):

.. math:: F_f = \\left[F_c + (F_s - F_c)\\,e^{-(v/v_s)^2}\\right]\\tanh(v/v_\\epsilon) + b\\,v

(Coulomb F_c, breakaway F_s, Stribeck velocity v_s, viscous b; the sign function is
regularised by tanh with width v_ε so the force is smooth — Andersson, Söderberg & Björklund,
*Friction models for sliding dry, boundary and mixed lubricated contacts*, 2007).

End stops: a penalty spring k with damping c that acts only in contact; the damping is
faded in over the first ``ENDSTOP_FADE`` = 0.1 mm of penetration so the force is continuous
at first contact, and the stop only pushes, never pulls.
"""

from __future__ import annotations

import math

from numba import njit

ENDSTOP_FADE = 1e-4  # [m] penetration over which the end-stop damping fades in


@njit(cache=True, error_model="numpy")
def friction(
    v: float, coulomb: float, viscous: float, static: float, v_stribeck: float, v_smooth: float
) -> float:
    """Friction force [N] opposing the piston velocity ``v`` [m/s].

    Parameters
    ----------
    v : float
        Piston velocity [m/s], > 0 extending.
    coulomb, static : float
        Coulomb and breakaway force [N] (static = coulomb: no Stribeck peak).
    viscous : float
        Viscous coefficient [N·s/m].
    v_stribeck, v_smooth : float
        Stribeck velocity and sign-regularisation velocity [m/s], > 0.
    """
    g = coulomb
    if static != coulomb:
        r = v * (1.0 / v_stribeck)
        g += (static - coulomb) * math.exp(-r * r)
    return g * math.tanh(v * (1.0 / v_smooth)) + viscous * v


@njit(cache=True, error_model="numpy")
def endstop(x: float, v: float, stroke: float, k: float, c: float) -> float:
    """End-stop force [N] on the piston (positive = extending direction).

    Parameters
    ----------
    x : float
        Piston position [m], 0 at the cap end, ``stroke`` fully extended.
    v : float
        Piston velocity [m/s].
    stroke : float
        Piston stroke [m].
    k, c : float
        Stop stiffness [N/m] and damping [N·s/m].
    """
    if x < 0.0:
        pen = -x
        f = k * pen - c * v * min(pen * (1.0 / ENDSTOP_FADE), 1.0)
        return f if f > 0.0 else 0.0
    if x > stroke:
        pen = x - stroke
        f = k * pen + c * v * min(pen * (1.0 / ENDSTOP_FADE), 1.0)
        return -f if f > 0.0 else 0.0
    return 0.0
