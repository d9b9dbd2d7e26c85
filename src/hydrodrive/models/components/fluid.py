"""The oil: orifice-law constants and the effective bulk modulus (physics/fluid.py)."""

from __future__ import annotations

from numba import njit

from hydrodrive.models.component import Component
from hydrodrive.physics.fluid import bulk_modulus

FLUID = Component(
    "fluid",
    params=("fluid.rho", "fluid.cd", "fluid.p_transition_fixed", "drive.orifice_reynolds_k",
            "fluid.bulk", "fluid.air_fraction", "fluid.p_cav", "fluid.nuclei_fraction"),
)
RHO = FLUID.param("fluid.rho")
CD = FLUID.param("fluid.cd")
PTR = FLUID.param("fluid.p_transition_fixed")
KRE = FLUID.param("drive.orifice_reynolds_k")
_BULK = FLUID.param("fluid.bulk")
_AIR = FLUID.param("fluid.air_fraction")
PCAV = FLUID.param("fluid.p_cav")
_NUCLEI = FLUID.param("fluid.nuclei_fraction")


@njit(cache=True, error_model="numpy", inline="always")
def bulk(pr, P, p):
    """Effective bulk modulus [Pa] at gauge pressure ``pr`` [Pa] (physics/fluid.py)."""
    return bulk_modulus(pr, P[p + _BULK], P[p + _AIR], P[p + PCAV], P[p + _NUCLEI])
