"""The scenario schema: pydantic v2 models of the ``[drive]``, ``[command]``, ``[simulation]``
tables of a scenario file.

Every table forbids unknown keys (with a "did you mean"); every leaf value is read by one of
the validators below, which accept a number (SI) or a quantity string with units and check its
dimension and bounds. The models hold SI floats; :mod:`hydrodrive.scenario.build` turns them
into a :class:`hydrodrive.params.Drive`, a :mod:`hydrodrive.commands` command and the keyword
arguments of :func:`hydrodrive.simulation.simulate`.

This module deliberately does not use ``from __future__ import annotations``: the models are
created inside factories (one family of signal models per unit: volts for an open-loop
command, metres for a position reference, m/s for a velocity reference, newtons for a load
force) and their annotations must be evaluated where they are written.
"""

import dataclasses
import difflib
import functools
import math
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    model_validator,
)
from pydantic_core import PydanticCustomError

from hydrodrive.limits import ATOL_MAX, RTOL_MAX, RTOL_MIN
from hydrodrive.scenario.units import KINDS, _Bad, _convert, check_unit, describe_unit

# ------------------------------------------------------------------------------ constants
MODELS = ("generalised", "fundamental")
X_FACTORS = ("exact", "quartic", "quartic-exact", "numerical", "loaded")
SOLVERS = ("auto", "rk45", "rosenbrock", "scipy")
SCIPY_METHODS = ("LSODA", "Radau", "BDF", "RK45", "DOP853")
COMPONENTS = ("valve", "ports", "fluid", "cylinder", "load", "supply")
OPEN_LOOP_TYPES = ("step", "square", "sawtooth", "triangle", "sine", "ramp", "constant", "table")
CONTROL_TYPES = ("position_control", "velocity_control")
COMMAND_TYPES = (*OPEN_LOOP_TYPES, "sum", *CONTROL_TYPES)
#: unit of a signal's level -> unit of its rate (a ramp's slope)
RATE_UNITS = {"V": "V/s", "m": "m/s", "m/s": "m/s^2", "N": "N/s"}


def did_you_mean(word: str, allowed: list[str] | tuple[str, ...]) -> str:
    """``" (did you mean 'ps'?)"`` for the closest of `allowed`, or ``""``."""
    close = difflib.get_close_matches(str(word), list(allowed), n=1, cutoff=0.6)
    if not close and len(str(word)) >= 3:
        close = [a for a in allowed if a.startswith(str(word))][:1]
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown(what: str, word: Any, allowed: list[str] | tuple[str, ...]) -> str:
    """``"unknown model 'x' (did you mean 'y'?); allowed: a, b"``."""
    hint = did_you_mean(word, allowed) if isinstance(word, str) else ""
    return f"unknown {what}{hint}; allowed: " + ", ".join(allowed)


def _fail(reason: str) -> PydanticCustomError:
    return PydanticCustomError("hd_value", "{reason}", {"reason": reason})


# ----------------------------------------------------------------------------- validators
class _Quantity:
    """Before-validator: a number (SI) or quantity string -> SI float, with bounds."""

    def __init__(
        self,
        unit: str,
        *,
        gt: float | None = None,
        ge: float | None = None,
        lt: float | None = None,
        le: float | None = None,
        nullable: bool = False,
    ) -> None:
        self.unit, self.gt, self.ge, self.lt, self.le = unit, gt, ge, lt, le
        self.nullable = nullable

    def __call__(self, value: Any) -> float | None:
        if self.nullable and isinstance(value, str) and value.strip().lower() == "none":
            return None
        bare = bare_number_problem(value, self.unit)
        if bare:
            raise _fail(bare)
        try:
            x = _convert(value, self.unit)
        except _Bad as exc:
            reason = str(exc)
            if self.nullable:
                reason += ' (or "none")'
            raise _fail(reason) from None
        u = "" if self.unit == "-" else f" {self.unit}"
        if self.gt is not None and not x > self.gt:
            raise _fail(f"must be > {self.gt:g}{u} (got {x:g}{u})")
        if self.ge is not None and not x >= self.ge:
            raise _fail(f"must be >= {self.ge:g}{u} (got {x:g}{u})")
        if self.lt is not None and not x < self.lt:
            raise _fail(f"must be < {self.lt:g}{u} (got {x:g}{u})")
        if self.le is not None and not x <= self.le:
            raise _fail(f"must be <= {self.le:g}{u} (got {x:g}{u})")
        return x


