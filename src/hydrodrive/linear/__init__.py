"""Linear analysis for control design (docs/linear.md).

The drive linearised about a steady motion of the same compiled model the simulator runs:
operating points, state-space models, valve coefficients, hydraulic natural frequency,
frequency responses measured on the nonlinear simulator, loop margins of the P/PI
controllers of :mod:`hydrodrive.commands`.
"""

from __future__ import annotations

from hydrodrive.linear.coefficients import (
    NaturalFrequency,
    ValveCoefficients,
    natural_frequency,
    valve_coefficients,
)
from hydrodrive.linear.freqresp import FrequencyResponse, frequency_response
from hydrodrive.linear.margins import LoopMargins, loop_margins
from hydrodrive.linear.operating import OperatingPoint, operating_point
from hydrodrive.linear.report import report_section
from hydrodrive.linear.statespace import linearize

__all__ = [
    "FrequencyResponse",
    "LoopMargins",
    "NaturalFrequency",
    "OperatingPoint",
    "ValveCoefficients",
    "frequency_response",
    "linearize",
    "loop_margins",
    "natural_frequency",
    "operating_point",
    "report_section",
    "valve_coefficients",
]
