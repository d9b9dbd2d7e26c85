"""Quantities with units as engineers write them: ``"70 bar"``, ``"11.43 cm^2"``, ``"6 L/min"``.

One shared pint ``UnitRegistry`` is created on first use only (pint's import and registry
build cost about half a second); :func:`parse_quantity` takes bare numbers and plain numeric
strings as SI (the scenario schema refuses them for dimensional keys first), and
the common units ("70 bar", "11.43 cm^2", "6 L/min" ...) are read by the small exact parser
of :mod:`hydrodrive.scenario._fastunits`, so most scenarios never load pint at all.
Every conversion is checked for dimension against the expected SI unit, and an error names
the field, the value as written, the kind of quantity expected (with an example) and the
kind that was given.

Angular and cyclic frequency: pint treats the radian as dimensionless, so ``"100 Hz"`` would
become 100 rad/s. Here a field in rad/s given in Hz (or 1/s) is read as cycles per second
(``"100 Hz"`` → 2π·100 rad/s), and a field in Hz given with an angle unit (``"rad/s"``,
``"rpm"``) is divided by 2π.
"""

from __future__ import annotations

import math
import re
import threading
from typing import Any

from hydrodrive.errors import ParameterError

__all__ = ["check_unit", "describe_unit", "parse_quantity", "quantity_error", "registry", "show"]

_LOCK = threading.Lock()
_REGISTRY: Any = None

# SI unit string -> (name of the kind of quantity, example as written on a datasheet)
KINDS: dict[str, tuple[str, str]] = {
    "Pa": ("a pressure", "70 bar"),
    "m": ("a length", "4.5 um"),
    "m^2": ("an area", "11.43 cm^2"),
    "m^3": ("a volume", "50 cm^3"),
    "m^3/s": ("a flow rate", "6 L/min"),
    "m/s": ("a velocity", "90 mm/s"),
    "m/s^2": ("an acceleration", "9.81 m/s^2"),
    "s": ("a time", "5 ms"),
    "Hz": ("a frequency", "0.5 Hz"),
    "rad/s": ("an angular frequency", "100 Hz"),
    "rad": ("an angle", "90 deg"),
    "kg": ("a mass", "20 kg"),
    "N": ("a force", "150 N"),
    "N/m": ("a stiffness", "1e8 N/m"),
    "N*s/m": ("a damping coefficient", "1000 N*s/m"),
    "kg/m^3": ("a density", "870 kg/m^3"),
    "m^2/s": ("a kinematic viscosity", "32 cSt"),
    "m^3/(s*Pa)": ("a leakage coefficient", "1e-13 m^3/(s*Pa)"),
    "V": ("a voltage", "5 V"),
    "V/s": ("a voltage rate", "10 V/s"),
    "A": ("a current", "40 mA"),
    "A/V": ("an amplifier gain", "4 mA/V"),
    "m/A": ("a spool gain", "6.35 mm/A"),
    "V/m": ("a position gain", "100 V/m"),
    "V/(m/s)": ("a velocity gain", "50 V/(m/s)"),
    "V/(m*s)": ("an integral position gain", "10 V/(m*s)"),
    "N/s": ("a force rate", "1 kN/s"),
    "-": ("a dimensionless number", "0.61"),
}

