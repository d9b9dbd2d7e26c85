"""Exceptions shared by every layer of hydrodrive."""

from __future__ import annotations


class ParameterError(ValueError):
    """An input value is out of its allowed range.

    The message always names the field, the value given and what is allowed, e.g.
    ``cylinder.a1 = -1.0 m^2: must be > 0``. It is a ``ValueError`` so that plain
    ``except ValueError`` works; the CLI turns it into exit code 2 without a traceback.
    """

    def __init__(self, field: str, value: object, allowed: str, unit: str = "") -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        self.unit = unit
        shown = f"{value!r}" + (f" {unit}" if unit else "")
        super().__init__(f"{field} = {shown}: {allowed}")


class SimulationError(RuntimeError):
    """A simulation could not be completed (step limit, wall-time limit, solver failure).

    The message says what limit was hit, at which simulated time, and how to change it.
    The CLI turns it into exit code 2 without a traceback.
    """


class ModelValidityWarning(UserWarning):
    """A run finished, but left the range in which its model is valid.

    Raised (as a warning) by :func:`hydrodrive.simulate`, in either model, when a chamber
    pressure left [p_cav, Ps] or the piston left [0, stroke] (an end-stop contact; a chamber
    volume driven negative): the checks of :mod:`hydrodrive.validity` (docs/models.md,
    "Validity limits"). The message says when, by how much, and what to use instead. The
    same text is kept in ``Result.meta["warnings"]`` and ``summary.json``.
    """
