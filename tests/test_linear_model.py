"""The adapter hydrodrive.linear._model against the assembly it wraps (models.system)."""

from __future__ import annotations

import numpy as np
import pytest

import hydrodrive as hd
from hydrodrive.errors import ParameterError
from hydrodrive.linear._model import OUTPUTS, Plant
from hydrodrive.models.system import build

_COMPONENT = {"xs": None, "vs": "second-order", "x": "load", "v": "load", "p1": "chambers",
              "p2": "chambers", "ple": "generalised"}


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("model", ["fundamental", "generalised"])
def test_plant_evaluates_the_assembly(model, order):
    """f and h at (z, u, force) equal the assembly's rhs and outputs built directly with the
    voltage u as the command and the force as the drive's load force."""
    d = hd.presets.moog76_102().replace(**{"valve.order": order})
    plant = Plant(d, model)
    u, force = 1.3, 2.5e3
    values = {"xs": 2.1e-5, "vs": 3e-3, "x": 0.07, "v": 0.02, "p1": 31e5, "p2": 44e5,
              "ple": -6e5}
    z = np.array([values[n] for n in plant.states])
    s = build(d.replace(**{"load.force": force}), u, model=model)
    y = np.zeros(s.n_states)
    stage = "lag" if order == 1 else "second-order"
    for name in plant.states:
        y[s.state_index(_COMPONENT[name] or stage, name)] = values[name]
    dy = np.zeros(s.n_states)
    s.rhs(0.0, 0.0, y, s.args, dy)
    want_f = [dy[s.state_index(_COMPONENT[n] or stage, n)] for n in plant.states]
    np.testing.assert_array_equal(plant.f(z, (u, force)), want_f)
    out = s.outputs_many(np.zeros(1), np.zeros(1), y[None, :])[0]
    want_h = [out[s.outputs.index("ple" if n == "pl" else n)] for n in OUTPUTS]
    np.testing.assert_array_equal(plant.h(z, (u, force)), want_h)
    assert plant.states[0] == "xs" and (("vs" in plant.states) == (order == 2))


def test_two_stage_valve_refused():
    d = hd.presets.moog76_102().replace(**{"valve.stages": ("lag", "second-order")})
    with pytest.raises(ParameterError) as e:
        Plant(d, "fundamental")
    assert e.value.field == "valve.stages"
    with pytest.raises(ParameterError):
        hd.linearize(d)