_NUMBER = re.compile(r"\s*[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
_ANGLE_ROOT = "radian"
#: longest quantity string read [characters]; longer text is refused before any parsing
MAX_QUANTITY_LENGTH = 100
#: deepest parenthesis nesting in a unit [-]
MAX_UNIT_DEPTH = 8
_UNIT_TOKEN = re.compile(
    r"\s*(?:(?P<name>[A-Za-zµμΩ°%][A-Za-zµμΩ°_]*)(?P<sup>[⁰¹²³⁴⁵⁶⁷⁸⁹⁻]*)"
    r"|(?P<pow>\*\*|\^)\s*(?P<exp>\(?\s*-?\d+\s*\)?)|(?P<op>[*/])|(?P<open>\()|(?P<close>\))"
    r"|(?P<one>1)(?=\s*/))"
)
_NOT_UNITS = {"inf", "infinity", "nan"}


def unit_syntax_problem(text: str) -> str | None:
    """Why `text` is not a unit expression, or None when it is one.

    A unit is unit names (``bar``, ``cm``, ``L``, ``µm``, ``%``) joined by ``*``, ``/`` or a
    space, with integer powers (``^2``, ``**2``, ``²``), parentheses (at most
    :data:`MAX_UNIT_DEPTH` deep) and ``1/...``. Anything else — a second number
    (``"70 bar 2"``), a sum (``"70 bar + 30 bar"``), punctuation or a comment (``"70 bar!"``,
    ``"70 bar # typo"``), a symbol (``"1 🔥 bar"``), ``inf`` or ``nan`` as a unit — is
    refused, so that a quantity is exactly a number and a unit.

    Examples
    --------
    >>> unit_syntax_problem("m^3/(s*Pa)") is None
    True
    >>> unit_syntax_problem("bar 2")
    "unexpected '2' after 'bar'"
    """
    pos, depth, prev, operand = 0, 0, "", False  # operand: the last token ends a factor
    text = text.rstrip()
    while pos < len(text):
        m = _UNIT_TOKEN.match(text, pos)
        if m is None:
            bad = text[pos:].strip()[:12]
            where = f" after {prev!r}" if prev else ""
            return f"unexpected {bad!r}{where}"
        tok = m.group(0).strip()
        if m.group("name"):
            if m.group("name").lower() in _NOT_UNITS:
                return f"{m.group('name')!r} is not a unit"
            operand = True
        elif m.group("one"):
            operand = True
        elif m.group("pow"):
            if not operand:
                return f"a power {tok!r} must follow a unit"
        elif m.group("op"):
            if not operand:
                return f"{tok!r} must follow a unit"
            operand = False
        elif m.group("open"):
            if operand:
                return f"'(' after {prev!r}: write * or / between units"
            depth += 1
            if depth > MAX_UNIT_DEPTH:
                return f"parentheses nested deeper than {MAX_UNIT_DEPTH}"
        else:
            depth -= 1
            if depth < 0 or not operand:
                return "unbalanced parentheses"
        prev, pos = tok, m.end()
    if depth:
        return "unbalanced parentheses"
    if not operand:
        return f"the unit ends in {prev!r}"
    return None


def registry() -> Any:
    """The shared pint ``UnitRegistry``, created on first call (thread-safe)."""
    global _REGISTRY
    if _REGISTRY is None:
        with _LOCK:
            if _REGISTRY is None:
                import pint

                ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=False)
                ureg.define("micron = micrometer = um_")
                ureg.define("gpm = US_liquid_gallon / minute")  # datasheets' US gal/min
                _REGISTRY = ureg
    return _REGISTRY


def describe_unit(unit: str) -> str:
    """Human description of the expected quantity for an SI unit string.

    Parameters
    ----------
    unit : str
        SI unit as in :data:`hydrodrive.params.UNITS` (``"Pa"``, ``"m^2"``, ``"-"`` ...).

    Returns
    -------
    str
        E.g. ``'a pressure (e.g. "70 bar", Pa)'``.
    """
    kind, example = KINDS.get(unit, (f"a quantity in {unit}", f"1 {unit}"))
    if unit == "-":
        return f'{kind} (e.g. "{example}" or "20 %")'
    return f'{kind} (e.g. "{example}", {unit})'


def _pint_unit(unit: str) -> str:
    return "dimensionless" if unit in ("-", "") else unit


def _kind_of(q: Any) -> str:
    """Name of the kind of quantity of a pint quantity (``"mass"``, ``"a pressure"``...)."""
    ureg = registry()
    dim = q.dimensionality
    for unit, (kind, _) in KINDS.items():
        if unit in ("rad/s", "rad"):
            continue
        try:
            if ureg.Quantity(1.0, _pint_unit(unit)).dimensionality == dim:
                return kind.split(" ", 1)[1] if " " in kind else kind
        except Exception:  # noqa: BLE001 - a table entry pint cannot read is skipped
            continue
    return f"units of {dim}"


def _has_angle(q: Any) -> bool:
    ureg = registry()
    for name, _power in q.unit_items():
        root = ureg.get_root_units(name)[1]
        if _ANGLE_ROOT in str(root):
            return True
    return False


#: longest value echoed in a message [characters]; longer ones are shortened
SHOW_LIMIT = 80


def _show(text: object) -> str:
    if type(text).__module__ == "numpy" and hasattr(text, "item"):
        text = text.item()  # 1.0, not np.float64(1.0)
    if isinstance(text, str):
        if len(text) > SHOW_LIMIT:
            return f'"{text[:SHOW_LIMIT - 20]}..." ({len(text)} characters)'
        return f'"{text}"'
    shown = repr(text)
    return shown if len(shown) <= SHOW_LIMIT else shown[:SHOW_LIMIT - 20] + "... (shortened)"


class _Bad(ValueError):
    """Raised internally with the message part after ``field = value:``."""


