"""Servovalve amplifier and torque motor: the commanded spool position (paper eqs 3-4).

The spool stages that follow the command are components of their own
(:mod:`~hydrodrive.models.components.lag`, :mod:`~hydrodrive.models.components.spool2`).
"""

from __future__ import annotations

from numba import njit

from hydrodrive.models.component import Component
from hydrodrive.physics.valve import spool_command

VALVE = Component("valve", params=("valve.gain", "valve.stroke"), outputs=("xs",))
_GAIN = VALVE.param("valve.gain")
_STROKE = VALVE.param("valve.stroke")


@njit(cache=True, error_model="numpy", inline="always")
def commanded(u, P, p):
    """Commanded spool position [m] from the valve voltage ``u`` [V] (eqs 3-4), clipped to
    the spool stroke; ``P[p:]`` is this component's parameter block."""
    return spool_command(u, P[p + _GAIN], P[p + _STROKE])
