"""System models: the components linked once into packed arrays and one compiled RHS.

:func:`hydrodrive.models.system.build` turns a :class:`hydrodrive.params.Drive` and a
command into a :class:`~hydrodrive.models.system.System`; :mod:`hydrodrive.models.rhs`
holds the compiled right-hand side of both models (generalised, SPEC §3; fundamental,
SPEC §2).
"""
