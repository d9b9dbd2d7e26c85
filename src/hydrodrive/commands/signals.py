"""Input signals: immutable, vectorised in numpy, packable for the compiled loop.

A signal is a function of time, the valve voltage [V] of an open-loop command or the
reference [m], [m/s] of a controller. Signals add (``+``, ``-``) and scale by a float
(``*``, ``/``, unary ``-``); a sum is flat, a tuple of terms. ``signal(t)`` evaluates in
numpy; ``signal.pack()`` gives the ``(terms, table)`` arrays read by
:func:`hydrodrive.commands.signal_value`; ``signal.breakpoints(t_end)`` lists the times
where the value or the slope jumps, where the integrator must restart.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from hydrodrive.commands import _codes as k
from hydrodrive.errors import ParameterError

_EMPTY = np.empty(0, dtype=np.float64)


def _real(field: str, value: object, unit: str = "", *, positive: bool = False) -> float:
    """``value`` as a finite float, else ParameterError naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(field, value, "must be a real number", unit)
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(field, value, "must be finite", unit)
    if positive and not x > 0.0:
        raise ParameterError(field, value, "must be > 0", unit)
    return x


def _times(t_end: float) -> float:
    return _real("t_end", t_end, "s", positive=True)


def _grid(period: float, t_end: float) -> np.ndarray:
    """Multiples ``k * period`` (k >= 1) strictly inside (0, t_end)."""
    n = math.ceil(t_end / period) + 1
    ts = np.arange(1, n + 1, dtype=np.float64) * period
    return ts[ts < t_end]


def _as_time_array(t: Any) -> np.ndarray:
    return np.asarray(t, dtype=np.float64)


