"""The paper's simulation cases (SPEC §5), defined once for the report, the benchmarks and
the example scenarios.

The paper gives the rig only partly (γ, u, Ps, a first-order valve, a 90 mm/s test); the
signal amplitudes and frequencies below are chosen to match what its text says of each
test, and each choice is stated in ``Case.why``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hydrodrive import commands
from hydrodrive.params import Drive
from hydrodrive.presets import moog76_102

SAWTOOTH_UNDERLAP_SHARE = 0.0231  # paper §2: "2.31 % of the valve spool travelling in the underlap"
SINE_UNDERLAP_FRACTION = 0.20  # paper §2: "assuming the underlap region ... is 20 %"


@dataclass(frozen=True)
class Case:
    """One simulation case of the paper.

    Attributes
    ----------
    name : str
        Short key ("square", "sawtooth", "underlap-sine", "velocity-90", "null-crossing").
    figure : str
        The paper's figure (and table) it reproduces.
    drive : Drive
    command : Signal
        Valve input voltage [V].
    t_end : float
        Duration [s].
    why : str
        How the signal was chosen from the paper's text.
    """

    name: str
    figure: str
    drive: Drive
    command: object
    t_end: float
    why: str
    output_dt: float | None = field(default=None)


def _volts(drive: Drive, spool: float) -> float:
    """Valve voltage [V] that commands spool position ``spool`` [m] (eqs 3-4)."""
    return spool / drive.valve.gain


def square(drive: Drive | None = None) -> Case:
    """Fig 16 / Table 3: a square wave, valve mostly outside the underlap."""
    d = drive or moog76_102()
    return Case("square", "Fig 16, Table 3 (square wave)", d, commands.square(5.0, 1.0), 2.0,
                "±5 V at 1 Hz: ±50 % spool opening (≈ ±93 mm/s extending), the spool crosses "
                "the underlap only at the switches, as the paper describes")


def sawtooth(drive: Drive | None = None) -> Case:
    """Fig 17 / Table 3: a sawtooth with 2.31 % of the spool travel inside the underlap."""
    d = drive or moog76_102()
    u = d.ports.underlap
    amp = u / SAWTOOTH_UNDERLAP_SHARE  # spool amplitude [m]: 2u / (2·amp) = 2.31 %
    return Case("sawtooth", "Fig 17, Table 3 (sawtooth)", d,
                commands.sawtooth(_volts(d, amp), 1.0), 2.0,
                f"spool sawtooth of ±{amp * 1e6:.1f} µm at 1 Hz, so that the underlap "
                f"(±{u * 1e6:.1f} µm) is 2.31 % of its travel")


def underlap_sine(drive: Drive | None = None) -> Case:
    """Fig 18 / Table 3: a sine that stays inside a 20 % underlap."""
    d = drive or moog76_102()
    u = SINE_UNDERLAP_FRACTION * d.valve.stroke
    d = d.replace(**{"ports.underlap": u})
    amp = 0.8 * u
    return Case("underlap-sine", "Fig 18, Table 3 (sine inside a 20 % underlap)", d,
                commands.sine(_volts(d, amp), 1.0), 2.0,
                f"underlap set to 20 % of the spool stroke ({u * 1e6:.1f} µm); spool sine of "
                f"±{amp * 1e6:.1f} µm (80 % of it) at 1 Hz, never leaving the underlap")


def velocity_90(drive: Drive | None = None, volts: float = 4.83) -> Case:
    """Figs 14-15: the 90 mm/s extending test (a step of the valve command)."""
    d = drive or moog76_102()
    return Case("velocity-90", "Figs 14-15 (90 mm/s velocity and load pressure)", d,
                commands.step(volts, 0.05) - commands.step(volts, 1.05), 1.5,
                f"a {volts} V step at 0.05 s for 1 s: the opening that gives 90 mm/s "
                "extending with the preset's friction, then back to null")


def null_crossing(drive: Drive | None = None, duration: float = 0.02) -> Case:
    """Fig 10: the spool crosses the underlap at constant speed, Ps = 70 bar."""
    d = drive or moog76_102()
    u = d.ports.underlap
    v = _volts(d, 3.0 * u)
    cmd = commands.table([0.0, 0.005, 0.005 + duration, 0.01 + duration + 0.005],
                         [-v, -v, v, v])
    return Case("null-crossing", "Fig 10 (chamber pressures across the underlap, 70 bar)", d,
                cmd, 0.01 + duration + 0.005,
                f"valve command ramped from −3u to +3u (u = {u * 1e6:.1f} µm) in "
                f"{duration * 1e3:.0f} ms, so the spool crosses the underlap at constant speed")


TABLE3_CASES = (square, sawtooth, underlap_sine)
"""The three timed cases of the paper's Table 3, in its order."""

PAPER_TABLE3 = {
    # paper Table 3 [s]: (numerical X, analytical X), MATLAB Simulink, machine unknown
    "square": (5.49, 1.07),
    "sawtooth": (8.26, 1.23),
    "underlap-sine": (1647.17, 8.50),
}
