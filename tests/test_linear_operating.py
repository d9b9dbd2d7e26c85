"""Operating points and linearize(): names, steady balances, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import hydrodrive as hd
from hydrodrive.errors import ParameterError
from hydrodrive.linear import linearize, operating_point


@pytest.mark.parametrize("model", ["fundamental", "generalised"])
def test_steady_motion_is_steady_in_the_simulator(model):
    """Run the simulator at the operating point's voltage: it settles at its velocity and
    pressures."""
    d = hd.presets.moog76_102()
    op = operating_point(d, model=model, v=-0.04)
    res = hd.simulate(d, hd.commands.constant(op.u), 0.6, model=model, x0=0.2, rtol=1e-9)
    assert res.v[-1] == pytest.approx(op.v, rel=1e-6)
    assert res.p1[-1] == pytest.approx(op.p1, rel=1e-5)
    assert res.p2[-1] == pytest.approx(op.p2, rel=1e-5)


def test_names_and_second_order_valve():
    d = hd.presets.moog76_102().replace(**{"valve.order": 2})
    sys = linearize(d, v=0.02)
    assert sys.state_labels == ["xs", "vs", "x", "v", "p1", "p2"]
    assert sys.output_labels == ["x", "v", "p1", "p2", "pl", "q1", "q2"]
    wn = d.valve.wn
    # the spool rows are eq 2's: d(vs)/dt = wn^2 (K u - xs) - 2 zeta wn vs
    assert sys.A[1, 0] == pytest.approx(-wn * wn, rel=1e-9)
    assert sys.B[1, 0] == pytest.approx(wn * wn * d.valve.gain, rel=1e-9)
    gen = linearize(d, model="generalised", u=1.0)
    assert gen.state_labels == ["xs", "vs", "x", "v", "ple"]


def test_overlapped_valve_with_clearance_has_a_null():
    d = hd.presets.moog76_102().replace(**{"ports.underlap": -2e-6,
                                           "ports.radial_clearance": 2.5e-6})
    op = operating_point(d)
    assert op.v == 0.0 and abs(op.xs) < 2e-6
    assert np.all(np.isfinite(linearize(d).A))


@pytest.mark.parametrize("kw, field", [
    ({"xs": 3e-4}, "xs"), ({"u": 20.0}, "u"), ({"v": 0.5}, "v"), ({"x": 0.26}, "x"),
    ({"v": 0.01, "xs": 1e-5}, "v"), ({"model": "linear"}, "model"), ({"x": "mid"}, "x"),
    ({"x": 0.0}, "x"),
])
def test_bad_operating_points(kw, field):
    with pytest.raises(ParameterError) as e:
        linearize(hd.presets.moog76_102(), **kw)
    assert e.value.field == field
    assert str(e.value).startswith(field)


def test_force_signal_needs_an_explicit_force():
    d = hd.presets.moog76_102().replace(load={"force": hd.commands.sine(100.0, 1.0)})
    with pytest.raises(ParameterError) as e:
        operating_point(d)
    assert e.value.field == "force"
    assert operating_point(d, force=500.0).pl > 0


def test_spool_on_a_port_corner_is_refused():
    d = hd.presets.moog76_102()  # zero radial clearance: the area law has a corner at ±lap
    with pytest.raises(ParameterError) as e:
        linearize(d, xs=d.ports.underlap)
    assert e.value.field == "xs" and "corner" in str(e.value)
    sys = linearize(d.replace(**{"ports.radial_clearance": 2.5e-6}), xs=d.ports.underlap)
    assert np.all(np.isfinite(sys.A))


@pytest.mark.parametrize("force", [-5000.0, 9000.0])
def test_a_load_that_would_cavitate_a_chamber_is_refused(force):
    """−5000 N overruns the open valve (P1 would fall below p_cav); 9000 N exceeds the stall
    force Ps·A1 = 8000 N and drives the piston back (P2 would fall below p_cav)."""
    with pytest.raises(ParameterError) as e:
        operating_point(hd.presets.moog76_102(), xs=1e-4, force=force)
    assert e.value.field == "xs" and "cavitation" in str(e.value)