def _convert(text: object, unit: str) -> float:
    """SI value of `text` in `unit`; raises _Bad with the reason."""
    expected = describe_unit(unit)
    if isinstance(text, bool) or not isinstance(text, int | float | str):
        kinds = {dict: "a table", list: "an array", bool: "a boolean"}
        kind = kinds.get(type(text), type(text).__name__)
        raise _Bad(f"expected {expected}, got {kind}")
    if not isinstance(text, str):
        try:
            x = float(text)
        except OverflowError:  # an integer beyond float64
            raise _Bad(f"expected {expected}: must be finite (got a {len(str(text))}-digit "
                       "integer)") from None
    else:
        s = text.strip()
        if not s:
            raise _Bad(f"expected {expected}, got an empty string")
        if len(s) > MAX_QUANTITY_LENGTH:
            raise _Bad(f"expected {expected}: longer than {MAX_QUANTITY_LENGTH} characters")
        m = _NUMBER.match(s)
        if m is None:
            raise _Bad(f"expected {expected}: a quantity must start with a number")
        rest = s[m.end():].strip()
        if "," in s:
            raise _Bad(f"expected {expected}: use a decimal point, not a comma")
        problem = unit_syntax_problem(rest) if rest else None
        if problem is not None:
            raise _Bad(f"expected {expected}; a quantity is one number and a unit: {problem}")
        if not rest:
            x = float(s)
        else:
            from hydrodrive.scenario._fastunits import convert

            fast = convert(float(m.group(0)), rest, unit)
            x = fast if fast is not None else _convert_pint(s, unit, expected)
    if not math.isfinite(x):
        raise _Bad(f"expected {expected}: must be finite")
    return x


def _convert_pint(s: str, unit: str, expected: str) -> float:
    ureg = registry()
    import pint

    try:
        q = ureg.Quantity(s)
    except pint.UndefinedUnitError as exc:
        name = getattr(exc, "unit_names", None) or str(exc)
        if isinstance(name, tuple | list):
            name = ", ".join(map(str, name))
        raise _Bad(f"expected {expected}: unknown unit {name!r}") from None
    except Exception:  # noqa: BLE001 - pint raises many types for malformed text
        raise _Bad(f"expected {expected}: the unit cannot be read (write it as, e.g., "
                   f"\"{KINDS.get(unit, ('', '1 ' + unit))[1]}\")") from None
    if not isinstance(q, ureg.Quantity) or not math.isfinite(float(q.magnitude)):
        raise _Bad(f"expected {expected}: the unit cannot be read")
    target = _pint_unit(unit)
    try:
        if unit == "rad/s" and not _has_angle(q) and q.check("1/[time]"):
            return float(q.to("1/s").magnitude) * 2.0 * math.pi
        if unit == "Hz" and _has_angle(q) and q.check("1/[time]"):
            return float(q.to("rad/s").magnitude) / (2.0 * math.pi)
        return float(q.to(target).magnitude)
    except pint.DimensionalityError:
        raise _Bad(f"expected {expected}, got {_kind_of(q)}") from None
    except pint.OffsetUnitCalculusError:
        raise _Bad(f"expected {expected}: a unit with an offset (degC, degF) cannot be "
                   "used here") from None
    except Exception:  # noqa: BLE001 - anything else pint cannot convert
        raise _Bad(f"expected {expected}: cannot be converted to {unit}") from None


def parse_quantity(text: object, unit: str, field: str) -> float:
    """Convert a quantity as written (``"70 bar"``, ``7e6``) to a float in SI `unit`.

    Parameters
    ----------
    text : str or float or int
        The value as written: a number (taken as SI, in `unit`) or a string ``"<number>
        <unit>"`` (``"70 bar"``, ``"11.43 cm^2"``, ``"6 L/min"``, ``"20 %"``). A string
        holding only a number is SI too.
    unit : str
        Expected SI unit (``"Pa"``, ``"m^2"``, ``"rad/s"``, ``"-"`` for dimensionless).
    field : str
        Key path used in the error message (``"drive.supply.ps"``).

    Returns
    -------
    float
        The value in `unit` [SI].

    Raises
    ------
    ParameterError
        Wrong dimension, unknown unit, malformed text, NaN/inf, or not a number at all.

    Examples
    --------
    >>> parse_quantity("70 bar", "Pa", "supply.ps")
    7000000.0
    >>> parse_quantity(0.5, "Hz", "command.frequency")
    0.5
    """
    try:
        return _convert(text, unit)
    except _Bad as exc:
        raise quantity_error(field, text, str(exc)) from None


def check_unit(unit_text: str, unit: str, field: str) -> float:
    """Scale factor from a unit name (``"ms"``, ``"mV"``) to SI `unit`.

    Parameters
    ----------
    unit_text : str
        A unit as written, without a number (``"ms"``, ``"bar"``).
    unit : str
        Expected SI unit.
    field : str
        Key path for the error message.

    Returns
    -------
    float
        The SI value of one `unit_text` [unit].
    """
    if not isinstance(unit_text, str) or not unit_text.strip():
        raise quantity_error(field, unit_text, f"expected a unit of {describe_unit(unit)}")
    return parse_quantity(f"1 {unit_text.strip()}", unit, field)


def show(value: object) -> str:
    """A value as it is written in TOML: strings in double quotes, numbers as they are."""
    return _show(value)


def quantity_error(field: str, value: object, allowed: str) -> ParameterError:
    """A ParameterError whose message shows `value` as written in TOML (``"70 kg"``)."""
    exc = ParameterError(field, value, allowed)
    exc.args = (f"{field} = {_show(value)}: {allowed}",)
    return exc
