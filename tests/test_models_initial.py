"""simulate(initial=...): an explicit initial state, defaults for the rest, clear refusals."""

from __future__ import annotations

import numpy as np
import pytest

import hydrodrive as hd
from hydrodrive.errors import ParameterError

BASE = hd.presets.moog76_102()
CMD = hd.commands.step(2.0)


def test_fundamental_starts_at_the_given_pressures_and_position():
    res = hd.simulate(BASE, 0.0, 0.01, model="fundamental",
                      initial={"p1": 35e5, "p2": 35e5, "x": 0.1, "v": 0.01})
    assert (res.p1[0], res.p2[0], res.x[0], res.v[0]) == (35e5, 35e5, 0.1, 0.01)
    assert res.meta["initial"] == {"p1": 35e5, "p2": 35e5, "x": 0.1, "v": 0.01}
    # at 35/35 bar the net force (A1 − A2)·35 bar pushes the piston out: it moves
    assert res.x[-1] > 0.1


def test_generalised_takes_p1_p2_as_ple_of_eq16():
    cyl = BASE.cylinder
    res = hd.simulate(BASE, 0.0, 0.01, initial={"p1": 35e5, "p2": 35e5})
    assert res.ple[0] == pytest.approx(35e5 * (cyl.a1 - cyl.a2) / cyl.ae, rel=1e-15)
    res2 = hd.simulate(BASE, 0.0, 0.01, initial={"ple": res.ple[0]})
    assert res2.ple[0] == res.ple[0]


@pytest.mark.parametrize("model", ["generalised", "fundamental"])
def test_no_initial_is_the_default_state(model):
    a = hd.simulate(BASE, CMD, 0.05, model=model)
    b = hd.simulate(BASE, CMD, 0.05, model=model, initial={})
    assert np.array_equal(a.x, b.x) and np.array_equal(a.p1, b.p1)
    c = hd.simulate(BASE, CMD, 0.05, model=model, initial={"x": 0.125, "xs": 0.0})
    assert np.array_equal(a.x, c.x)


def test_spool_and_controller_integral():
    drive = BASE.replace(**{"valve.stages": ("lag", "second-order")})
    res = hd.simulate(drive, 0.0, 0.001, initial={"xs": 1e-4, "vs": 0.0})
    assert res.xs[0] == 1e-4
    ctl = hd.commands.position_control(0.125, kp=50.0, ki=10.0)
    res = hd.simulate(BASE, ctl, 0.001, initial={"ie": 0.01}, output_dt=1e-4)
    # u = kp·e + ki·ie at t = 0 with e = 0 (reference = mid-stroke)
    assert res.u[0] == pytest.approx(10.0 * 0.01, rel=1e-12)


@pytest.mark.parametrize("model, initial, field", [
    ("fundamental", {"p1": 71e5}, "initial.p1"),            # above supply
    ("fundamental", {"p2": -1e5}, "initial.p2"),            # below p_cav = -0.95 bar
    ("fundamental", {"ple": 1e5}, "initial.ple"),           # not a state of this model
    ("generalised", {"p1": 35e5}, "initial.p1"),            # one pressure alone
    ("generalised", {"x": 0.3}, "initial.x"),               # outside the 0.25 m stroke
    ("generalised", {"xs": 3e-4}, "initial.xs"),            # outside the spool travel
    ("generalised", {"vs": 0.1}, "initial.vs"),             # first-order valve
    ("generalised", {"speed": 0.1}, "initial.speed"),       # unknown key
    ("generalised", {"v": float("nan")}, "initial.v"),
    ("generalised", {"v": "1 m/s"}, "initial.v"),
])
def test_impossible_initial_states_are_refused(model, initial, field):
    with pytest.raises(ParameterError) as exc:
        hd.simulate(BASE, CMD, 0.01, model=model, initial=initial)
    assert exc.value.field == field


def test_x0_and_initial_x_together_are_refused():
    with pytest.raises(ParameterError, match="once"):
        hd.simulate(BASE, CMD, 0.01, x0=0.1, initial={"x": 0.1})
