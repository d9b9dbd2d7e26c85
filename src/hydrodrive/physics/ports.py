"""Port openings of a four-way spool valve with lap and radial clearance (paper eq 46).

Edges: P→A and B→T open for positive spool travel, A→T and P→B for negative. With lap
``u_e`` of edge e (> 0 underlap, 0 zero lap, < 0 overlap) the geometric opening is
``o = xs + u_e`` (P→A, B→T) or ``o = u_e - xs`` (A→T, P→B), and the port area, with area
gradient ``w`` and radial clearance ``c`` between spool and sleeve, is

* ``o >= 0``: ``w * sqrt(o^2 + c^2)`` — the distance between the land edge and the sleeve
  edge (Merritt, *Hydraulic Control Systems*, §3.2, practical critical-centre valve);
* ``o < 0`` (the land covers the port): ``w * c^2 / sqrt(o^2 + c^2)`` — an equivalent orifice
  whose area falls as 1/overlap like the laminar conductance of the annular gap.

Both branches meet at ``o = 0`` with area ``w*c`` and zero slope, so the area is C¹ in xs and
never zero when ``c > 0``. With ``c = 0`` this is eq 46 exactly: ``w * max(o, 0)``.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def edge_area(opening: float, w: float, clearance: float) -> float:
    """Area of one metering edge [m^2] from its geometric opening [m].

    Parameters
    ----------
    opening : float
        Geometric opening of the edge [m]; negative when the land overlaps the port.
    w : float
        Area gradient [m] (πD for a full annular port).
    clearance : float
        Radial clearance between spool and sleeve [m], >= 0.
    """
    if clearance <= 0.0:
        return w * opening if opening > 0.0 else 0.0
    h = math.sqrt(opening * opening + clearance * clearance)
    if opening >= 0.0:
        return w * h
    return w * clearance * clearance / h


@njit(cache=True, error_model="numpy")
def port_areas(
    xs: float,
    w: float,
    lap_pa: float,
    lap_bt: float,
    lap_at: float,
    lap_pb: float,
    clearance: float,
) -> tuple[float, float, float, float]:
    """Areas of the four metering edges (paper eq 46 generalised to a lap per edge).

    Parameters
    ----------
    xs : float
        Spool displacement from the geometric centre [m]; > 0 connects P→A and B→T.
    w : float
        Area gradient [m].
    lap_pa, lap_bt, lap_at, lap_pb : float
        Lap of each edge [m] (> 0 underlap, < 0 overlap).
    clearance : float
        Radial clearance [m].

    Returns
    -------
    tuple of float
        (A_PA, A_BT, A_AT, A_PB) [m^2]. For a symmetric valve A_PA = A_BT = Av1 and
        A_AT = A_PB = Av2 of the paper.
    """
    return (
        edge_area(xs + lap_pa, w, clearance),
        edge_area(xs + lap_bt, w, clearance),
        edge_area(lap_at - xs, w, clearance),
        edge_area(lap_pb - xs, w, clearance),
    )
