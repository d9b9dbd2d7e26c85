"""The moving mass: friction, end stops and the external force (paper eq 27).

m·dv/dt = F_piston − F_friction(v) − F_ext(t) + F_endstop(x, v),  dx/dt = v.
"""

from __future__ import annotations

from numba import njit

from hydrodrive.commands import signal_value
from hydrodrive.models.component import Component
from hydrodrive.physics.load import endstop, friction

LOAD = Component(
    "load",
    params=("load.mass", "load.viscous", "load.coulomb", "load.static_force",
            "load.v_stribeck", "load.v_smooth", "load.force_constant", "cylinder.stroke",
            "cylinder.endstop_stiffness", "cylinder.endstop_damping"),
    states=("x", "v"),
    outputs=("x", "v"),
    switches=("force_signal",),
    scales=lambda d, mode: (d.cylinder.stroke, d.cylinder.stroke / 0.1),
)
_MASS = LOAD.param("load.mass")
_VISC = LOAD.param("load.viscous")
_COUL = LOAD.param("load.coulomb")
_STAT = LOAD.param("load.static_force")
_VSTR = LOAD.param("load.v_stribeck")
_VSMOOTH = LOAD.param("load.v_smooth")
_FEXT = LOAD.param("load.force_constant")
_STROKE = LOAD.param("cylinder.stroke")
_KSTOP = LOAD.param("cylinder.endstop_stiffness")
_CSTOP = LOAD.param("cylinder.endstop_damping")
X = LOAD.state("x")
V = LOAD.state("v")
_FSIGNAL = LOAD.switch("force_signal")


@njit(cache=True, error_model="numpy", inline="always")
def load_rhs(t, t_ref, force, y, s, P, p, IP, i, fterms, ftable, dy):
    """Write dx/dt [m/s] and dv/dt [m/s^2] of the piston at ``y[s:]`` under the hydraulic
    force ``force`` [N] (eq 27); the external force is a constant plus, when the switch
    ``force_signal`` is 1, the packed signal (fterms, ftable) at t [s]."""
    x = y[s + X]
    v = y[s + V]
    fext = P[p + _FEXT]
    if IP[i + _FSIGNAL] == 1:
        fext += signal_value(t, t_ref, fterms, ftable)
    ff = friction(v, P[p + _COUL], P[p + _VISC], P[p + _STAT], P[p + _VSTR], P[p + _VSMOOTH])
    fs = endstop(x, v, P[p + _STROKE], P[p + _KSTOP], P[p + _CSTOP])
    dy[s + X] = v
    dy[s + V] = (force - ff - fext + fs) * (1.0 / P[p + _MASS])
