"""System models: components (:mod:`~hydrodrive.models.components`) assembled into the
generalised and the fundamental model (:mod:`~hydrodrive.models.assemblies`), and
:func:`~hydrodrive.models.system.build`, which links a Drive and a command to one of them.
"""
