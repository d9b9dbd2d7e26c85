"""The components an assembly links, one module each: declaration and compiled kernel.

Each module declares a :class:`hydrodrive.models.component.Component` (parameters, states,
outputs) and its kernel; :mod:`hydrodrive.models.assemblies` links them into the two models.
"""
