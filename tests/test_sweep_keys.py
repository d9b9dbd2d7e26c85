"""Sweep keys: an SI value reaches the scenario layer as the same number, with its unit."""

from __future__ import annotations

from pathlib import Path

from hydrodrive.sweep.keys import Base, CaseBuilder, key_info, override_text

POS = Path(__file__).resolve().parents[1] / "examples" / "position_control.toml"


def test_dimensional_values_carry_their_si_unit():
    assert override_text("supply.ps", 7e6, "Pa") == 'supply.ps="7000000.0 Pa"'
    assert override_text("simulation.rtol", 1e-6, "-") == "simulation.rtol=1e-06"
    assert override_text("simulation.model", "fundamental", "") == 'simulation.model="fundamental"'


def test_a_swept_pressure_and_gain_are_applied_bit_for_bit():
    base = Base(POS.read_text(), str(POS))
    sc = base.load()
    keys = [key_info("supply.ps", sc), key_info("command.kp", sc)]
    case = {"supply.ps": 123.456789e5, "command.kp": 0.1 + 0.2}
    scenario = CaseBuilder(base, keys).scenario(case)  # the scenario layer's own path
    assert scenario.drive.supply.ps == case["supply.ps"]
    drive, command, _, _ = CaseBuilder(base, keys).build(case)
    assert drive.supply.ps == case["supply.ps"]
    assert scenario.command.kp == command.kp == case["command.kp"]  # 0.30000000000000004
