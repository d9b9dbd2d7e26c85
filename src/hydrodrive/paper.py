"""The source paper's cases and published numbers, in one neutral place.

"Analysis of Underlapped Symmetrically Ported Valve Controlled Asymmetric Cylinder Drive"
(the project's reference paper; docs/reproduce.md). ``hydrodrive reproduce`` (the report),
``hydrodrive bench`` (the benchmarks), the example scenarios and the tests take the paper's
simulation cases, its γ, its eq-48 coefficients and its Table 3 from here; neither the report
nor the benchmarks import each other.

What the paper gives and what is reconstructed
----------------------------------------------
The paper states, per test, only: a square wave "operating outside the underlap region most
of the time"; a sawtooth with "2.31 % of the valve spool travelling in the underlap"; a sine
that keeps the valve inside an underlap "assumed ... 20 %" of the spool travel; a 90 mm/s
test; Fig 10's spool crossing the underlap "in a small time interval with a constant speed"
at Ps = 70 bar. It gives no amplitude, frequency, duration, solver, tolerance, step size or
machine. Every such value below is a reconstruction, listed in ``Case.reconstructed``; the
published X-factor numbers (Tables 1, 2, eq 48) are in :mod:`hydrodrive.xfactor.paper`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hydrodrive import commands
from hydrodrive.params import Drive
from hydrodrive.presets import moog76_102
from hydrodrive.xfactor.paper import (  # noqa: F401  (re-exported: the paper's X numbers)
    EQ48_COEFFICIENTS,
    GAMMA,
    TABLE1,
    TABLE2,
    UNDERLAP,
)

#: paper §2: "2.31 % of the valve spool travelling in the underlap region" (sawtooth test).
SAWTOOTH_UNDERLAP_SHARE = 0.0231
#: paper §2: "assuming the underlap region of the Moog four-way is 20 %" (sine test).
SINE_UNDERLAP_FRACTION = 0.20
#: The 90 mm/s test of Figs 14-15 [m/s].
TARGET_VELOCITY = 0.090
#: Valve step [V] that gives TARGET_VELOCITY with the preset (``hydrodrive reproduce``
#: solves it again on every run, and its tests check this value to 0.1 mV).
VELOCITY_90_VOLTS = 4.8015

#: Table 3 [s]: (numerical X, analytical X) per case. MATLAB Simulink with fsolve for the
#: numerical X and the quartic + eq 48 for the analytical one, on an unknown machine, with
#: unknown run lengths, solver and tolerances: only the ratios are comparable, loosely.
PAPER_TABLE3: dict[str, tuple[float, float]] = {
    "square": (5.49, 1.07),
    "sawtooth": (8.26, 1.23),
    "underlap-sine": (1647.17, 8.50),
}
#: Table 3's ratio numerical / analytical per case [-].
PAPER_RATIO: dict[str, float] = {k: num / ana for k, (num, ana) in PAPER_TABLE3.items()}

#: What the paper does not give for any simulated case (reconstructed for all of them).
NOT_GIVEN = ("the solver, its tolerances and step size", "the machine",
             "the run length", "every rig value but γ, u, Ps and PT (preset: assumed)")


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
    reconstructed : tuple of str
        Which of the case's settings are reconstructions (the paper does not give them),
        beside :data:`NOT_GIVEN`.
    from_paper : tuple of str
        What the paper does give for this case.
    output_dt : float or None
        Output interval [s], None for the simulator's default.
    example : str or None
        The example scenario (``examples/<file>``) that runs this case.
    """

    name: str
    figure: str
    drive: Drive
    command: object
    t_end: float
    why: str
    reconstructed: tuple[str, ...] = ()
    from_paper: tuple[str, ...] = ()
    output_dt: float | None = field(default=None)
    example: str | None = None


def volts(drive: Drive, spool: float) -> float:
    """Valve voltage [V] that commands spool position ``spool`` [m] (eqs 3-4)."""
    return spool / drive.valve.gain


def square(drive: Drive | None = None) -> Case:
    """Fig 16 / Table 3: a square wave, valve mostly outside the underlap."""
    d = drive or moog76_102()
    return Case("square", "Fig 16, Table 3 (square wave)", d, commands.square(5.0, 1.0), 2.0,
                "±5 V at 1 Hz: ±50 % spool opening, the spool crosses the underlap only at "
                "the switches, as the paper describes",
                reconstructed=("amplitude ±5 V", "frequency 1 Hz", "duration 2 s"),
                from_paper=("a square wave", "the valve outside the underlap most of the time"),
                example="square.toml")


