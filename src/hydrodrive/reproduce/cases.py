"""The paper's simulation cases: kept here only so that ``hydrodrive.reproduce.cases`` keeps
working; they are defined once, in :mod:`hydrodrive.paper`."""

from __future__ import annotations

from hydrodrive.paper import (  # noqa: F401
    ALL_CASES,
    PAPER_TABLE3,
    SAWTOOTH_UNDERLAP_SHARE,
    SINE_UNDERLAP_FRACTION,
    TABLE3_CASES,
    Case,
    null_crossing,
    sawtooth,
    square,
    underlap_sine,
    velocity_90,
)