class Signal:
    """Base of every signal: arithmetic, evaluation, packing, breakpoints.

    Subclasses are frozen dataclasses. ``signal(t, t_ref=None)`` evaluates the signal at
    ``t`` [s] (a float or a numpy array), with the piece of every piecewise term chosen
    from ``t_ref`` (default ``t``: the ordinary right-continuous signal).
    """

    # -- arithmetic -------------------------------------------------------------------
    def __add__(self, other: object) -> Signal:
        if isinstance(other, Signal):
            return Sum((*_terms(self), *_terms(other)))
        if isinstance(other, numbers.Real) and not isinstance(other, bool):
            return Sum((*_terms(self), Constant(float(other))))
        return NotImplemented

    def __radd__(self, other: object) -> Signal:
        if isinstance(other, numbers.Real) and not isinstance(other, bool):
            if other == 0:  # so that builtin sum() of signals adds no constant term
                return self
            return Sum((Constant(float(other)), *_terms(self)))
        return NotImplemented

    def __sub__(self, other: object) -> Signal:
        if isinstance(other, Signal):
            return self + (-1.0) * other
        if isinstance(other, numbers.Real) and not isinstance(other, bool):
            return self + (-float(other))
        return NotImplemented

    def __rsub__(self, other: object) -> Signal:
        if isinstance(other, numbers.Real) and not isinstance(other, bool):
            return (-1.0) * self + float(other)
        return NotImplemented

    def __mul__(self, factor: object) -> Signal:
        if isinstance(factor, bool) or not isinstance(factor, numbers.Real):
            return NotImplemented
        g = _real("gain", factor)
        if isinstance(self, Sum):
            return Sum(tuple(g * term for term in self.terms))
        if isinstance(self, Scaled):
            return Scaled(self.signal, self.gain * g)
        return Scaled(self, g)

    __rmul__ = __mul__

    def __truediv__(self, divisor: object) -> Signal:
        if isinstance(divisor, bool) or not isinstance(divisor, numbers.Real):
            return NotImplemented
        d = _real("divisor", divisor)
        if d == 0.0:
            raise ParameterError("divisor", divisor, "must be != 0")
        return self * (1.0 / d)

    def __neg__(self) -> Signal:
        return self * -1.0

    def __pos__(self) -> Signal:
        return self

    # -- evaluation -------------------------------------------------------------------
    def __call__(self, t: Any, t_ref: Any = None) -> Any:
        """Value at ``t`` [s]; pieces chosen from ``t_ref`` [s] (default ``t``).

        Returns a float for scalar input, else a float64 array of the broadcast shape.
        """
        ta = _as_time_array(t)
        tr = ta if t_ref is None else _as_time_array(t_ref)
        ta, tr = np.broadcast_arrays(ta, tr)
        out = np.zeros(ta.shape, dtype=np.float64)
        for gain, leaf in self._leaves():
            out = out + gain * leaf._value(ta, tr)
        return float(out) if out.ndim == 0 else out

    def _value(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        raise NotImplementedError(type(self).__name__)

    # -- structure ----------------------------------------------------------------------
    def _leaves(self) -> Iterator[tuple[float, Signal]]:
        """(gain, primitive) pairs of the flattened sum."""
        yield 1.0, self

    def _row(self, table_start: int) -> tuple[list[float], np.ndarray | None]:
        """(kind, p1 .. p6) of a primitive and its table knots (or None)."""
        raise NotImplementedError(type(self).__name__)

    def _own_breakpoints(self, t_end: float) -> np.ndarray:
        return _EMPTY

    def breakpoints(self, t_end: float) -> np.ndarray:
        """Times in (0, t_end) [s] where the value or the slope jumps.

        Parameters
        ----------
        t_end : float
            End of the simulation [s], > 0.

        Returns
        -------
        numpy.ndarray
            Sorted, unique float64 times [s], strictly between 0 and ``t_end``.
        """
        te = _times(t_end)
        parts = [leaf._own_breakpoints(te) for _, leaf in self._leaves()]
        bp = np.unique(np.concatenate([_EMPTY, *parts]))
        return bp[(bp > 0.0) & (bp < te)]

    def pack(self) -> tuple[np.ndarray, np.ndarray]:
        """The ``(terms, table)`` arrays for :func:`hydrodrive.commands.signal_value`.

        Returns
        -------
        terms : numpy.ndarray
            float64, C-contiguous, shape (n_terms, 8): kind, gain, p1 .. p6.
        table : numpy.ndarray
            float64, C-contiguous, shape (m, 2): all table knots (time [s], value).
        """
        rows: list[list[float]] = []
        knots: list[np.ndarray] = []
        start = 0
        for gain, leaf in self._leaves():
            params, kn = leaf._row(start)
            row = [float(params[0]), gain, *params[1:]]
            rows.append(row + [0.0] * (k.N_COLUMNS - len(row)))
            if kn is not None:
                knots.append(kn)
                start += kn.shape[0]
        terms = np.ascontiguousarray(np.array(rows, dtype=np.float64).reshape(-1, k.N_COLUMNS))
        table = (
            np.ascontiguousarray(np.concatenate(knots), dtype=np.float64)
            if knots
            else np.empty((0, 2), dtype=np.float64)
        )
        return terms, table


def _terms(s: Signal) -> tuple[Signal, ...]:
    return s.terms if isinstance(s, Sum) else (s,)


def _set(obj: object, **values: float) -> None:
    for name, v in values.items():
        object.__setattr__(obj, name, v)


# -- composites ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Scaled(Signal):
    """``gain * signal`` for a primitive signal; build it with ``*``."""

    signal: Signal
    gain: float

    def __post_init__(self) -> None:
        if not isinstance(self.signal, Signal) or isinstance(self.signal, Sum | Scaled):
            raise ParameterError("Scaled.signal", self.signal, "must be a primitive Signal")
        _set(self, gain=_real("Scaled.gain", self.gain))

    def _leaves(self) -> Iterator[tuple[float, Signal]]:
        yield self.gain, self.signal


@dataclass(frozen=True)
class Sum(Signal):
    """Sum of primitive or scaled terms (flat); build it with ``+``."""

    terms: tuple[Signal, ...]

    def __post_init__(self) -> None:
        terms = tuple(self.terms)
        if not terms:
            raise ParameterError("Sum.terms", terms, "must hold at least one term")
        for term in terms:
            if not isinstance(term, Signal) or isinstance(term, Sum):
                raise ParameterError("Sum.terms", term, "must be primitive or scaled Signals")
        object.__setattr__(self, "terms", terms)

    def _leaves(self) -> Iterator[tuple[float, Signal]]:
        for term in self.terms:
            yield from term._leaves()


# -- primitives -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Constant(Signal):
    """``level`` for all t."""

    level: float

    def __post_init__(self) -> None:
        _set(self, level=_real("constant.level", self.level))

    def _value(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        return np.full(t.shape, self.level)

    def _row(self, table_start: int) -> tuple[list[float], None]:
        return [k.KIND_CONSTANT, self.level], None


@dataclass(frozen=True)
class Step(Signal):
    """0 before ``t0``, ``level`` from ``t0`` on (right-continuous)."""

    level: float
    t0: float = 0.0

    def __post_init__(self) -> None:
        _set(self, level=_real("step.level", self.level), t0=_real("step.t0", self.t0, "s"))

    def _value(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        return np.where(t_ref >= self.t0, self.level, 0.0)

    def _row(self, table_start: int) -> tuple[list[float], None]:
        return [k.KIND_STEP, self.level, self.t0], None

    def _own_breakpoints(self, t_end: float) -> np.ndarray:
        return np.array([self.t0])


@dataclass(frozen=True)
class _Wave(Signal):
    """A periodic wave ``offset + amplitude * shape`` with jumps (of value or slope) every
    ``_jump_every`` of a period; subclasses set the name, the kind code and the shape."""

    amplitude: float
    frequency: float
    offset: float = 0.0

    _label: ClassVar[str] = ""
    _kind: ClassVar[int] = -1
    _jump_every: ClassVar[float] = 1.0  # [periods]

    def __post_init__(self) -> None:
        name = self._label
        _set(
            self,
            amplitude=_real(f"{name}.amplitude", self.amplitude),
            frequency=_real(f"{name}.frequency", self.frequency, "Hz", positive=True),
            offset=_real(f"{name}.offset", self.offset),
        )

    def _row(self, table_start: int) -> tuple[list[float], None]:
        return [self._kind, self.amplitude, self.frequency, self.offset], None

    def _own_breakpoints(self, t_end: float) -> np.ndarray:
        return _grid(self._jump_every / self.frequency, t_end)


@dataclass(frozen=True)
class Square(_Wave):
    """``offset + amplitude`` on the first half of each period, ``offset - amplitude`` after."""

    _label: ClassVar[str] = "square"
    _kind: ClassVar[int] = k.KIND_SQUARE
    _jump_every: ClassVar[float] = 0.5

    def _value(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        half = np.floor(2.0 * self.frequency * t_ref)
        return self.offset + np.where(half % 2 == 0, self.amplitude, -self.amplitude)


@dataclass(frozen=True)
class Sawtooth(_Wave):
    """Rises linearly from ``-amplitude`` to ``+amplitude`` over each period, then jumps back."""

    _label: ClassVar[str] = "sawtooth"
    _kind: ClassVar[int] = k.KIND_SAWTOOTH
    _jump_every: ClassVar[float] = 1.0

    def _value(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        f = self.frequency
        n = np.floor(f * t_ref)
        return self.offset + self.amplitude * (2.0 * (f * t - n) - 1.0)


@dataclass(frozen=True)
class Triangle(_Wave):
    """Continuous triangle: ``-amplitude`` at t = 0, ``+amplitude`` at half period, back."""

    _label: ClassVar[str] = "triangle"
    _kind: ClassVar[int] = k.KIND_TRIANGLE
    _jump_every: ClassVar[float] = 0.5

    def _value(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        half = np.floor(2.0 * self.frequency * t_ref)
        s = 2.0 * self.frequency * t - half
        rising = self.amplitude * (2.0 * s - 1.0)
        return self.offset + np.where(half % 2 == 0, rising, -rising)


@dataclass(frozen=True)
class Sine(Signal):
    """``offset + amplitude * sin(2 pi frequency t + phase)``."""

    amplitude: float
    frequency: float
    offset: float = 0.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        _set(
            self,
            amplitude=_real("sine.amplitude", self.amplitude),
            frequency=_real("sine.frequency", self.frequency, "Hz", positive=True),
            offset=_real("sine.offset", self.offset),
            phase=_real("sine.phase", self.phase, "rad"),
        )

    def _value(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        return self.offset + self.amplitude * np.sin(2.0 * np.pi * self.frequency * t + self.phase)

    def _row(self, table_start: int) -> tuple[list[float], None]:
        return [k.KIND_SINE, self.amplitude, self.frequency, self.offset, self.phase], None


@dataclass(frozen=True)
class Ramp(Signal):
    """0 before ``t0``, ``slope * (t - t0)`` after (continuous; the slope jumps at t0)."""

    slope: float
    t0: float = 0.0

    def __post_init__(self) -> None:
        _set(self, slope=_real("ramp.slope", self.slope), t0=_real("ramp.t0", self.t0, "s"))

    def _value(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        return np.where(t_ref >= self.t0, self.slope * (t - self.t0), 0.0)

    def _row(self, table_start: int) -> tuple[list[float], None]:
        return [k.KIND_RAMP, self.slope, self.t0], None

    def _own_breakpoints(self, t_end: float) -> np.ndarray:
        return np.array([self.t0])


@dataclass(frozen=True, eq=False)
class Table(Signal):
    """Piecewise-linear interpolation of knots ``(t, values)``, holding the end values outside.

    ``t`` [s] strictly increasing, at least 2 knots, all finite. The knots are stored as
    read-only float64 arrays (equality is by value).
    """

    t: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        t = _knots("table.t", self.t)
        v = _knots("table.values", self.values)
        if t.shape != v.shape:
            raise ParameterError(
                "table.values", f"{v.shape[0]} values", f"must match the {t.shape[0]} times"
            )
        if t.shape[0] < 2:
            raise ParameterError("table.t", t.tolist(), "must hold at least 2 knots", "s")
        bad = np.nonzero(np.diff(t) <= 0.0)[0]
        if bad.size:
            i = int(bad[0]) + 1
            raise ParameterError(
                f"table.t[{i}]", float(t[i]), f"must be > t[{i - 1}] = {t[i - 1]!r}", "s"
            )
        t.flags.writeable = False
        v.flags.writeable = False
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "values", v)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Table):
            return NotImplemented
        return bool(np.array_equal(self.t, other.t) and np.array_equal(self.values, other.values))

    def __hash__(self) -> int:
        return hash((self.t.tobytes(), self.values.tobytes()))

    @classmethod
    def from_csv(cls, path: Any, time_column: str = "t", value_column: str | None = None) -> Table:
        """Read a table from a CSV file; see :func:`hydrodrive.commands.table_from_csv`."""
        from hydrodrive.commands.csv_table import table_from_csv

        return table_from_csv(path, time_column=time_column, value_column=value_column)

    def _value(self, t: np.ndarray, t_ref: np.ndarray) -> np.ndarray:
        tk, vk = self.t, self.values
        # segment index from t_ref: tk[i] <= t_ref < tk[i + 1]; clipped for the formula
        i = np.clip(np.searchsorted(tk, t_ref, side="right") - 1, 0, tk.size - 2)
        # same operation order as the compiled kernel, so both round alike
        inner = vk[i] + (vk[i + 1] - vk[i]) * (t - tk[i]) / (tk[i + 1] - tk[i])
        return np.where(t_ref < tk[0], vk[0], np.where(t_ref >= tk[-1], vk[-1], inner))

    def _row(self, table_start: int) -> tuple[list[float], np.ndarray]:
        return [k.KIND_TABLE, float(table_start), float(self.t.size)], np.column_stack(
            (self.t, self.values)
        )

    def _own_breakpoints(self, t_end: float) -> np.ndarray:
        # every knot: interior knots are slope jumps, and so are the end knots (hold -> slope)
        return np.array(self.t)


def _knots(field: str, values: Any) -> np.ndarray:
    try:
        a = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(field, values, "must be a 1-D sequence of numbers") from None
    if a.ndim != 1:
        raise ParameterError(field, values, "must be 1-D")
    bad = np.nonzero(~np.isfinite(a))[0]
    if bad.size:
        i = int(bad[0])
        raise ParameterError(f"{field}[{i}]", float(a[i]), "must be finite")
    return a


# -- factories ----------------------------------------------------------------------------------
def constant(level: float) -> Constant:
    """Constant signal ``level`` (e.g. [V])."""
    return Constant(level)


def step(level: float, t0: float = 0.0) -> Step:
    """Step from 0 to ``level`` at ``t0`` [s] (right-continuous: ``level`` at t = t0)."""
    return Step(level, t0)


def square(amplitude: float, frequency: float, offset: float = 0.0) -> Square:
    """Square wave: ``offset + amplitude`` for the first half period from t = 0, then minus.

    Parameters
    ----------
    amplitude : float
        Half the peak-to-peak value (e.g. [V]); negative flips the wave.
    frequency : float
        [Hz], > 0. The value jumps every half period ``1/(2 frequency)``.
    offset : float
        Mean value.
    """
    return Square(amplitude, frequency, offset)


def sawtooth(amplitude: float, frequency: float, offset: float = 0.0) -> Sawtooth:
    """Sawtooth: rises from ``offset - amplitude`` to ``offset + amplitude`` every period.

    ``frequency`` [Hz] > 0; the value jumps back at every period ``1/frequency``.
    """
    return Sawtooth(amplitude, frequency, offset)


def triangle(amplitude: float, frequency: float, offset: float = 0.0) -> Triangle:
    """Triangle: ``offset - amplitude`` at t = 0, rising to ``offset + amplitude`` at half
    period and falling back. Continuous; the slope jumps every half period. ``frequency`` [Hz].
    """
    return Triangle(amplitude, frequency, offset)


def sine(amplitude: float, frequency: float, offset: float = 0.0, phase: float = 0.0) -> Sine:
    """Sine ``offset + amplitude sin(2 pi frequency t + phase)``; ``frequency`` [Hz] > 0,
    ``phase`` [rad]. Smooth: no breakpoints."""
    return Sine(amplitude, frequency, offset, phase)


def ramp(slope: float, t0: float = 0.0) -> Ramp:
    """Ramp: 0 before ``t0`` [s], ``slope * (t - t0)`` after (``slope`` e.g. [V/s])."""
    return Ramp(slope, t0)


def table(t: Any, values: Any) -> Table:
    """Piecewise-linear table through ``(t[i], values[i])``, holding the end values outside.

    Parameters
    ----------
    t : array_like
        Knot times [s], finite, strictly increasing, at least 2.
    values : array_like
        Values at the knots (e.g. [V]), finite, same length as ``t``.
    """
    return Table(t, values)


def as_signal(value: Signal | float, field: str = "signal") -> Signal:
    """A Signal as it is, a real number as :func:`constant`; anything else is an error."""
    if isinstance(value, Signal):
        return value
    return Constant(_real(field, value))
