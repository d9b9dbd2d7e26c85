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

# the offsets of each assembly as frozen globals: the model bodies inline into one function
# here, as they would into an integrator that takes the RHS as an argument
_I0, _I1, _I2, _I3, _I4, _I5 = (a.ix for a in ASSEMBLIES.values())
assert [a.model for a in ASSEMBLIES.values()] == ["generalised"] * 3 + ["fundamental"] * 3


@njit(cache=True, error_model="numpy", _nrt=False)
def rhs(t, t_ref, y, P, IP, terms, table, fterms, ftable, ctrl, dy):
    """dy/dt of the assembly numbered ``IP[-1]`` at time t [s] (its ``rhs`` contract)."""
    args = (P, IP, terms, table, fterms, ftable, ctrl)
    k = IP[IP.shape[0] - 1]
    if k == 0:
        _generalised(t, t_ref, y, args, dy, dy, False, _I0)
    elif k == 1:
        _generalised(t, t_ref, y, args, dy, dy, False, _I1)
    elif k == 2:
        _generalised(t, t_ref, y, args, dy, dy, False, _I2)
    elif k == 3:
        _fundamental(t, t_ref, y, args, dy, dy, False, _I3)
    elif k == 4:
        _fundamental(t, t_ref, y, args, dy, dy, False, _I4)
    else:
        _fundamental(t, t_ref, y, args, dy, dy, False, _I5)
