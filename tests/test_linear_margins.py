"""loop_margins against python-control's own margin of the same loop, and the simulator:
0.8x the critical gain settles, 1.2x oscillates."""

from __future__ import annotations

import numpy as np
import pytest

import hydrodrive as hd
from hydrodrive.errors import ParameterError
from hydrodrive.linear.margins import loop_margins

X0 = 0.125
STEP = 1e-4  # [m] 0.1 mm position step


def _drive():
    # Coulomb friction off: its tanh sign makes a 1.5e5 N·s/m damper at v = 0 in the linear
    # model (see linearize), which a 100 Hz limit cycle of a few mm/s does not see
    return hd.presets.moog76_102().replace(**{"load.coulomb": 0.0})


def _envelope(kp, model):
    ref = hd.commands.constant(X0) + hd.commands.step(STEP, 0.2)
    res = hd.simulate(_drive(), hd.commands.position_control(ref, kp=kp), 1.0, model=model,
                      x0=X0, output_dt=2e-4, rtol=1e-8)
    e = res.x - (X0 + STEP)

    def ptp(a, b):
        sel = (res.t >= a) & (res.t < b)
        return float(np.ptp(e[sel]))

    return ptp(0.25, 0.35), ptp(0.9, 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["fundamental", "generalised"])
def test_critical_gain_checked_by_simulation(model):
    m = loop_margins(_drive(), hd.commands.position_control(X0, kp=100.0), model=model)
    # a P loop: the largest stable kp is kp times the gain margin
    assert m.kp_max == pytest.approx(100.0 * m.gain_margin, rel=1e-6)
    early, late = _envelope(0.8 * m.kp_max, model)
    assert late < 0.05 * early, (early, late)  # settles
    early, late = _envelope(1.2 * m.kp_max, model)
    assert late > early, (early, late)  # grows (until the valve saturates)


def test_margins_match_python_control_and_pi_lowers_phase_margin():
    import control

    d = _drive()
    m = loop_margins(d, hd.commands.position_control(X0, kp=100.0))
    sys = hd.linearize(d, x=X0)
    gm, pm, *_ = control.stability_margins(100.0 * sys["x", "u"])
    assert m.gain_margin == pytest.approx(gm, rel=1e-6)
    assert m.phase_margin == pytest.approx(pm, rel=1e-6)
    assert m.stable and m.bandwidth > 0
    pi = loop_margins(d, hd.commands.position_control(X0, kp=100.0, ki=500.0))
    assert pi.phase_margin < m.phase_margin - 30


def test_velocity_loop_and_bad_controller():
    d = _drive()
    m = loop_margins(d, hd.commands.velocity_control(0.05, kp=5.0))
    assert m.mode == "velocity" and m.operating_point.v == 0.05
    assert m.stable and m.kp_max > 5.0
    with pytest.raises(ParameterError) as e:
        loop_margins(d, 3.0)
    assert e.value.field == "controller"
