"""Link a Drive and a command into the packed arrays of the compiled RHS, once."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hydrodrive import commands
from hydrodrive.errors import ParameterError
from hydrodrive.models import layout as L
from hydrodrive.params import Drive
from hydrodrive.physics.actuator import chamber_pressures
from hydrodrive.xfactor.core import check_method
from hydrodrive.xfactor.kernels import METHOD_CODES, x_by_method

MODELS = tuple(L.MODELS)


@dataclass(frozen=True)
class System:
    """A drive linked to a command: everything the compiled loop needs, in SI arrays.

    Attributes
    ----------
    drive : Drive
    model : str
        "generalised" or "fundamental".
    x_method : str
        X-factor method (generalised model).
    P, IP : ndarray
        Float parameters [SI] and integer switches (layout in :mod:`hydrodrive.models.layout`).
    terms, table, ctrl : ndarray
        The packed command (valve voltage [V] or controller reference).
    fterms, ftable : ndarray
        The packed external-force signal [N] (a zero constant when the force is a number).
    scales : ndarray
        Typical magnitude of each state [state units], for the absolute tolerance.
    weights : ndarray
        1.0 for the states in use, 0.0 for the unused ones (excluded from error control).
    """

    drive: Drive
    model: str
    x_method: str
    P: np.ndarray
    IP: np.ndarray
    terms: np.ndarray
    table: np.ndarray
    ctrl: np.ndarray
    fterms: np.ndarray
    ftable: np.ndarray
    scales: np.ndarray
    weights: np.ndarray
    command: object

    @property
    def args(self) -> tuple:
        """Arguments of ``rhs`` after (t, t_ref, y): P, IP, terms, table, fterms, ftable, ctrl."""
        return (self.P, self.IP, self.terms, self.table, self.fterms, self.ftable, self.ctrl)

    def breakpoints(self, t_end: float) -> np.ndarray:
        """Times in (0, t_end) [s] where the command or the external force jumps."""
        bp = [np.asarray(commands.breakpoints(self.command, t_end), dtype=float)]
        force = self.drive.load.force
        if hasattr(force, "breakpoints"):
            bp.append(np.asarray(force.breakpoints(t_end), dtype=float))
        b = np.unique(np.concatenate(bp))
        return b[(b > 0.0) & (b < t_end)]

    def initial_state(self, x0: float | None = None) -> np.ndarray:
        """At rest, spool at null, pressures from eqs 21-22 balancing the external force.

        Fundamental model: a chamber that eqs 21-22 would put below tank (an overrunning
        load the null cannot hold) starts at tank pressure, the other balancing the force.

        Parameters
        ----------
        x0 : float or None
            Piston position [m]; None = mid-stroke.
        """
        d = self.drive
        cyl = d.cylinder
        if x0 is None:
            x0 = 0.5 * cyl.stroke
        elif not (np.isfinite(x0) and 0.0 <= x0 <= cyl.stroke):
            raise ParameterError("x0", x0, f"must be within the stroke [0, {cyl.stroke}]", "m")
        P = self.P
        fext = P[L.P_FEXT]
        force = d.load.force
        if hasattr(force, "pack"):
            fext += float(commands.evaluate(force, 0.0))
        ae = P[L.P_AE]
        pt = P[L.P_PT]
        ple = (fext - pt * (P[L.P_A1] - P[L.P_A2])) / ae
        from hydrodrive.physics.ports import port_areas

        a = port_areas(0.0, P[L.P_W], P[L.P_LAP_PA], P[L.P_LAP_BT], P[L.P_LAP_AT],
                       P[L.P_LAP_PB], P[L.P_CLEAR])
        X = x_by_method(0.5 * (a[0] + a[1]), 0.5 * (a[2] + a[3]), P[L.P_GAMMA],
                        METHOD_CODES[self.x_method])
        p1r, p2r = chamber_pressures(ple, X, P[L.P_GAMMA], P[L.P_PS] - pt)
        y = np.zeros(L.N_STATES)
        y[L.S_X] = x0
        if self.model == "generalised":
            y[L.S_PA] = ple
        else:
            # An overrunning load the null cannot hold makes eqs 21-22 put a chamber below
            # tank, even below p_cav, where B_e ~ 0 would freeze that chamber's pressure for
            # the whole run. Start that chamber at tank pressure instead and let the other
            # one balance the force (P1·A1 − P2·A2 = F_ext, still at rest).
            a1, a2 = P[L.P_A1], P[L.P_A2]
            if p1r < 0.0:
                p1r, p2r = 0.0, (p2r * a2 - p1r * a1) / a2
            elif p2r < 0.0:
                p1r, p2r = (p1r * a1 - p2r * a2) / a1, 0.0
            y[L.S_PA] = pt + p1r
            y[L.S_PB] = pt + p2r
        return y


def build(drive: Drive, command, *, model: str = "generalised", x_factor: str = "exact",
          x_rate: bool = False) -> System:
    """Link ``drive`` and ``command`` into a :class:`System` (done once per simulation).

    Parameters
    ----------
    drive : Drive
        The drive's parameters [SI].
    command : Signal, Controller or float
        Valve voltage [V] (open loop) or a controller (closed loop).
    model : {"generalised", "fundamental"}
    x_factor : {"exact", "quartic", "quartic-exact", "numerical"}
        How the generalised model evaluates X.
    x_rate : bool
        Include the compressibility flow of the moving X (SPEC §3; not in the paper).
    """
    if not isinstance(drive, Drive):
        raise ParameterError("drive", type(drive).__name__, "must be a hydrodrive.Drive")
    if model not in L.MODELS:
        raise ParameterError("model", model, f"must be one of {', '.join(L.MODELS)}")
    if x_factor not in METHOD_CODES:
        raise ParameterError("x_factor", x_factor, f"must be one of {', '.join(METHOD_CODES)}")
    check_method(x_factor, drive.gamma if model == "generalised" else None, refuse=True)
    v, po, fl, cy, lo, su = (drive.valve, drive.ports, drive.fluid, drive.cylinder,
                             drive.load, drive.supply)
    P = np.zeros(L.N_P)
    P[L.P_GAIN] = v.gain
    P[L.P_SSTROKE] = v.stroke
    P[L.P_TAU] = v.tau
    P[L.P_WN] = v.wn
    P[L.P_ZETA] = v.zeta
    P[L.P_W] = po.w
    P[L.P_LAP_PA], P[L.P_LAP_BT], P[L.P_LAP_AT], P[L.P_LAP_PB] = po.edge_laps
    P[L.P_CLEAR] = po.radial_clearance
    P[L.P_RHO] = fl.rho
    P[L.P_CD] = fl.cd
    P[L.P_PTR] = fl.p_transition
    P[L.P_BULK] = fl.bulk
    P[L.P_AIR] = fl.air_fraction
    P[L.P_PCAV] = fl.p_cav
    P[L.P_A1] = cy.a1
    P[L.P_A2] = cy.a2
    P[L.P_STROKE] = cy.stroke
    P[L.P_V01] = cy.v01
    P[L.P_V02] = cy.v02
    P[L.P_KLEAK] = cy.leakage
    P[L.P_KSTOP] = cy.endstop_stiffness
    P[L.P_CSTOP] = cy.endstop_damping
    P[L.P_MASS] = lo.mass
    P[L.P_VISC] = lo.viscous
    P[L.P_COUL] = lo.coulomb
    P[L.P_STAT] = lo.coulomb if lo.static is None else lo.static
    P[L.P_VSTR] = lo.v_stribeck
    P[L.P_VSMOOTH] = lo.v_smooth
    force_is_signal = hasattr(lo.force, "pack")
    P[L.P_FEXT] = 0.0 if force_is_signal else float(lo.force)
    P[L.P_PS] = su.ps
    P[L.P_PT] = su.pt
    P[L.P_GAMMA] = cy.a1 / cy.a2
    P[L.P_AE] = 0.5 * (cy.a1 + cy.a2)
    IP = np.zeros(L.N_IP, dtype=np.int64)
    IP[L.I_MODEL] = L.MODELS[model]
    IP[L.I_XMETHOD] = METHOD_CODES[x_factor]
    IP[L.I_ORDER] = v.order
    IP[L.I_XRATE] = 1 if x_rate else 0
    IP[L.I_FSIGNAL] = 1 if force_is_signal else 0
    packed = commands.pack(command)
    if force_is_signal:
        fterms, ftable = lo.force.pack()
    else:
        fterms, ftable = commands.pack(0.0)[:2]
    mode = int(packed.ctrl[0])
    vmax = cy.stroke / 0.1  # [m/s] scale of velocities: the stroke in 0.1 s
    scales = np.array([
        v.stroke,                 # xs
        v.stroke * max(v.wn, 1.0 / v.tau),  # spool velocity
        cy.stroke,                # x
        vmax,                     # v
        su.ps,                    # PLE or P1
        su.ps,                    # P2
        cy.stroke if mode == 1 else vmax,  # controller integral [m s] or [m]
    ])
    weights = np.ones(L.N_STATES)
    if v.order == 1:
        weights[L.S_VS] = 0.0
    if model == "generalised":
        weights[L.S_PB] = 0.0
    if mode == 0:
        weights[L.S_IE] = 0.0
    return System(drive, model, x_factor, P, IP,
                  np.ascontiguousarray(packed.terms, dtype=np.float64),
                  np.ascontiguousarray(packed.table, dtype=np.float64).reshape(-1, 2),
                  np.ascontiguousarray(packed.ctrl, dtype=np.float64),
                  np.ascontiguousarray(fterms, dtype=np.float64),
                  np.ascontiguousarray(ftable, dtype=np.float64).reshape(-1, 2),
                  scales, weights, command)
