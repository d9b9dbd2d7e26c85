"""Every signal kind gives exactly the values of the reference formulas, to the last bit.

The reference below is an independent transcription of the signal formulas (docs/commands.md,
"Signals" and "Packing for the compiled loop") in two forms: numpy arrays (what
``signal(t, t_ref)`` computes) and a scalar Python loop over the packed ``terms`` / ``table``
rows (what the compiled kernel computes, with the same operation order). Both the numpy path and
the compiled path (``commands.evaluate`` and the ``signal_value`` kernel) must match them bit for
bit, for every kind, sums, scaled terms, tables and the left / right limits at breakpoints.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydrodrive import commands as c


# -- reference: numpy form ---------------------------------------------------------------------
def ref_numpy_leaf(leaf, t, tr):
    name = type(leaf).__name__
    if name == "Constant":
        return np.full(t.shape, leaf.level)
    if name == "Step":
        return np.where(tr >= leaf.t0, leaf.level, 0.0)
    if name == "Square":
        half = np.floor(2.0 * leaf.frequency * tr)
        return leaf.offset + np.where(half % 2 == 0, leaf.amplitude, -leaf.amplitude)
    if name == "Sawtooth":
        f = leaf.frequency
        n = np.floor(f * tr)
        return leaf.offset + leaf.amplitude * (2.0 * (f * t - n) - 1.0)
    if name == "Triangle":
        half = np.floor(2.0 * leaf.frequency * tr)
        s = 2.0 * leaf.frequency * t - half
        rising = leaf.amplitude * (2.0 * s - 1.0)
        return leaf.offset + np.where(half % 2 == 0, rising, -rising)
    if name == "Sine":
        return leaf.offset + leaf.amplitude * np.sin(2.0 * np.pi * leaf.frequency * t + leaf.phase)
    if name == "Ramp":
        return np.where(tr >= leaf.t0, leaf.slope * (t - leaf.t0), 0.0)
    if name == "Table":
        tk, vk = leaf.t, leaf.values
        i = np.clip(np.searchsorted(tk, tr, side="right") - 1, 0, tk.size - 2)
        inner = vk[i] + (vk[i + 1] - vk[i]) * (t - tk[i]) / (tk[i + 1] - tk[i])
        return np.where(tr < tk[0], vk[0], np.where(tr >= tk[-1], vk[-1], inner))
    raise AssertionError(name)


def leaves(sig):
    if isinstance(sig, c.Sum):
        for term in sig.terms:
            yield from leaves(term)
    elif isinstance(sig, c.Scaled):
        yield sig.gain, sig.signal
    else:
        yield 1.0, sig


def ref_numpy(sig, t, tr):
    out = np.zeros(t.shape, dtype=np.float64)
    for gain, leaf in leaves(sig):
        out = out + gain * ref_numpy_leaf(leaf, t, tr)
    return out


# -- reference: scalar form over the packed rows -----------------------------------------------
def ref_scalar(t, t_ref, terms, table):
    total = 0.0
    for row in terms:
        kind, gain, p1, p2, p3, p4 = int(row[0]), row[1], row[2], row[3], row[4], row[5]
        if kind == c.KIND_CONSTANT:
            v = p1
        elif kind == c.KIND_STEP:
            v = p1 if t_ref >= p2 else 0.0
        elif kind == c.KIND_SQUARE:
            k = math.floor(2.0 * p2 * t_ref)
            v = p3 + (p1 if k % 2 == 0 else -p1)
        elif kind == c.KIND_SAWTOOTH:
            n = math.floor(p2 * t_ref)
            v = p3 + p1 * (2.0 * (p2 * t - n) - 1.0)
        elif kind == c.KIND_TRIANGLE:
            k = math.floor(2.0 * p2 * t_ref)
            s = 2.0 * p2 * t - k
            v = p3 + p1 * (2.0 * s - 1.0) if k % 2 == 0 else p3 + p1 * (1.0 - 2.0 * s)
        elif kind == c.KIND_SINE:
            v = p3 + p1 * math.sin(2.0 * math.pi * p2 * t + p4)
        elif kind == c.KIND_RAMP:
            v = p1 * (t - p2) if t_ref >= p2 else 0.0
        elif kind == c.KIND_TABLE:
            start, last = int(p1), int(p1) + int(p2) - 1
            if t_ref < table[start, 0]:
                v = table[start, 1]
            elif t_ref >= table[last, 0]:
                v = table[last, 1]
            else:
                lo = start + int(np.searchsorted(table[start:last + 1, 0], t_ref, "right")) - 1
                t0, v0 = table[lo, 0], table[lo, 1]
                v = v0 + (table[lo + 1, 1] - v0) * (t - t0) / (table[lo + 1, 0] - t0)
        else:
            raise AssertionError(kind)
        total += gain * v
    return total


def ref_breakpoints(sig, t_end):
    parts = [np.empty(0)]
    for _, leaf in leaves(sig):
        name = type(leaf).__name__
        if name in ("Step", "Ramp"):
            parts.append(np.array([leaf.t0]))
        elif name == "Table":
            parts.append(np.array(leaf.t))
        elif name in ("Square", "Sawtooth", "Triangle"):
            period = (1.0 if name == "Sawtooth" else 0.5) / leaf.frequency
            n = math.ceil(t_end / period) + 1
            ts = np.arange(1, n + 1, dtype=np.float64) * period
            parts.append(ts[ts < t_end])
    bp = np.unique(np.concatenate(parts))
    return bp[(bp > 0.0) & (bp < t_end)]


# -- the signals --------------------------------------------------------------------------------
SIGNALS = {
    "constant": c.constant(3.5),
    "constant_negative": c.constant(-0.7),
    "step": c.step(2.0, t0=0.5),
    "step_negative_at_0": c.step(-1.25),
    "step_negative_t0": c.step(0.3, t0=-0.2),
    "square": c.square(2.0, 1.0, offset=0.5),
    "square_fast": c.square(-1.5, 7.3),
    "sawtooth": c.sawtooth(1.7, 2.0, offset=-0.3),
    "sawtooth_odd": c.sawtooth(0.9, 3.1),
    "triangle": c.triangle(1.5, 1.25, offset=0.25),
    "triangle_odd": c.triangle(-0.8, 2.9),
    "sine": c.sine(2.0, 1.0),
    "sine_phase": c.sine(1.3, 4.7, offset=0.4, phase=0.9),
    "ramp": c.ramp(3.0, t0=0.4),
    "ramp_negative": c.ramp(-0.6),
    "table": c.table([0.0, 0.5, 1.0, 2.0], [0.0, 2.0, -1.0, 0.5]),
    "table_two_knots": c.table([0.2, 1.7], [-1.0, 3.0]),
    "table_many_knots": c.table(np.linspace(-0.1, 2.6, 97), np.sin(np.linspace(0.0, 9.0, 97))),
    "scaled": 2.5 * c.square(1.0, 0.5),
    "scaled_negative": -c.sine(1.0, 2.0, 0.1, 0.2),
    "divided": c.triangle(2.0, 1.0) / 3.0,
    "sum": 2.0 * c.square(1.0, 0.5) + c.step(0.3, t0=1.0) - 0.1,
    "sum_all": (
        c.constant(0.2) + c.step(1.0, 0.3) - 0.5 * c.square(1.0, 1.5, 0.1)
        + c.sawtooth(0.4, 2.2) + c.triangle(0.7, 0.8, -0.2) + c.sine(0.9, 3.3, 0.0, 1.1)
        + 1.5 * c.ramp(0.25, 0.6) + c.table([0.0, 0.4, 1.1], [1.0, -1.0, 0.5])
        - 2.0 * c.table([0.3, 0.9, 1.4, 2.2], [0.0, 0.3, 0.1, -0.4])
    ),
    "radd_sum": sum([c.square(1.0, 2.0), c.sine(0.5, 1.0)]),
    "rsub": 1.0 - c.ramp(0.5, 0.2),
}


def grids(sig, t_end=2.5):
    """(t, t_ref) pairs: a plain grid (t_ref = t), the breakpoints themselves with their left and
    right limits, and every restart segment's ends with the segment midpoint as t_ref."""
    t = np.linspace(-0.5, 3.0, 701)
    bp = ref_breakpoints(sig, t_end)
    edges = np.concatenate(([0.0], bp, [t_end]))
    mid = 0.5 * (edges[:-1] + edges[1:])
    seg_t = np.concatenate((edges[:-1], edges[1:]))
    seg_r = np.concatenate((mid, mid))
    eps = 1e-9
    all_t = np.concatenate((t, bp, bp, bp, seg_t))
    all_r = np.concatenate((t, bp, bp - eps, bp + eps, seg_r))
    return all_t, all_r


