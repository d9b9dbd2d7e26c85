"""The one number check of the commands: a finite real, optionally bounded."""

from __future__ import annotations

import math
import numbers

from hydrodrive.errors import ParameterError


def real(
    field: str, value: object, unit: str = "", *, gt: float | None = None,
    ge: float | None = None,
) -> float:
    """``value`` as a finite float within the bounds, else a ParameterError naming ``field``.

    Parameters
    ----------
    field : str
        Name reported in the error (``"square.frequency"``).
    value : object
        The value to check; a bool is not a number.
    unit : str
        Unit reported in the error (``"Hz"``; ``""`` for none).
    gt, ge : float or None
        Lower bounds, exclusive and inclusive.

    Returns
    -------
    float
        ``float(value)``, in ``unit``.

    Examples
    --------
    >>> real("square.frequency", 2, "Hz", gt=0.0)
    2.0
    >>> real("square.frequency", 0.0, "Hz", gt=0.0)
    Traceback (most recent call last):
    ...
    hydrodrive.errors.ParameterError: square.frequency = 0.0 Hz: must be > 0
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(field, value, "must be a real number", unit)
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(field, value, "must be finite", unit)
    if gt is not None and not x > gt:
        raise ParameterError(field, value, f"must be > {gt:g}", unit)
    if ge is not None and not x >= ge:
        raise ParameterError(field, value, f"must be >= {ge:g}", unit)
    return x
