"""A small exact parser for the common units, so that typical scenarios never load pint.

pint costs about 0.4 s to import and build its registry, more than the rest of
``hydrodrive check``. This module understands products, quotients, parentheses and integer
powers of the usual SI-prefixed units (m, g, s, A, N, Pa, bar, V, Hz, L, W, J; min, h,
rad, deg, %) and nothing else: anything it does not know returns None and the caller falls
back to pint, which also writes every error message. A test checks it against pint.
"""

from __future__ import annotations

import math
import re

# dimension exponents over (m, kg, s, A)
_Dim = tuple[int, int, int, int]
_ONE: _Dim = (0, 0, 0, 0)

#: name -> (factor to SI, dimension, prefixable, angle, hertz)
_UNITS: dict[str, tuple[float, _Dim, bool, bool, bool]] = {
    "m": (1.0, (1, 0, 0, 0), True, False, False),
    "g": (1e-3, (0, 1, 0, 0), True, False, False),
    "s": (1.0, (0, 0, 1, 0), True, False, False),
    "A": (1.0, (0, 0, 0, 1), True, False, False),
    "N": (1.0, (1, 1, -2, 0), True, False, False),
    "Pa": (1.0, (-1, 1, -2, 0), True, False, False),
    "bar": (1e5, (-1, 1, -2, 0), True, False, False),
    "V": (1.0, (2, 1, -3, -1), True, False, False),
    "W": (1.0, (2, 1, -3, 0), True, False, False),
    "J": (1.0, (2, 1, -2, 0), True, False, False),
    "Hz": (1.0, (0, 0, -1, 0), True, False, True),
    "L": (1e-3, (3, 0, 0, 0), True, False, False),
    "l": (1e-3, (3, 0, 0, 0), True, False, False),
    "min": (60.0, (0, 0, 1, 0), False, False, False),
    "h": (3600.0, (0, 0, 1, 0), False, False, False),
    "rad": (1.0, _ONE, False, True, False),
    "deg": (math.pi / 180.0, _ONE, False, True, False),
    "%": (0.01, _ONE, False, False, False),
}
_PREFIXES = {"n": 1e-9, "u": 1e-6, "µ": 1e-6, "μ": 1e-6, "m": 1e-3, "c": 1e-2, "d": 1e-1,
             "k": 1e3, "M": 1e6, "G": 1e9}
_SUPERSCRIPT = {"²": "^2", "³": "^3"}
_TOKEN = re.compile(r"\s*(\*\*|\^|[*/()]|-?\d+|[A-Za-zµμ%]+)")


class _Unknown(Exception):
    """The expression uses something this parser does not handle (use pint)."""


class _Term:
    __slots__ = ("angle", "dim", "factor", "hertz")

    def __init__(self, factor: float = 1.0, dim: _Dim = _ONE, angle: bool = False,
                 hertz: bool = False) -> None:
        self.factor, self.dim, self.angle, self.hertz = factor, dim, angle, hertz

    def mul(self, other: _Term, sign: int) -> _Term:
        f = self.factor * other.factor if sign > 0 else self.factor / other.factor
        dim = tuple(a + sign * b for a, b in zip(self.dim, other.dim, strict=True))
        return _Term(f, dim, self.angle or other.angle, self.hertz or other.hertz)  # type: ignore[arg-type]

    def pow(self, n: int) -> _Term:
        return _Term(self.factor**n, tuple(d * n for d in self.dim),  # type: ignore[arg-type]
                     self.angle, self.hertz)


def _lookup(name: str) -> _Term:
    if name in _UNITS:
        f, d, _, a, h = _UNITS[name]
        return _Term(f, d, a, h)
    for plen in (1,):
        p, rest = name[:plen], name[plen:]
        if p in _PREFIXES and rest in _UNITS and _UNITS[rest][2]:
            f, d, _, a, h = _UNITS[rest]
            return _Term(_PREFIXES[p] * f, d, a, h)
    raise _Unknown(name)


def _parse(text: str) -> _Term:
    for sup, rep in _SUPERSCRIPT.items():
        text = text.replace(sup, rep)
    tokens: list[str] = []
    pos = 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise _Unknown(text[pos:])
        tokens.append(m.group(1))
        pos = m.end()
    term, i = _expr(tokens, 0)
    if i != len(tokens):
        raise _Unknown(text)
    return term


def _expr(tokens: list[str], i: int) -> tuple[_Term, int]:
    term, i = _power(tokens, i)
    while i < len(tokens) and tokens[i] in ("*", "/"):
        sign = 1 if tokens[i] == "*" else -1
        rhs, i = _power(tokens, i + 1)
        term = term.mul(rhs, sign)
    return term, i


def _power(tokens: list[str], i: int) -> tuple[_Term, int]:
    term, i = _atom(tokens, i)
    if i < len(tokens) and tokens[i] in ("^", "**"):
        if i + 1 >= len(tokens) or not re.fullmatch(r"-?\d+", tokens[i + 1]):
            raise _Unknown("power")
        term = term.pow(int(tokens[i + 1]))
        i += 2
    return term, i


def _atom(tokens: list[str], i: int) -> tuple[_Term, int]:
    if i >= len(tokens):
        raise _Unknown("end")
    tok = tokens[i]
    if tok == "(":
        term, i = _expr(tokens, i + 1)
        if i >= len(tokens) or tokens[i] != ")":
            raise _Unknown("parenthesis")
        return term, i + 1
    if tok == "1":
        return _Term(), i + 1
    if not re.fullmatch(r"[A-Za-zµμ%]+", tok):
        raise _Unknown(tok)
    return _lookup(tok), i + 1


def convert(number: float, unit_text: str, target: str) -> float | None:
    """``number unit_text`` in SI `target`, or None when pint must decide (or complain).

    Parameters
    ----------
    number : float
        The magnitude as written.
    unit_text : str
        The unit part as written (``"cm^2"``, ``"L/min"``).
    target : str
        The SI unit of the field (``"m^2"``, ``"-"`` dimensionless).

    Returns
    -------
    float or None
        The SI value [target], or None for anything unknown or a dimension mismatch.
    """
    try:
        given = _parse(unit_text)
        want = _Term() if target in ("-", "") else _parse(target)
    except (_Unknown, OverflowError, ZeroDivisionError):
        return None
    if given.dim != want.dim:
        return None
    value = number * given.factor / want.factor
    per_second = given.dim == (0, 0, -1, 0)
    if target == "rad/s" and per_second and not given.angle:
        return value * 2.0 * math.pi  # cycles per second for an angular frequency
    if target == "Hz" and per_second and given.angle:
        return value / (2.0 * math.pi)
    return value
