"""Did a finished run stay inside its model's validity? (docs/models.md, "Validity limits").

:func:`check` looks at the sampled trajectories of a run and returns one sentence for each way
in which the run left the range where its model describes a real drive, and the end-stop
contacts. :func:`hydrodrive.simulate` issues every sentence as a
:class:`~hydrodrive.errors.ModelValidityWarning` and keeps them in ``Result.meta["warnings"]``
and the contacts in ``Result.meta["contacts"]``; ``Result.summary()``, ``summary.json`` and
``hydrodrive run`` show both.

The limits (SI, gauge pressures):

- a chamber pressure below the cavitation pressure ``fluid.p_cav`` by more than
  :data:`CAV_MARGIN` (1 kPa). The fundamental model's P1, P2 are states held up by the gas
  bulk modulus of ``physics/fluid.py`` (B_e → 0 at p_cav), so a dip below it means the
  integration stepped over the floor (too loose a tolerance). The generalised model's P1, P2
  are algebraic (paper eqs 21-22) and cannot cavitate: an overrunning load puts them below it;
- a chamber pressure above the supply pressure ``supply.ps`` by more than
  :func:`supply_margin` (0.1 % of Ps, at least 1 kPa: the rebound of a piston that hits a
  stop at full speed briefly lifts a chamber 2-3 kPa above Ps, which is not what
  this check is for). In the generalised model it is eqs 21-22 splitting a load
  pressure PLE built up against an end stop (or a large load) with the X of a spool that has
  reversed (up to P1 = γ²(1+γ)/(1+γ³)·Ps, 1.333·Ps on the preset); in the fundamental model a
  real pressure peak (inertia or an external force compressing a chamber) that a real rig's
  relief valve, not modelled, would cap;
- the piston outside [0, stroke] by more than :data:`CONTACT_MIN` (1 nm, against rounding
  of a run that starts on a stop; the preset's 1e8 N/m stop pushes 0.1 N there): an end-stop
  contact. The stops are penalty springs
  (``cylinder.endstop_stiffness``, ``endstop_damping``, ``physics/load.py``), so what happens
  during a contact depends on that assumed stiffness; a penetration deeper than a chamber's
  dead volume allows would make that chamber's volume negative (``physics/chambers.py`` holds
  it at a floor instead), which no real cylinder does.

The trajectories are checked at their samples: with a coarse ``output_dt`` a short excursion
between two samples can be missed (``output_dt=None`` keeps every accepted step).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from hydrodrive.params import Drive
from hydrodrive.physics.fluid import P_SMOOTH
from hydrodrive.physics.load import ENDSTOP_FADE

__all__ = ["CAV_MARGIN", "CONTACT_MIN", "MAX_CONTACTS", "Contact", "check", "contacts",
           "stop_force", "supply_margin"]

#: [Pa] tolerated dip below p_cav: 10 softplus widths of the cavitation floor (physics/fluid.py)
CAV_MARGIN = 10 * P_SMOOTH
#: [m] penetration beyond a stroke end that counts as a contact
CONTACT_MIN = 1e-9
#: contacts kept in Result.meta["contacts"] (the warning counts all of them)
MAX_CONTACTS = 1000

_REMEDY = ("use the fundamental model (model='fundamental', or --model fundamental on the "
           "command line)")


@dataclass(frozen=True, slots=True)
class Contact:
    """One end-stop contact: consecutive samples with the piston beyond one end of its stroke.

    Attributes
    ----------
    end : str
        ``"cap"`` (x < 0) or ``"rod"`` (x > stroke).
    t_start, t_end : float
        First and last sample in contact [s].
    peak_force : float
        Largest end-stop force during the contact [N] (``physics/load.py``: k·pen + faded c·v,
        push only), as a magnitude.
    max_penetration : float
        Deepest penetration beyond the stroke end [m].
    """

    end: str
    t_start: float
    t_end: float
    peak_force: float
    max_penetration: float

    def to_dict(self) -> dict[str, float | str]:
        """Plain dict (JSON-serialisable), SI units."""
        return asdict(self)


def supply_margin(ps: float) -> float:
    """Tolerated rise above the supply pressure [Pa]: 0.1 % of ``ps`` [Pa], at least
    :data:`CAV_MARGIN` (1 kPa)."""
    return max(1e-3 * ps, CAV_MARGIN)


def contacts(t: np.ndarray, x: np.ndarray, v: np.ndarray, drive: Drive) -> list[Contact]:
    """End-stop contacts of a sampled trajectory, in time order.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s].
    x : numpy.ndarray
        Piston position from the cap end [m].
    v : numpy.ndarray
        Piston velocity [m/s].
    drive : Drive
        The simulated drive (stroke [m], end-stop stiffness [N/m] and damping [N·s/m]).

    Returns
    -------
    list of Contact
        One per run of consecutive samples with x < 0 (cap end) or x > stroke (rod end) by
        more than :data:`CONTACT_MIN`.

    Examples
    --------
    >>> import numpy as np, hydrodrive as hd
    >>> from hydrodrive.validity import contacts
    >>> t = np.array([0.0, 1.0, 2.0, 3.0])
    >>> x = np.array([0.20, 0.2501, 0.2502, 0.24])
    >>> [(c.end, c.t_start, c.t_end, round(c.peak_force)) for c in
    ...  contacts(t, x, np.zeros(4), hd.presets.moog76_102())]   # k = 1e8 N/m, 0.2 mm
    [('rod', 1.0, 2.0, 20000)]
    """
    cyl = drive.cylinder
    stroke = cyl.stroke
    side = np.where(x < -CONTACT_MIN, -1, np.where(x > stroke + CONTACT_MIN, 1, 0))
    out: list[Contact] = []
    if not np.any(side):
        return out
    # runs of equal non-zero side: starts where side changes to non-zero
    change = np.flatnonzero(np.diff(side)) + 1
    edges = np.concatenate([[0], change, [side.size]])
    force = stop_force(x, v, drive)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        s = int(side[a])
        if s == 0:
            continue
        pen = -x[a:b] if s < 0 else x[a:b] - stroke
        out.append(Contact("cap" if s < 0 else "rod", float(t[a]), float(t[b - 1]),
                           float(force[a:b].max()), float(pen.max())))
    return out


def stop_force(x: np.ndarray, v: np.ndarray, drive: Drive) -> np.ndarray:
    """Magnitude of the end-stop force [N] at each sample: the kernel
    :func:`hydrodrive.physics.load.endstop` (penalty k·pen, damping c·v faded in over
    ``ENDSTOP_FADE`` of penetration, push only), vectorised.

    Parameters
    ----------
    x, v : numpy.ndarray
        Piston position [m] and velocity [m/s].
    drive : Drive
        Stroke [m], ``endstop_stiffness`` [N/m] and ``endstop_damping`` [N·s/m].
    """
    cyl = drive.cylinder
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    sign = np.where(x < 0.0, -1.0, 1.0)  # the damping opposes motion into the stop
    pen = np.where(x < 0.0, -x, np.maximum(x - cyl.stroke, 0.0))
    fade = np.minimum(pen * (1.0 / ENDSTOP_FADE), 1.0)
    f = cyl.endstop_stiffness * pen + sign * cyl.endstop_damping * v * fade
    return np.where(pen > 0.0, np.maximum(f, 0.0), 0.0)


def check(model: str, t: np.ndarray, cols: dict[str, np.ndarray],
          drive: Drive) -> tuple[list[str], list[Contact]]:
    """Why a finished run left its model's validity (one sentence each), and its contacts.

    Parameters
    ----------
    model : {"generalised", "fundamental"}
        The model that ran.
    t : numpy.ndarray
        Sample times [s].
    cols : dict of numpy.ndarray
        The run's outputs, at least ``x`` [m], ``v`` [m/s], ``p1``, ``p2`` [Pa, gauge].
    drive : Drive
        The simulated drive.

    Returns
    -------
    (notes, contacts)
        ``notes``: list of str, empty when the run stayed valid; ``contacts``: list of
        :class:`Contact`.
    """
    notes = [n for name in ("p1", "p2") for n in _pressure_notes(model, name, t, cols[name],
                                                                  drive)]
    found = contacts(t, cols["x"], cols["v"], drive)
    if found:
        notes.append(_contact_note(found, drive))
    notes.extend(_volume_notes(t, cols["x"], drive))
    return notes, found


def _bar(p: float) -> str:
    return f"{p / 1e5:.4g} bar"


def _pressure_notes(model: str, name: str, t: np.ndarray, p: np.ndarray,
                    drive: Drive) -> list[str]:
    p_cav, ps = drive.fluid.p_cav, drive.supply.ps
    label = name.upper()
    notes = []
    below = np.flatnonzero(p < p_cav - CAV_MARGIN)
    if below.size:
        i = int(below[0])
        head = (f"{model} model: {label} = {_bar(p[i])} (gauge) at t = {t[i]:.6g} s, lowest "
                f"{_bar(p.min())}, is more than 1 kPa below the cavitation pressure "
                f"fluid.p_cav = {_bar(p_cav)}; ")
        if model == "generalised":
            notes.append(head + "its chamber pressures are algebraic (eqs 21-22) and cannot "
                         "cavitate, so the run is not physical from then on; " + _REMEDY)
        else:
            notes.append(head + "the integration stepped over the cavitation floor "
                         "(physics/fluid.py), so pressures and motion after it are not "
                         "accurate; tighten the tolerance (rtol, simulation.rtol)")
    above = np.flatnonzero(p > ps + supply_margin(ps))
    if above.size:
        i = int(above[0])
        j = int(np.argmax(p))
        head = (f"{model} model: {label} = {_bar(p[i])} (gauge) at t = {t[i]:.6g} s, highest "
                f"{_bar(p[j])} at t = {t[j]:.6g} s, is more than 0.1 % above the supply "
                f"pressure supply.ps = {_bar(ps)}; ")
        if i == 0:
            notes.append(head + "the initial state that balances the external force "
                         "(load.force) already needs it: this supply cannot hold the load, "
                         "so the run does not start from a state a real drive can be in")
        elif model == "generalised":
            notes.append(head + "eqs 21-22 split the load pressure PLE with the X of the "
                         "present spool position, so when the spool reverses while PLE is "
                         "high (after the piston was held against an end stop or a large "
                         "load) the chamber pressures jump, up to P1 = γ²(1+γ)/(1+γ³)·Ps; "
                         "the force PLE·AE stays right, the chamber pressures are not "
                         "physical until PLE relaxes (docs/models.md, 'Validity limits'); "
                         "for the chamber pressures " + _REMEDY)
        else:
            notes.append(head + "either a real pressure peak (the piston's inertia or the "
                         "external force compressing the chamber; a real rig's relief valve, "
                         "not modelled, would cap it) or, at a loose tolerance, integration "
                         "error (tighten rtol, simulation.rtol)")
    return notes


def _contact_note(found: list[Contact], drive: Drive) -> str:
    parts = []
    for end, where in (("rod", f"x > stroke = {drive.cylinder.stroke * 1e3:.4g} mm"),
                       ("cap", "x < 0")):
        sel = [c for c in found if c.end == end]
        if sel:
            n = len(sel)
            parts.append(f"{n} contact{'s' if n > 1 else ''} with the {end} end ({where}), "
                         f"first at t = {sel[0].t_start:.6g} s")
    peak = max(found, key=lambda c: c.peak_force)
    deep = max(c.max_penetration for c in found)
    return ("end stop hit: " + " and ".join(parts) + f"; peak end-stop force "
            f"{peak.peak_force:.4g} N at the {peak.end} end, deepest penetration "
            f"{deep * 1e3:.3g} mm. The stops are penalty springs (cylinder.endstop_stiffness, "
            "endstop_damping): forces and pressures while in contact depend on that assumed "
            "stiffness; every contact is listed in Result.meta['contacts'] and summary.json "
            "'contacts'")


def _volume_notes(t: np.ndarray, x: np.ndarray, drive: Drive) -> list[str]:
    cyl = drive.cylinder
    notes = []
    v1 = cyl.v01 + cyl.a1 * x
    v2 = cyl.v02 + cyl.a2 * (cyl.stroke - x)
    for name, vol in (("piston-side V1", v1), ("rod-side V2", v2)):
        bad = np.flatnonzero(vol <= 0.0)
        if bad.size:
            i = int(bad[0])
            notes.append(f"the piston went {'below 0' if name[0] == 'p' else 'beyond the stroke'}"
                         f" so far (x = {x[i] * 1e3:.4g} mm at t = {t[i]:.6g} s) that the "
                         f"{name} chamber volume would be negative: the run is not physical "
                         "from then on; raise cylinder.endstop_stiffness")
    return notes
