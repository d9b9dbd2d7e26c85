"""Compile the integrator's loop for one RHS: ``bind(rhs)`` -> the compiled ``advance``.

The functions that call the RHS (:func:`hydrodrive.integrate.loop.advance`, its per-segment
loop, the Rosenbrock step, the starting-step estimate) call it by the global name ``RHS``.
:func:`bind` copies them with ``RHS`` set to the given jitted function and compiles the
copies, so the RHS is a direct call, exactly as if the loop had been written for it.

Why not a jitted function argument: numba types a dispatcher argument by its identity, so
its on-disk cache never serves the next process (the whole compile on every start), and a
first-class function pointer (``numba.types.FunctionType``) is cached but blocks inlining,
which costs about a quarter of the integration time (docs/architecture.md, "The integrator
and its RHS").

Each copy is cached under a name made of the RHS's module and name and a digest of its code
and of its module's source, so editing the RHS's module compiles a fresh copy; numba itself
checks only the time stamps of the loop's own files (the RHS's helpers in other modules are
not seen: after editing them, ``find src -name '*.nb[ic]' -delete``; docs/models.md).
"""

from __future__ import annotations

import hashlib
import inspect
import types as pytypes

from numba import njit

from hydrodrive.integrate import control, loop, rosenbrock

_BOUND: dict = {}


def _digest(py) -> str:
    """Digest of the RHS's own code and of its module's source (if it has a file)."""
    code = py.__code__
    parts = [code.co_code, repr(code.co_consts).encode(), repr(code.co_names).encode()]
    # a closure's frozen values (an assembly's state and parameter offsets) are part of the
    # RHS: two assemblies made by one maker share the code, not the compiled loop
    parts += [repr(cell.cell_contents).encode() for cell in (py.__closure__ or ())]
    try:
        parts.append(inspect.getsource(inspect.getmodule(py)).encode())
    except (OSError, TypeError):
        pass
    return hashlib.sha1(b"\0".join(parts)).hexdigest()[:12]


def _copy(func, namespace: dict, name: str):
    g = dict(func.__globals__)
    g.update(namespace)
    f = pytypes.FunctionType(func.__code__, g, func.__name__, func.__defaults__)
    f.__qualname__ = f"{func.__name__}__{name}"
    f.__module__ = func.__module__
    f.__doc__ = func.__doc__
    return f


def copy_name(rhs, prefix: str = "") -> str:
    """The cache name of a compiled copy for the jitted ``rhs``: ``prefix``, the RHS's module
    and name and :func:`_digest` of its code, as an identifier; a TypeError for a plain
    Python function. Also used by the benchmark loops that bind an RHS the same way."""
    py = getattr(rhs, "py_func", None)
    if py is None:
        raise TypeError(f"rhs must be a numba-jitted function, got {type(rhs).__name__}")
    name = f"{prefix}{py.__module__}_{py.__qualname__}_{_digest(py)}".replace(".", "_")
    return "".join(c if c.isalnum() or c == "_" else "_" for c in name)


def bind(rhs):
    """The compiled :func:`~hydrodrive.integrate.loop.advance` for ``rhs``.

    Parameters
    ----------
    rhs : numba-jitted function
        ``rhs(t, t_ref, y, args, dydt) -> None``: a module-level function, or a closure over
        plain values (an assembly's offsets), so that the compiled copy can be cached; the
        values enter the copy's cache name.

    Returns
    -------
    numba dispatcher
        ``advance(args, y, f0, seg, grid, ts, trefs, ys, store_steps, method, rtol, atol, wts,
        max_steps, t_pause, budget, st_arr, cnt_arr)``, compiled lazily per argument types.
    """
    kern = _BOUND.get(rhs)
    if kern is not None:
        return kern
    name = copy_name(rhs)
    ns = {"RHS": rhs}
    flags = dict(cache=True, error_model="numpy")
    # Each compiled copy links the RHS in and numba optimises the whole linked module again
    # (~1 s of LLVM per copy on a first run). The starting-step estimate runs once per
    # segment: inlined into advance (numba IR), it is not a copy of its own; no effect on the
    # step loop (docs/benchmarks.md, "Start-up"). The Rosenbrock step and the segment loop
    # stay separate: inlining them too saved another 1-4 s of a first run but made the
    # integration 1-5 % slower.
    ns["initial_step"] = njit(**flags, inline="always")(
        _copy(control.initial_step, ns, name))
    ns["rosenbrock_step"] = njit(**flags)(_copy(rosenbrock.step, ns, name))
    ns["_segment"] = njit(**flags)(_copy(loop._segment, ns, name))
    kern = njit(**flags)(_copy(loop.advance, ns, name))
    _BOUND[rhs] = kern
    return kern
