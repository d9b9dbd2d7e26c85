"""Effective bulk modulus of oil with entrained gas, and the cavitation floor.

Oil of bulk modulus B with a gas volume fraction α0 (gas volume per liquid volume at
atmospheric pressure) compressed isothermally (Merritt, *Hydraulic Control Systems*, §2.6;
Jelali & Kroll, *Hydraulic Servo-systems*, §3.1.2):

.. math:: \\alpha(p) = \\alpha_0\\,\\frac{p_{g,0}}{p_g},\\qquad
          B_e = \\frac{1+\\alpha}{1/B + \\alpha/p_g}

where :math:`p_g` is the gas pressure measured from the cavitation pressure
:math:`p_{cav}` (gauge; about −0.95 bar, i.e. the vapour pressure in absolute terms) and
:math:`p_{g,0} = -p_{cav}` is its value at atmospheric pressure (0 gauge).

As :math:`p \\to p_{cav}` the gas takes up the volume and :math:`B_e \\to p_g/\\alpha \\to 0`:
the pressure approaches the cavitation pressure exponentially and never crosses it (a clamp
would make the integrators chatter; docs/models.md, numerical notes). Every oil holds some
undissolved gas — the cavitation nuclei — so ``fluid.nuclei_fraction`` (default
``ALPHA_NUCLEI = 1e-5``) is added to the user's ``air_fraction``. It softens B by 9.5 % at 0
bar gauge, by 0.1 % at 8 bar and by < 0.003 % at 70 bar; with ``nuclei_fraction = 0`` and
``air_fraction = 0`` the bulk modulus is the constant ``bulk``.
``p_g`` is a softplus of ``p − p_cav`` (width ``P_SMOOTH`` = 100 Pa) so the
formula stays finite and smooth if a step overshoots below p_cav.
"""

from __future__ import annotations

import math

from numba import njit

from hydrodrive.params import Fluid

#: [-] default undissolved gas (cavitation nuclei): the default of fluid.nuclei_fraction
ALPHA_NUCLEI: float = Fluid.__dataclass_fields__["nuclei_fraction"].default
P_SMOOTH = 100.0  # [Pa] width of the softplus that keeps the gas pressure positive
PG_TINY = 1e-100  # [Pa] below this gas pressure B_e is its limit p_g (formula would be 0/0)
PG_FLOOR = 1e-200  # [Pa] floor of B_e there, so that V/B_e stays finite


@njit(cache=True, error_model="numpy")
def gas_pressure(p: float, p_cav: float) -> float:
    """Gas pressure measured from the cavitation pressure, softplus-smoothed [Pa].

    Parameters
    ----------
    p : float
        Gauge pressure [Pa].
    p_cav : float
        Cavitation pressure, gauge [Pa].
    """
    z = (p - p_cav) * (1.0 / P_SMOOTH)  # (a product: a division would sit on the RHS's chain)
    if z > 30.0:
        return p - p_cav
    return P_SMOOTH * math.log1p(math.exp(z))


@njit(cache=True, error_model="numpy")
def bulk_modulus(
    p: float, bulk: float, air_fraction: float, p_cav: float, nuclei: float = ALPHA_NUCLEI
) -> float:
    """Effective bulk modulus of oil with gas at gauge pressure ``p`` [Pa].

    Parameters
    ----------
    p : float
        Gauge pressure [Pa].
    bulk : float
        Bulk modulus of the gas-free oil [Pa].
    air_fraction : float
        Entrained gas volume fraction at atmospheric pressure [-].
    p_cav : float
        Cavitation pressure, gauge [Pa], < 0.
    nuclei : float
        Undissolved gas always present (``fluid.nuclei_fraction``) [-], added to
        ``air_fraction``; default ``ALPHA_NUCLEI``. With no gas at all (both 0) B_e = bulk.

    Returns
    -------
    float
        Effective bulk modulus [Pa], > 0, -> 0 as p -> p_cav.
    """
    c = (air_fraction + nuclei) * (-p_cav)
    if c == 0.0:
        return bulk  # no gas: the liquid's own, constant modulus
    pg = gas_pressure(p, p_cav)
    if pg < PG_TINY:
        # Far below p_cav the softplus underflows (to exactly 0 below p_cav − 74.5 kPa, where
        # the formula gave 0/0 = NaN); the formula's limit as p_g -> 0 is B_e = p_g (the gas
        # alone, continuous here to 1e-100 relative), floored so B_e stays > 0.
        return max(pg, PG_FLOOR)
    # B_e = (1 + α)/(1/B + α/p_g) with α = c/p_g, c = α_0·(−p_cav) [Pa], written with one
    # division that depends on the pressure (1/B is ready before p is)
    return pg * (pg + c) / (pg * pg * (1.0 / bulk) + c)


TAU_CAV = 1e-4  # [s] relaxation time of a pressure driven below p_cav back to it


@njit(cache=True, error_model="numpy")
def cavitation_relaxation(p: float, p_cav: float) -> float:
    """Pressure rate [Pa/s] that returns a pressure found below ``p_cav`` to it.

    The gas model above makes p_cav an asymptote of the exact solution, but an integrator's
    step can overshoot it; below p_cav the effective bulk modulus is ~0 and the overshoot
    would freeze (the vapour cavity it stands for grows without bound). Physically the vapour
    at p_cav condenses or the fluid column closes the cavity: this rate, (p_cav − p)/TAU_CAV
    for p < p_cav and 0 above (continuous at p_cav), restores p_cav within a few TAU_CAV
    (0.1 ms) and is added to each chamber's dP/dt in the fundamental model.

    Parameters
    ----------
    p : float
        Gauge pressure [Pa].
    p_cav : float
        Cavitation pressure, gauge [Pa].
    """
    return (p_cav - p) / TAU_CAV if p < p_cav else 0.0
