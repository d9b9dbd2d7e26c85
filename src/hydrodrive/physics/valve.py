"""Servovalve spool dynamics (source paper eqs 1-5).

The amplifier (eq 4, gain KA [A/V]) and the torque motor / spool stage (eq 3, gain Ks [m/A])
give the commanded spool position ``xc = KA·Ks·u``, clipped to the spool stroke (the current
saturates in the amplifier, so the command, not the spool, is limited). The spool follows

* first order (eq 5):   ``τ·dxs/dt = xc − xs``;
* second order (eq 2 applied to the spool, as Moog's catalogues give it for wide band):
  ``d²xs/dt² = ωn²·(xc − xs) − 2ζωn·dxs/dt``.

A second-order spool may overshoot the stroke during a fast large step; the port areas then
use the spool position clipped to the stroke (the spool is on its end stop), see
:func:`hydrodrive.models.components.ports.port_areas`.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy")
def spool_command(u: float, gain: float, stroke: float) -> float:
    """Commanded spool position [m] from the valve input voltage ``u`` [V] (eqs 3-4).

    ``gain`` = KA·Ks [m/V]; the result is clipped to ±``stroke`` [m].
    """
    xc = gain * u
    if xc > stroke:
        return stroke
    if xc < -stroke:
        return -stroke
    return xc


@njit(cache=True, error_model="numpy")
def valve_rhs(
    xc: float, xs: float, vs: float, order: int, tau: float, wn: float, zeta: float
) -> tuple[float, float]:
    """Time derivatives of the spool state (eq 5 first order, eq 2 form second order).

    Parameters
    ----------
    xc : float
        Commanded spool position [m].
    xs, vs : float
        Spool position [m] and velocity [m/s] (vs unused for order 1).
    order : int
        1 or 2.
    tau : float
        First-order time constant [s].
    wn, zeta : float
        Natural frequency [rad/s] and damping ratio [-] of the second-order model.

    Returns
    -------
    (dxs/dt [m/s], dvs/dt [m/s^2]); the second is 0 for order 1.
    """
    if order == 1:
        return (xc - xs) * (1.0 / tau), 0.0
    return vs, wn * wn * (xc - xs) - 2.0 * zeta * wn * vs
