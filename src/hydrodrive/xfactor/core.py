"""The public, vectorised X factor: validation on top of the compiled kernels."""

from __future__ import annotations

from typing import Any

import numpy as np

from hydrodrive.errors import ParameterError
from hydrodrive.xfactor.kernels import METHOD_CODES, UFUNCS, exact_fill, x_exact

METHODS = tuple(METHOD_CODES)


def _first_bad(arr: np.ndarray, ok: np.ndarray) -> float:
    return float(arr[~ok].flat[0])


def check_opening(name: str, value: Any) -> np.ndarray:
    """Return ``value`` as a float64 array; raise ParameterError unless finite and >= 0."""
    arr = np.asarray(value, dtype=np.float64)
    ok = np.isfinite(arr) & (arr >= 0.0)
    if not ok.all():
        raise ParameterError(name, _first_bad(arr, ok), "must be finite and >= 0", "m^2")
    return arr


def check_gamma(value: Any, name: str = "gamma") -> np.ndarray:
    """Return ``value`` as a float64 array; raise ParameterError unless finite and > 0."""
    arr = np.asarray(value, dtype=np.float64)
    ok = np.isfinite(arr) & (arr > 0.0)
    if not ok.all():
        raise ParameterError(name, _first_bad(arr, ok), "must be finite and > 0 (A1/A2)")
    return arr


def x_factor(av1: Any, av2: Any, gamma: Any, method: str = "exact") -> Any:
    """The X factor of the generalised model (paper eqs 21-26), by the chosen method.

    X is the root of the implicit eq 25 that lies between 1 and γ²; it fixes the chamber
    pressures at zero load (eqs 21, 22: P1 = X·Ps/(1+γ³), P2 = X·γ·Ps/(1+γ³)).

    Parameters
    ----------
    av1 : float or array_like
        Opening of the ports P→A and B→T [m^2], >= 0. Only av1/av2 matters, so any common
        unit (or the normalised 1 + xs/u) will do.
    av2 : float or array_like
        Opening of the ports A→T and P→B [m^2], >= 0.
    gamma : float or array_like
        Area ratio A1/A2 [-], > 0 (γ < 1 is supported: X then lies in [γ², 1]).
    method : {"exact", "quartic", "quartic-exact", "numerical"}
        ``"exact"``: closed form (SPEC §4.3), the default; ``"quartic"``: the paper's
        Ferrari roots of eq 42 chosen by the eq 48 fit (keeps the paper's mis-selection
        band); ``"quartic-exact"``: Ferrari roots chosen at the exact switch r = 1/√γ;
        ``"numerical"``: compiled Brent solve of eq 25 (rtol 4·eps on the bracket).

    Returns
    -------
    float or numpy.ndarray
        X [-], broadcast over the inputs; a plain float when every input is a scalar.

    Raises
    ------
    ParameterError
        If av1 or av2 is negative, infinite or NaN, gamma is <= 0, infinite or NaN, or the
        method is unknown.

    Notes
    -----
    Ends: av2 = 0 gives X = 1 (extending, eq 17), av1 = 0 gives X = γ² (retracting, eq 19).
    av1 = av2 = 0 (an overlapped valve in its dead band without leakage) returns the value
    at av1/av2 = 1, the limit of equal leakage through both land pairs. γ = 1 gives 1.
    Validity of "exact": proven in tests against a 40-digit solve of eq 25 to <= 4e-15
    relative for γ in [0.05, 50] and every av1/av2 in [0, ∞].

    Examples
    --------
    The paper's rig (γ = 11.43/5.8) at null, xs = 0, u = 4.5 µm (Table 1: 2.637188916):

    >>> from hydrodrive.xfactor import x_factor
    >>> round(x_factor(4.5e-6, 4.5e-6, 11.43 / 5.8), 9)
    2.637188915
    """
    try:
        ufunc = UFUNCS[method]
    except (KeyError, TypeError):
        raise ParameterError("method", method, "must be one of " + ", ".join(METHODS)) from None
    if method == "exact":
        fast = _exact_fast(av1, av2, gamma)
        if fast is not None:
            return fast
    a1 = check_opening("av1", av1)
    a2 = check_opening("av2", av2)
    g = check_gamma(gamma)
    out = ufunc(a1, a2, g)
    if a1.ndim == 0 and a2.ndim == 0 and g.ndim == 0:
        return float(out)
    return out


def _exact_fast(av1: Any, av2: Any, gamma: Any) -> Any:
    """The "exact" method for a scalar gamma: the compiled fill loop (SIMD), with the checks
    of the openings fused into it; None for an array gamma (the ufunc path handles it).

    Errors are reported as the general path reports them: av1, then av2, then gamma.
    """
    g = np.asarray(gamma, dtype=np.float64)
    if g.ndim != 0:
        return None
    a1 = np.asarray(av1, dtype=np.float64)
    a2 = np.asarray(av2, dtype=np.float64)
    gf = float(g)
    if a1.ndim == 0 and a2.ndim == 0:
        check_opening("av1", a1)
        check_opening("av2", a2)
        check_gamma(g)
        return float(x_exact(float(a1), float(a2), gf))
    shape = np.broadcast_shapes(a1.shape, a2.shape)
    b1 = np.ascontiguousarray(np.broadcast_to(a1, shape)).reshape(-1)
    b2 = np.ascontiguousarray(np.broadcast_to(a2, shape)).reshape(-1)
    out = np.empty(b1.shape[0])
    if not exact_fill(b1, b2, gf, out):
        check_opening("av1", a1)
        check_opening("av2", a2)
    check_gamma(g)
    return out.reshape(shape)
