"""Port openings of the four metering edges at the spool position (paper eq 46, per edge)."""

from __future__ import annotations

from numba import njit

from hydrodrive.models.component import Component
from hydrodrive.physics.ports import port_areas

PORTS = Component(
    "ports",
    params=("valve.stroke", "ports.w", "ports.edge_laps", "ports.radial_clearance"),
    outputs=("av1", "av2"),
)
_SSTROKE = PORTS.param("valve.stroke")
_W = PORTS.param("ports.w")
_LAPS = PORTS.param("ports.edge_laps")  # P→A, B→T, A→T, P→B
_CLEAR = PORTS.param("ports.radial_clearance")


@njit(cache=True, error_model="numpy", inline="always")
def areas(xs, P, p):
    """(A_PA, A_BT, A_AT, A_PB) [m^2] at spool position xs [m], clipped to the spool stroke
    (the spool's stops)."""
    s = P[p + _SSTROKE]
    xc = min(max(xs, -s), s)
    return port_areas(xc, P[p + _W], P[p + _LAPS], P[p + _LAPS + 1], P[p + _LAPS + 2],
                      P[p + _LAPS + 3], P[p + _CLEAR])


@njit(cache=True, error_model="numpy", inline="always")
def largest_lap(P, p):
    """max(|lap P→A|, |lap A→T|) [m]: the length scale of the underlap."""
    return max(abs(P[p + _LAPS]), abs(P[p + _LAPS + 2]))


@njit(cache=True, error_model="numpy", inline="always")
def spool_stroke(P, p):
    """The spool's travel limit ± [m]."""
    return P[p + _SSTROKE]
