"""Sharp-edged orifice flow with a laminar-turbulent blend.

Turbulent orifice law (source paper eqs 6-9; Merritt, *Hydraulic Control Systems*, eq 2-1)

.. math:: q = C_d A \\sqrt{2/\\rho}\\,\\mathrm{sign}(\\Delta p)\\sqrt{|\\Delta p|}

has an infinite slope at :math:`\\Delta p = 0`, which stalls implicit and explicit
integrators alike (docs/models.md, the integrator section). Below a transition pressure
:math:`p_{tr}` real orifices turn laminar; the C-infinity blend used by Simscape's orifice
blocks

.. math:: q = C_d A \\sqrt{2/\\rho}\\;\\frac{\\Delta p}{(\\Delta p^2 + p_{tr}^2)^{1/4}}

is linear for :math:`|\\Delta p| \\ll p_{tr}` (slope :math:`C_d A\\sqrt{2/\\rho}/\\sqrt{p_{tr}}`)
and turbulent for :math:`|\\Delta p| \\gg p_{tr}`; its relative deviation from the turbulent
law is :math:`1-(1+(p_{tr}/\\Delta p)^2)^{-1/4} \\approx \\tfrac14 (p_{tr}/\\Delta p)^2`,
i.e. 4e-5 at Δp = 8 bar with the default p_tr = 0.1 bar.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def orifice_flow(area: float, dp: float, cd: float, rho: float, p_tr: float) -> float:
    """Signed orifice flow with the laminar-turbulent blend.

    Parameters
    ----------
    area : float
        Orifice opening [m^2], >= 0.
    dp : float
        Pressure drop across the orifice, upstream minus downstream [Pa]; any sign.
    cd : float
        Discharge coefficient [-].
    rho : float
        Fluid density [kg/m^3].
    p_tr : float
        Laminar-turbulent transition pressure [Pa], >= 0 (0 gives the pure turbulent law).

    Returns
    -------
    float
        Volume flow in the direction of the pressure drop [m^3/s].
    """
    # sqrt(sqrt()) is the 1/4 power, several times faster than pow
    return cd * area * math.sqrt(2.0 / rho) * dp / math.sqrt(math.sqrt(dp * dp + p_tr * p_tr))


@njit(cache=True, error_model="numpy", inline="always")
def transition_pressure(area: float, p_tr: float, k_re: float) -> float:
    """Transition pressure [Pa] of an opening of ``area`` [m^2] for the blend above.

    ``p_tr`` [Pa] is a fixed transition; ``k_re`` [Pa·m^4] > 0 adds the Reynolds-number
    transition k_re/area² of :attr:`hydrodrive.params.Drive.orifice_reynolds_k` (Merritt,
    *Hydraulic Control Systems*, ch. 2: laminar below a critical Reynolds number, so a
    narrower opening stays laminar to a higher pressure drop). With ``k_re = 0`` it is
    ``p_tr``.
    """
    if k_re > 0.0:
        return p_tr + k_re / (area * area)
    return p_tr
