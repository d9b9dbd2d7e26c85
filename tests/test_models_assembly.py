"""The models as assemblies of declared components: derived layout, no unused slots, and a
component added by declaration (the two-stage valve)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

import hydrodrive as hd
from hydrodrive.errors import ParameterError
from hydrodrive.models.assemblies import ASSEMBLIES, assembly
from hydrodrive.models.component import Component, derive
from hydrodrive.models.system import build

BASE = hd.presets.moog76_102()


def test_layouts_have_no_unused_state():
    gen = assembly("generalised", ("lag",)).layout
    fun = assembly("fundamental", ("lag",)).layout
    assert gen.state_names == ("lag.xs", "load.x", "load.v", "generalised.ple",
                               "controller.ie")
    assert fun.state_names == ("lag.xs", "load.x", "load.v", "chambers.p1", "chambers.p2",
                               "controller.ie")
    two = assembly("generalised", ("lag", "second-order")).layout
    assert two.state_names[:3] == ("lag.xs", "second-order.xs", "second-order.vs")


def test_packed_parameters_are_the_declared_drive_attributes():
    for asm in ASSEMBLIES.values():
        lay = asm.layout
        P = lay.pack(BASE)
        assert P.size == lay.n_params == sum(c.n_params for c in lay.components)
        for c in lay.components:
            for path in c.params:
                comp, _, name = path.partition(".")
                obj = BASE if comp == "drive" else getattr(BASE, comp)
                want = np.atleast_1d(getattr(obj, name))
                k = lay.p0[c.name] + c.param(path)
                assert np.array_equal(P[k:k + want.size], want), path


def test_derive_refuses_a_duplicate_output_and_changes_fingerprint():
    a = Component("a", outputs=("x",))
    with pytest.raises(ValueError, match="declared twice"):
        derive((a, Component("b", outputs=("x",))))
    assert derive((a,)).fingerprint != derive((Component("a", outputs=("y",)),)).fingerprint


def test_open_loop_controller_integral_is_out_of_error_control():
    s = build(BASE, hd.commands.step(1.0))
    assert s.weights[s.state_index("controller", "ie")] == 0.0
    s = build(BASE, hd.commands.position_control(0.1, kp=100.0))
    assert s.weights[s.state_index("controller", "ie")] == 1.0


@pytest.mark.parametrize("model", ["generalised", "fundamental"])
def test_two_stage_valve_spool_is_the_cascade_of_lag_and_second_order(model):
    # valve.stages = ("lag", "second-order"): xs/xc = 1/((tau s + 1)(s^2/wn^2 + 2 zeta s/wn + 1))
    # for a 2 V step (xc = 50.8 um, inside the stroke: no clipping); the spool does not
    # depend on the hydraulics, so the response is exact up to the integration tolerance.
    v = BASE.valve.replace(stages=("lag", "second-order"), wn=2 * np.pi * 80, zeta=0.5)
    drive = BASE.replace(valve=v)
    res = hd.simulate(drive, hd.commands.step(2.0), 0.05, model=model, rtol=1e-9,
                      output_dt=1e-4)
    wn, z, tau = v.wn, v.zeta, v.tau
    sys_ = signal.lti([v.gain * 2.0], np.polymul([tau, 1.0], [1 / wn**2, 2 * z / wn, 1.0]))
    _, xs_ref = signal.step(sys_, T=res.t)
    assert np.max(np.abs(res.xs - xs_ref)) < 1e-6 * v.gain * 2.0
    # and it is not the lag alone: the second-order stage delays the spool measurably
    _, xs_lag = signal.step(signal.lti([v.gain * 2.0], [tau, 1.0]), T=res.t)
    assert np.max(np.abs(res.xs - xs_lag)) > 100 * 1e-6 * v.gain * 2.0


def test_stages_are_validated():
    with pytest.raises(ParameterError, match="valve.stages"):
        BASE.valve.replace(stages=("second-order", "lag"))
    with pytest.raises(ParameterError, match="valve.order"):
        BASE.valve.replace(order=2, stages=("lag",))
    assert BASE.valve.replace(order=2).chain == ("second-order",)