def bare_number_problem(value: Any, unit: str) -> str | None:
    """Why `value` may not stand for a quantity in `unit`: a bare number (or a string holding
    only a number) for a dimensional key is refused, since ``ps = 210`` would silently be
    210 Pa (docs/scenarios.md, "Units"). Zero (the same in every unit) and dimensionless keys
    (unit ``"-"``) may be bare. None when `value` is acceptable."""
    if unit in ("-", ""):
        return None
    if isinstance(value, bool):
        return None
    if isinstance(value, str):
        try:
            number = float(value.strip())
        except ValueError:
            return None
        text = value.strip()
    elif isinstance(value, int | float):
        number, text = (1.0 if abs(value) > 1e300 else float(value)), repr(value)
        if len(text) > 40:
            return None  # too large for float64: refused as not finite
    else:
        return None
    if number == 0.0:
        return None
    kind, example = KINDS.get(unit, (f"a quantity in {unit}", f"1 {unit}"))
    return (f"a bare number needs a unit: {kind} is written like \"{example}\" (write "
            f"\"{text} {unit}\" if SI is meant)")


def Q(unit: str, **bounds: Any) -> Any:  # noqa: N802 - reads like a type in annotations
    """Annotation of a quantity field in SI `unit` (``Q("Pa")``, ``Q("s", gt=0)``)."""
    return Annotated[Any, BeforeValidator(_Quantity(unit, **bounds))]


class _QuantityArray:
    """Before-validator: an array of numbers / quantity strings -> list of SI floats."""

    def __init__(self, unit: str, length: int | None = None, nullable: bool = False) -> None:
        self.unit, self.length, self.nullable = unit, length, nullable

    def __call__(self, value: Any) -> list[float] | None:
        if self.nullable and isinstance(value, str) and value.strip().lower() == "none":
            return None
        n = f"{self.length} " if self.length else ""
        what = f"an array of {n}values, each {describe_unit(self.unit)}"
        if self.nullable:
            what += ' (or "none")'
        if not isinstance(value, list):
            raise _fail(f"expected {what}")
        if self.length is not None and len(value) != self.length:
            raise _fail(f"expected {what}; got {len(value)} values")
        out = []
        for i, item in enumerate(value):
            bare = bare_number_problem(item, self.unit)
            if bare:
                raise _fail(f"element [{i}] = {item!r}: {bare}")
            try:
                out.append(_convert(item, self.unit))
            except _Bad as exc:
                raise _fail(f"element [{i}] = {item!r}: {exc}") from None
        return out


def QArray(unit: str, **kw: Any) -> Any:  # noqa: N802
    """Annotation of an array-of-quantities field."""
    return Annotated[Any, BeforeValidator(_QuantityArray(unit, **kw))]


#: other spellings accepted for a choice -> the name used everywhere else
ALIASES = {"generalized": "generalised"}


class _Choice:
    """Before-validator: one of a fixed set of strings (or an alias of one, see
    :data:`ALIASES`), with a did-you-mean."""

    def __init__(self, what: str, options: tuple[str, ...]) -> None:
        self.what, self.options = what, options

    def __call__(self, value: Any) -> str:
        if isinstance(value, str):
            value = ALIASES.get(value, value) if ALIASES.get(value) in self.options else value
            if value in self.options:
                return value
        raise _fail(unknown(self.what, value, self.options))


def Choice(what: str, options: tuple[str, ...]) -> Any:  # noqa: N802
    """Annotation of a string field restricted to `options`."""
    return Annotated[Any, BeforeValidator(_Choice(what, options))]


class _Integer:
    def __init__(self, gt: int, le: int) -> None:
        self.gt, self.le = gt, le

    def __call__(self, value: Any) -> int:
        x = value
        expected = f"expected an integer, {self.gt} < n <= {self.le:.0e} (e.g. 100000)"
        if isinstance(value, str):
            try:
                x = float(value.strip().replace("_", ""))
            except ValueError:
                raise _fail(expected) from None
        if isinstance(x, float):
            if not (math.isfinite(x) and x.is_integer()):
                raise _fail(expected)
            if not self.gt < x <= self.le:  # before int(): 1e300 is an integer too
                raise _fail(f"{expected}; got {x:g}")
            x = int(x)
        if isinstance(x, bool) or not isinstance(x, int):
            raise _fail(expected)
        if not self.gt < x <= self.le:
            got = f"{x:.6g}" if abs(x) < 10**300 else f"a {len(str(abs(x)))}-digit integer"
            raise _fail(f"{expected}; got {got}")
        return x


def Integer(gt: int = 0, le: int = 10**12) -> Any:  # noqa: N802
    """Annotation of an integer field (`gt` < n <= `le`)."""
    return Annotated[Any, BeforeValidator(_Integer(gt, le))]


def _boolean(value: Any) -> bool:
    if not isinstance(value, bool):
        raise _fail("expected true or false")
    return value


Boolean = Annotated[Any, BeforeValidator(_boolean)]