def sawtooth(drive: Drive | None = None) -> Case:
    """Fig 17 / Table 3: a sawtooth with 2.31 % of the spool travel inside the underlap."""
    d = drive or moog76_102()
    u = d.ports.underlap
    amp = u / SAWTOOTH_UNDERLAP_SHARE  # spool amplitude [m]: 2u / (2·amp) = 2.31 %
    return Case("sawtooth", "Fig 17, Table 3 (sawtooth)", d,
                commands.sawtooth(volts(d, amp), 1.0), 2.0,
                f"spool sawtooth of ±{amp * 1e6:.1f} µm at 1 Hz, so that the underlap "
                f"(±{u * 1e6:.1f} µm) is 2.31 % of its travel",
                reconstructed=("frequency 1 Hz", "duration 2 s"),
                from_paper=("a sawtooth", "2.31 % of the spool travel in the underlap "
                            "(sets the amplitude)"),
                example="sawtooth.toml")


def underlap_sine(drive: Drive | None = None) -> Case:
    """Fig 18 / Table 3: a sine that stays inside a 20 % underlap."""
    d = drive or moog76_102()
    u = SINE_UNDERLAP_FRACTION * d.valve.stroke
    d = d.replace(**{"ports.underlap": u})
    amp = 0.8 * u
    return Case("underlap-sine", "Fig 18, Table 3 (sine inside a 20 % underlap)", d,
                commands.sine(volts(d, amp), 1.0), 2.0,
                f"underlap set to 20 % of the spool stroke ({u * 1e6:.1f} µm); spool sine of "
                f"±{amp * 1e6:.1f} µm (80 % of it) at 1 Hz, never leaving the underlap",
                reconstructed=("amplitude 80 % of the underlap", "frequency 1 Hz",
                               "duration 2 s", "'20 %' read as 20 % of the spool stroke"),
                from_paper=("a sine", "an underlap of 20 %", "the valve only in the underlap"),
                example="underlap_sine.toml")


def velocity_90(drive: Drive | None = None, volts: float = VELOCITY_90_VOLTS) -> Case:
    """Figs 14-15: the 90 mm/s extending test (a valve step, then back to null)."""
    d = drive or moog76_102()
    return Case("velocity-90", "Figs 14-15 (90 mm/s velocity and load pressure)", d,
                commands.step(volts, 0.05) - commands.step(volts, 1.05), 3.5,
                f"a {volts} V step at 0.05 s for 1 s: the opening that gives 90 mm/s "
                "extending with the preset's friction, then back to null for 2.45 s, "
                "long enough for the creep at null to settle",
                reconstructed=("a step command (shape, start and length)",
                               "the load: the preset's mass and friction", "duration 3.5 s"),
                from_paper=("90 mm/s extending",),
                example="velocity_90mms.toml")


def null_crossing(drive: Drive | None = None, duration: float = 0.02,
                  hold: float = 0.05) -> Case:
    """Fig 10: the spool crosses the underlap at constant speed, Ps = 70 bar.

    The command is held at -3u for ``hold`` = 10 valve time constants first, so that the
    spool (which starts at null) and the pressures have settled at -3u before the ramp.
    """
    d = drive or moog76_102()
    u = d.ports.underlap
    v = volts(d, 3.0 * u)
    t_end = hold + duration + 0.01
    cmd = commands.table([0.0, hold, hold + duration, t_end], [-v, -v, v, v])
    return Case("null-crossing", "Fig 10 (chamber pressures across the underlap, 70 bar)", d,
                cmd, t_end,
                f"valve command held at −3u for {hold * 1e3:.0f} ms (the spool settles "
                f"there from its start at null), then ramped to +3u (u = {u * 1e6:.1f} µm) "
                f"in {duration * 1e3:.0f} ms, so the spool crosses the underlap at nearly "
                "constant speed",
                reconstructed=("the ramp ±3u in 20 ms", "the 50 ms hold before it"),
                from_paper=("Ps = 70 bar", "the spool crossing the underlap at constant "
                            "speed in a small time interval"))


TABLE3_CASES = (square, sawtooth, underlap_sine)
"""The three timed cases of the paper's Table 3, in its order."""

ALL_CASES = (square, sawtooth, underlap_sine, velocity_90, null_crossing)
"""Every simulated case of the report."""
