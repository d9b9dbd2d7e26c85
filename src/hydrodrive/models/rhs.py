"""Adapter from the integrator's present call signature to the assemblies' RHS.

The compiled integrator (:mod:`hydrodrive.integrate`) calls
``rhs(t, t_ref, y, P, IP, terms, table, fterms, ftable, ctrl, dy)``; the models are
assemblies (:mod:`hydrodrive.models.assemblies`) with the contract
``rhs(t, t_ref, y, args, dydt)``. This adapter packs ``args`` and calls the assembly whose
code :func:`hydrodrive.models.system.build` appended to ``IP``. It goes away when the
integrator takes the RHS as an argument.
"""

from __future__ import annotations

from numba import njit

from hydrodrive.models.assemblies import ASSEMBLIES, _fundamental, _generalised

_A = list(ASSEMBLIES.values())
assert [(a.model, a.stages) for a in _A] == [
    ("generalised", ("lag",)), ("generalised", ("second-order",)),
    ("generalised", ("lag", "second-order")), ("fundamental", ("lag",)),
    ("fundamental", ("second-order",)), ("fundamental", ("lag", "second-order"))]
# The one-stage lag assemblies (every paper case) inline here with their offsets as frozen
# globals, as they would into an integrator that takes the RHS as an argument; the others
# are called (inlining all six made one function too large for LLVM to inline the physics
# kernels into, 15-20 % slower on the fundamental model).
_I0, _I3 = _A[0].ix, _A[3].ix
_R1, _R2, _R4, _R5 = _A[1].rhs, _A[2].rhs, _A[4].rhs, _A[5].rhs


@njit(cache=True, error_model="numpy", _nrt=False)
def rhs(t, t_ref, y, P, IP, terms, table, fterms, ftable, ctrl, dy):
    """dy/dt of the assembly numbered ``IP[-1]`` at time t [s] (its ``rhs`` contract)."""
    args = (P, IP, terms, table, fterms, ftable, ctrl)
    k = IP[IP.shape[0] - 1]
    if k == 0:
        _generalised(t, t_ref, y, args, dy, dy, False, _I0)
    elif k == 3:
        _fundamental(t, t_ref, y, args, dy, dy, False, _I3)
    elif k == 1:
        _R1(t, t_ref, y, args, dy)
    elif k == 2:
        _R2(t, t_ref, y, args, dy)
    elif k == 4:
        _R4(t, t_ref, y, args, dy)
    else:
        _R5(t, t_ref, y, args, dy)


@njit(cache=True, error_model="numpy", _nrt=False)
def rhs_packed(t, t_ref, y, args, dy):
    """:func:`rhs` in the integrator's contract ``rhs(t, t_ref, y, args, dydt)``
    (:mod:`hydrodrive.integrate`), ``args`` = ``System.args``."""
    rhs(t, t_ref, y, args[0], args[1], args[2], args[3], args[4], args[5], args[6], dy)