def _text(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise _fail("expected a non-empty string")
    return value


Text = Annotated[Any, BeforeValidator(_text)]


# ---------------------------------------------------------------------------------- base
class Strict(BaseModel):
    """A table of the scenario file: frozen, unknown keys rejected with a "did you mean"."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    _what: ClassVar[str] = "key"

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            allowed = list(cls.model_fields)
            extra = [str(k) for k in data if k not in cls.model_fields]
            if extra:
                # a "did you mean" for the first ones only: messages list 25 problems
                lines = [(k, unknown(cls._what, k, allowed)) for k in extra[:25]]
                lines += [(k, f"unknown {cls._what}") for k in extra[25:]]
                # the known keys are checked too, so that one misspelt key does not hide
                # the other problems of its table (a missing key, a wrong dimension)
                try:
                    cls.model_validate({k: v for k, v in data.items() if k in cls.model_fields})
                    inner: list[Any] = []
                except ValidationError as exc:
                    inner = exc.errors(include_url=False)
                raise PydanticCustomError(
                    "hd_unknown", "{reason}",
                    {"reason": lines[0][1], "unknown": lines, "inner": inner},
                )
        return data

    def given(self) -> dict[str, Any]:
        """The fields written in the file (not the defaults), in declaration order."""
        return {k: getattr(self, k) for k in type(self).model_fields if k in self.model_fields_set}


# ------------------------------------------------------------------------------- signals
def _signal_models(unit: str) -> dict[str, type[Strict]]:
    """One model per primitive signal type whose levels are in `unit` (V, m, m/s, N)."""
    rate = RATE_UNITS[unit]

    class Step(Strict):
        """``level`` from ``t0`` on, 0 before."""

        type: Literal["step"]
        level: Q(unit)
        t0: Q("s", ge=0.0) = 0.0

    class Square(Strict):
        """``offset ± amplitude``, switching every half period."""

        type: Literal["square"]
        amplitude: Q(unit)
        frequency: Q("Hz", gt=0.0)
        offset: Q(unit) = 0.0

    class Sawtooth(Strict):
        type: Literal["sawtooth"]
        amplitude: Q(unit)
        frequency: Q("Hz", gt=0.0)
        offset: Q(unit) = 0.0

    class Triangle(Strict):
        type: Literal["triangle"]
        amplitude: Q(unit)
        frequency: Q("Hz", gt=0.0)
        offset: Q(unit) = 0.0

    class Sine(Strict):
        type: Literal["sine"]
        amplitude: Q(unit)
        frequency: Q("Hz", gt=0.0)
        offset: Q(unit) = 0.0
        phase: Q("rad") = 0.0

    class Ramp(Strict):
        type: Literal["ramp"]
        slope: Q(rate)
        t0: Q("s", ge=0.0) = 0.0

    class Constant(Strict):
        type: Literal["constant"]
        level: Q(unit)

    class Table(Strict):
        """Inline knots (``t``, ``values``) or a CSV file (``csv``, columns, units)."""

        type: Literal["table"]
        t: QArray("s") = None
        values: QArray(unit) = None
        csv: Text = None
        time_column: Text = "t"
        value_column: Text = None
        time_unit: Text = None
        value_unit: Text = None

    models = {
        "step": Step, "square": Square, "sawtooth": Sawtooth, "triangle": Triangle,
        "sine": Sine, "ramp": Ramp, "constant": Constant, "table": Table,
    }
    for tag, cls in models.items():
        cls.unit = unit  # type: ignore[attr-defined]
        cls._what = f'key for type = "{tag}"'
    return models


#: most terms of one sum [-] (each is a primitive signal evaluated at every step)
MAX_TERMS = 256


def _few_terms(value: Any) -> Any:
    if isinstance(value, list) and len(value) > MAX_TERMS:
        raise _fail(f"a sum holds at most {MAX_TERMS} terms (got {len(value)})")
    return value


def _union(models: list[type[Strict]]) -> Any:
    return Annotated[Union[tuple(models)], Field(discriminator="type")]  # noqa: UP007


@functools.cache
def signal_types(unit: str) -> dict[str, type[Strict]]:
    """Models of every signal type in `unit`, primitives and ``sum``."""
    prim = _signal_models(unit)
    Term = _union(list(prim.values()))  # noqa: N806

    class SumSignal(Strict):
        """``[[...terms]]``: the sum of primitive signals."""

        type: Literal["sum"]
        terms: Annotated[list[Term], BeforeValidator(_few_terms), Field(min_length=1)]

    SumSignal.unit = unit  # type: ignore[attr-defined]
    SumSignal._what = 'key for type = "sum"'
    return {**prim, "sum": SumSignal}


def signal(unit: str) -> Any:
    """Annotation of a signal table in `unit` (any primitive type or ``sum``)."""
    return _union(list(signal_types(unit).values()))


def _signal_or_value(value: Any) -> str:
    return "signal" if isinstance(value, dict) else "value"


def signal_or_value(unit: str) -> Any:
    """Annotation of a field that is either a constant quantity or a signal table."""
    return Annotated[
        Union[Annotated[signal(unit), Tag("signal")], Annotated[Q(unit), Tag("value")]],  # noqa: UP007
        Discriminator(_signal_or_value),
    ]


# ---------------------------------------------------------------------------- controllers
class PositionControl(Strict):
    """Closed-loop position control: ``[command.reference]`` in metres."""

    _what: ClassVar[str] = 'key for type = "position_control"'
    type: Literal["position_control"]
    reference: signal_or_value("m")
    kp: Q("V/m", ge=0.0)
    ki: Q("V/(m*s)", ge=0.0) = 0.0
    u_max: Q("V") = 10.0
    u_min: Q("V") = None


class VelocityControl(Strict):
    """Closed-loop velocity control: ``[command.reference]`` in m/s."""

    _what: ClassVar[str] = 'key for type = "velocity_control"'
    type: Literal["velocity_control"]
    reference: signal_or_value("m/s")
    kp: Q("V/(m/s)", ge=0.0)
    ki: Q("V/m", ge=0.0) = 0.0
    u_max: Q("V") = 10.0
    u_min: Q("V") = None


Command = _union([*signal_types("V").values(), PositionControl, VelocityControl])


# ---------------------------------------------------------------------------------- drive
def _drive_field(path: str, unit: str, default: Any) -> Any:
    nullable = default is None
    if path == "ports.laps":
        return QArray("m", length=4, nullable=True)
    if path == "load.force":
        return signal_or_value("N")
    return Q(unit, nullable=nullable)


@functools.cache
def drive_model() -> type[Strict]:
    """The ``[drive]`` table: ``preset`` and one sub-table per component (from params.UNITS)."""
    from pydantic import create_model

    from hydrodrive import params

    sections: dict[str, Any] = {}
    for comp in COMPONENTS:
        cls = params._COMPONENTS[comp]
        defaults = {f.name: f.default for f in dataclasses.fields(cls)}
        fields: dict[str, Any] = {}
        for path, unit in params.UNITS.items():
            c, _, name = path.partition(".")
            if c == comp:
                fields[name] = (_drive_field(path, unit, defaults.get(name)), None)
        model = create_model(f"{comp.capitalize()}Table", __base__=Strict, **fields)
        model._what = f"{comp} field"
        sections[comp] = (model, None)
    model = create_model("DriveTable", __base__=Strict, preset=(Text, None), **sections)
    model._what = "drive key (preset or a component)"
    return model


# ----------------------------------------------------------------------------- simulation
#: shortest simulated time [s]: a thousandth of the fastest time scale of the model (the
#: valve's, about a millisecond); shorter runs (5e-324 s) are typing errors
T_END_MIN = 1e-6


class Simulation(Strict):
    """``[simulation]``: the keyword arguments of ``simulate()``."""

    _what: ClassVar[str] = "simulation setting"

    t_end: Q("s", ge=T_END_MIN)
    model: Choice("model", MODELS) = "generalised"
    x_factor: Choice("x_factor method", X_FACTORS) = "exact"
    x_rate: Boolean = None
    rtol: Q("-", ge=RTOL_MIN, le=RTOL_MAX) = None
    atol: Q("-", gt=0.0, le=ATOL_MAX) = None
    output_dt: Q("s", gt=0.0) = None
    x0: Q("m") = None
    solver: Choice("solver", SOLVERS) = None
    scipy_method: Choice("scipy method", SCIPY_METHODS) = None
    max_steps: Integer(0) = None
    max_wall_time: Q("s", gt=0.0) = None


# ------------------------------------------------------------------------------ top level
@functools.cache
def section_validators() -> dict[str, Any]:
    """``{"drive": ..., "command": ..., "simulation": ...}``: a pydantic TypeAdapter each.

    The three tables are validated separately so that the problems of all of them are found
    in one pass (and the ones that are valid can be checked further).
    """
    from pydantic import TypeAdapter

    return {
        "drive": TypeAdapter(drive_model()),
        "command": TypeAdapter(Command),
        "simulation": TypeAdapter(Simulation),
    }


def unit_scale(unit_text: str | None, unit: str, field: str) -> float:
    """SI value of one `unit_text` (``"ms"``) in `unit`; 1.0 when `unit_text` is None."""
    return 1.0 if unit_text is None else check_unit(unit_text, unit, field)

