"""The command: open-loop voltage or a position / velocity PI controller (commands/control.py).

Its state is the controller integral [m·s] (position) or [m] (velocity); an open-loop command
leaves it at 0 and out of error control (weight 0).
"""

from __future__ import annotations

from numba import njit

from hydrodrive.commands import controller_output, signal_value
from hydrodrive.models.component import Component

CONTROLLER = Component(
    "controller",
    states=("ie",),
    outputs=("u",),
    scales=lambda d, mode: (d.cylinder.stroke if mode == 1 else d.cylinder.stroke / 0.1,),
    weights=lambda d, mode: (0.0 if mode == 0 else 1.0,),
)
_IE = CONTROLLER.state("ie")


@njit(cache=True, error_model="numpy", inline="always")
def command(t, t_ref, y, s, x, v, terms, table, ctrl):
    """Valve voltage u [V] and the derivative of the integral at ``y[s]``; ``x``, ``v`` are
    the piston position [m] and velocity [m/s] a controller measures."""
    ref = signal_value(t, t_ref, terms, table)
    meas = x if ctrl[0] == 1.0 else v
    return controller_output(ctrl, ref, meas, y[s + _IE])
