"""Numerical limits shared by :func:`hydrodrive.simulate` and the scenario layer.

One home for the bounds a run's settings must respect, so that ``hydrodrive check`` refuses
exactly what ``simulate()`` would refuse. The measurements behind the tolerance caps are in
docs/models.md ("Numerical limits").
"""

from __future__ import annotations

#: smallest relative tolerance [-]: ~450 ulp of 1.0. Tighter tolerances are below the
#: rounding error of one DOPRI5 step (the error estimate itself is rounding), so the step
#: size collapses instead of the error meeting them.
RTOL_MIN = 1e-13
#: largest relative tolerance [-]. Measured (docs/models.md, 10 V 10 Hz sine and square,
#: both models, atol = rtol): at 3e-3 every run stays within 0.6 % of the travel and 10 % of
#: Ps of a tight reference; at 1e-2 the generalised sine is 1.2 mm and 15 bar off, and from
#: 3e-2 on the answer is wrong (final x 150-240 mm off, pressures below vacuum). The cap
#: keeps a factor 3 below the last usable value, for drives more sensitive than the rig.
RTOL_MAX = 1e-3
#: smallest absolute tolerance, as a fraction of each state's scale [-]: ~5 ulp of the
#: scale; below it the absolute part of the error test is below the states' rounding
ATOL_MIN = 1e-15
#: largest absolute tolerance, as a fraction of each state's scale [-]. Measured as for
#: RTOL_MAX (rtol 1e-6): usable up to 3e-3 (0.5 % of the travel, 5 % of Ps at worst); at
#: 1e-2 the generalised sine is 1.3 mm and 12 bar off, and from 3e-2 on the generalised
#: model's position is 160-180 mm off; capped at 1e-3, as rtol.
ATOL_MAX = 1e-3
#: largest number of output samples one run may allocate: each sample holds ~34 float64
#: along the way (states, times, outputs, Result columns), ~270 B, so 1e7 samples ~2.7 GB
MAX_OUTPUT_SAMPLES = 10_000_000
#: bytes per output sample held by simulate() (for the message refusing a too large output)
BYTES_PER_SAMPLE = 272
