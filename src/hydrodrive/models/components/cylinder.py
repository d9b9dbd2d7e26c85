"""The cylinder's chambers: areas, volumes and cross-piston leakage (paper eqs 10-15)."""

from __future__ import annotations

from numba import njit

from hydrodrive.models.component import Component
from hydrodrive.physics.chambers import chamber_volumes

CYLINDER = Component(
    "cylinder",
    params=("cylinder.a1", "cylinder.a2", "cylinder.stroke", "cylinder.v01", "cylinder.v02",
            "cylinder.leakage"),
)
A1 = CYLINDER.param("cylinder.a1")
A2 = CYLINDER.param("cylinder.a2")
_STROKE = CYLINDER.param("cylinder.stroke")
_V01 = CYLINDER.param("cylinder.v01")
_V02 = CYLINDER.param("cylinder.v02")
KLEAK = CYLINDER.param("cylinder.leakage")


@njit(cache=True, error_model="numpy", inline="always")
def volumes(x, P, p):
    """Chamber volumes V1, V2 [m^3] at piston position x [m] (physics/chambers.py)."""
    return chamber_volumes(x, P[p + A1], P[p + A2], P[p + _STROKE], P[p + _V01], P[p + _V02])
