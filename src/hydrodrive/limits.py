"""Numerical limits shared by :func:`hydrodrive.simulate` and the scenario layer.

One home for the bounds a run's settings must respect, so that ``hydrodrive check`` refuses
exactly what ``simulate()`` would refuse. The values are provisional bounds from float64
(relative tolerances below about 1e-13 cannot be met with 53-bit arithmetic: the local error
estimate itself is rounding); where a bound is measured, the measurement is described in
docs/models.md ("Numerical limits").
"""

from __future__ import annotations

#: smallest relative tolerance [-]: ~450 ulp of 1.0; tighter tolerances are below the
#: rounding error of one DOPRI5 step and make the step size collapse
RTOL_MIN = 1e-13
#: largest relative tolerance [-] accepted
RTOL_MAX = 0.1
#: largest absolute tolerance, as a fraction of each state's scale [-]
ATOL_MAX = 0.1
#: largest number of output samples one run may allocate (each sample holds ~14 float64)
MAX_OUTPUT_SAMPLES = 50_000_000
