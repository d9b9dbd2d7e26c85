"""Kind codes and sizes of the packed command layout (see ``_kernels`` for the layout).

Kept apart from the numba kernels so that building and validating commands (scenario files,
``hydrodrive check``) does not import numba.
"""

KIND_CONSTANT = 0
KIND_STEP = 1
KIND_SQUARE = 2
KIND_SAWTOOTH = 3
KIND_TRIANGLE = 4
KIND_SINE = 5
KIND_RAMP = 6
KIND_TABLE = 7

MODE_OPEN_LOOP = 0
MODE_POSITION = 1
MODE_VELOCITY = 2

N_COLUMNS = 8
"""Columns of a ``terms`` row: kind, gain, p1 .. p6."""

CTRL_SIZE = 5
"""Length of the ``ctrl`` array: mode, kp, ki, u_min, u_max."""
