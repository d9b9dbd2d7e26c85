"""linearize(): the drive's state-space model at a steady motion, as a python-control object."""

from __future__ import annotations

import numpy as np

from hydrodrive.linear._model import INPUTS, OUTPUTS, Plant
from hydrodrive.linear.jacobian import jacobian
from hydrodrive.linear.operating import OperatingPoint, operating_point

H0_FRACTION = 0.1  # first Ridders step as a fraction of the smoothness length


def linear_matrices(plant: Plant, op: OperatingPoint) -> dict:
    """A, B, C, D [SI] and their error estimates at ``op`` (see :mod:`.jacobian`)."""
    z0, w0 = op.z, op.w
    zs, ws = plant.smooth_scales(z0, w0)
    ixs = plant.index("xs")
    even = [True] * (len(z0) + len(w0))
    even[ixs] = not plant.xs_step(float(z0[ixs]))[1]
    n = len(z0)
    x0 = np.concatenate([z0, w0])
    h0 = H0_FRACTION * np.concatenate([zs, ws])

    def fz(xw):
        return plant.f(xw[:n], xw[n:])

    def hz(xw):
        return plant.h(xw[:n], xw[n:])

    jf, ef = jacobian(fz, x0, h0, even)
    jh, eh = jacobian(hz, x0, h0, even)
    return {"A": jf[:, :n], "B": jf[:, n:], "C": jh[:, :n], "D": jh[:, n:],
            "err": {"A": ef[:, :n], "B": ef[:, n:], "C": eh[:, :n], "D": eh[:, n:]}}


def linearize(drive, *, model: str = "fundamental", xs=None, v=None, x=None, u=None,
              force=None, x_factor: str = "exact", x_rate: bool = False,
              point: OperatingPoint | None = None):
    """The drive linearised about a steady motion: a ``control.StateSpace`` in SI.

    Parameters
    ----------
    drive : Drive
        Parameters [SI].
    model : {"fundamental", "generalised"}
        Two-chamber model (states ``p1``, ``p2``) or Leaney's one-pressure model (``ple``).
    xs, v, u : float or None
        The operating point: spool position [m], piston velocity [m/s] or valve voltage [V];
        at most one; none gives v = 0 (the hydraulic null).
    x : float or None
        Piston position [m]; None = mid-stroke.
    force : float or None
        Constant external force opposing extension [N]; None = the drive's.
    x_factor, x_rate
        As in :func:`hydrodrive.simulate` (generalised model).
    point : OperatingPoint or None
        A point from :func:`hydrodrive.linear.operating_point` to use instead of solving.

    Returns
    -------
    control.StateSpace
        States ``xs`` [m] (``vs`` [m/s] for a second-order valve), ``x`` [m], ``v`` [m/s],
        ``p1``, ``p2`` or ``ple`` [Pa]; inputs ``u`` [V], ``force`` [N]; outputs ``x`` [m],
        ``v`` [m/s], ``p1``, ``p2``, ``pl`` (PLE, eq 16) [Pa], ``q1``, ``q2`` [m^3/s].
        The operating point is in ``sys.operating_point`` and the Jacobian's error estimate
        (per entry, same shapes as A, B, C, D) in ``sys.jacobian_error``.

    Notes
    -----
    The matrices are the Jacobians of the simulator's own compiled right-hand side
    (:mod:`hydrodrive.linear._model`) by Richardson-extrapolated central differences
    (:mod:`hydrodrive.linear.jacobian`; measured error ≤ 4e-11 relative per entry in
    ``tests/test_linear_jacobian.py``, see docs/linear.md).

    Friction is linearised as it is implemented: the Coulomb force's sign is the smooth
    ``tanh(v/v_smooth)`` (docs/models.md), so at v = 0 the linear model sees a viscous damper
    of slope F_c/v_smooth (150 N / 1 mm/s = 1.5e5 N·s/m for the preset), valid only for
    velocity excursions well below v_smooth; a real Coulomb contact has no such slope (it
    sticks or slides). At |v| ≫ v_smooth Coulomb friction is a constant force and adds no
    damping at all: only the viscous term does. Results at the null with Coulomb friction
    therefore describe tiny motions only; analyse larger ones with ``load.coulomb = 0`` or
    by simulation.

    Examples
    --------
    >>> import hydrodrive as hd
    >>> sys = hd.linearize(hd.presets.moog76_102(), v=0.05)
    >>> sys.state_labels, sys.input_labels
    (['xs', 'x', 'v', 'p1', 'p2'], ['u', 'force'])
    >>> round(float(abs(sys(2j * 3.1416)[1, 0])) * 1e3, 1)   # |v/u| at 1 Hz, (mm/s)/V
    18.1
    """
    import control

    plant = Plant(drive, model, x_factor=x_factor, x_rate=x_rate)
    op = point or operating_point(drive, model=model, xs=xs, v=v, u=u, x=x,
                                             force=force, plant=plant)
    m = linear_matrices(plant, op)
    sys = control.ss(m["A"], m["B"], m["C"], m["D"], states=list(plant.states),
                     inputs=list(INPUTS), outputs=list(OUTPUTS), name=f"hydrodrive-{model}")
    sys.operating_point = op
    sys.jacobian_error = m["err"]
    return sys
