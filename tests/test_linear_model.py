"""The adapter hydrodrive.linear._model against the assembly it wraps (models.system)."""

from __future__ import annotations

import numpy as np
import pytest

import hydrodrive as hd
from hydrodrive.linear._model import OUTPUTS, Plant
from hydrodrive.models.system import build

_COMPONENT = {"xp": ("lag", "xs"), "vs": ("second-order", "vs"), "x": ("load", "x"),
              "v": ("load", "v"), "p1": ("chambers", "p1"), "p2": ("chambers", "p2"),
              "ple": ("generalised", "ple")}


@pytest.mark.parametrize("stages", [("lag",), ("second-order",), ("lag", "second-order")])
@pytest.mark.parametrize("model", ["fundamental", "generalised"])
def test_plant_evaluates_the_assembly(model, stages):
    """f and h at (z, u, force) equal the assembly's rhs and outputs built directly with the
    voltage u as the command and the force as the drive's load force."""
    d = hd.presets.moog76_102().replace(**{"valve.stages": stages})
    plant = Plant(d, model)
    u, force = 1.3, 2.5e3
    values = {"xp": 1.7e-5, "xs": 2.1e-5, "vs": 3e-3, "x": 0.07, "v": 0.02, "p1": 31e5,
              "p2": 44e5, "ple": -6e5}
    z = np.array([values[n] for n in plant.states])
    s = build(d.replace(**{"load.force": force}), u, model=model)
    comp = dict(_COMPONENT, xs=(stages[-1], "xs"))
    idx = [s.state_index(*comp[n]) for n in plant.states]
    y = np.zeros(s.n_states)
    y[idx] = z
    dy = np.zeros(s.n_states)
    s.rhs(0.0, 0.0, y, s.args, dy)
    np.testing.assert_array_equal(plant.f(z, (u, force)), dy[idx])
    out = s.outputs_many(np.zeros(1), np.zeros(1), y[None, :])[0]
    want_h = [out[s.outputs.index("ple" if n == "pl" else n)] for n in OUTPUTS]
    np.testing.assert_array_equal(plant.h(z, (u, force)), want_h)
    assert len(plant.states) == s.n_states - 1  # all but the controller integral


def test_two_stage_valve():
    """valve.stages = (lag, second-order): the pilot position xp is a state, the operating
    point has every stage at xs, and u -> xs is gain/(tau s + 1) * wn^2/(s^2 + 2 zeta wn s +
    wn^2) (eqs 3-5 and the second-order stage)."""
    d = hd.presets.moog76_102().replace(**{"valve.stages": ("lag", "second-order")})
    va = d.valve
    for model in ("fundamental", "generalised"):
        sys = hd.linearize(d, model=model, v=0.05)
        assert list(sys.state_labels[:3]) == ["xp", "xs", "vs"]
        op = hd.linear.operating_point(d, model=model, v=0.05)
        plant = Plant(d, model)
        assert op.z[0] == op.z[1] == op.xs
        np.testing.assert_allclose(plant.f(op.z, op.w)[:3], 0.0, atol=1e-9)
        s = 1j * np.array([10.0, 300.0, 3000.0])
        want = va.gain / (va.tau * s + 1) * va.wn**2 / (s * s + 2 * va.zeta * va.wn * s
                                                          + va.wn**2)
        got = control_xs(sys, s)
        np.testing.assert_allclose(got, want, rtol=1e-9)
    ref = hd.linearize(d.replace(**{"valve.stages": ("second-order",)}), v=0.05)
    assert list(ref.state_labels[:2]) == ["xs", "vs"]


def control_xs(sys, s):
    """u -> xs frequency response of ``sys`` at the complex frequencies ``s`` [rad/s]."""
    a, b = sys.A, sys.B[:, 0]
    i = list(sys.state_labels).index("xs")
    return np.array([np.linalg.solve(sk * np.eye(a.shape[0]) - a, b)[i] for sk in s])