def bits(a):
    return np.asarray(a, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("name", list(SIGNALS))
def test_numpy_path_bit_identical(name):
    sig = SIGNALS[name]
    t, tr = grids(sig)
    np.testing.assert_array_equal(bits(sig(t, tr)), bits(ref_numpy(sig, t, tr)))
    np.testing.assert_array_equal(bits(sig(t)), bits(ref_numpy(sig, t, t)))


@pytest.mark.parametrize("name", list(SIGNALS))
def test_compiled_path_bit_identical(name):
    sig = SIGNALS[name]
    t, tr = grids(sig)
    terms, table = sig.pack()
    want = np.array([ref_scalar(a, b, terms, table) for a, b in zip(t, tr, strict=True)])
    np.testing.assert_array_equal(bits(c.evaluate(sig, t, tr)), bits(want))
    kernel = [c.signal_value(float(a), float(b), terms, table) for a, b in zip(t[::7], tr[::7],
                                                                             strict=True)]
    np.testing.assert_array_equal(bits(kernel), bits(want[::7]))


@pytest.mark.parametrize("name", list(SIGNALS))
def test_breakpoints_identical(name):
    sig = SIGNALS[name]
    for t_end in (0.3, 1.0, 2.5, 7.0):
        np.testing.assert_array_equal(sig.breakpoints(t_end), ref_breakpoints(sig, t_end))
