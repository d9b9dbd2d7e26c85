"""Sweep metrics on Results with known answers (built by hand, so every number is derived)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hydrodrive as hd
from hydrodrive import commands as c
from hydrodrive.errors import ParameterError
from hydrodrive.result import Result, SolverStats
from hydrodrive.sweep import metrics as M

DRIVE = hd.presets.moog76_102()
OPTS = M.options(None)


def result(t, drive=DRIVE, **cols):
    n = t.size
    base = {k: np.zeros(n) for k in ("u", "xs", "av1", "av2", "X", "x", "v", "p1", "p2", "ple",
                                     "q1", "q2")}
    base.update(cols)
    stats = SolverStats("rk45", 10, 60, 1, 0, 1e-3, 1e-6, 1e-6)
    return Result(t=t, **base, stats=stats, model="generalised", drive=drive)


def test_first_order_step_response():
    """x = x0 + h(1 - exp(-(t - t0)/T)) after a reference step at t0: 10-90 % rise time
    T ln 9, 2 % settling time T ln 50, no overshoot, RMS error known in closed form."""
    T, t0, x0, h = 0.05, 0.1, 0.125, 0.05
    t = np.linspace(0, 1.0, 200_001)
    x = np.where(t < t0, x0, x0 + h * (1 - np.exp(-(t - t0) / T)))
    ref = c.constant(x0) + c.step(h, t0=t0)
    cmd = c.position_control(ref, kp=500.0)
    r = result(t, x=x)
    ctx = M.Context(cmd, OPTS)
    assert M.rise_time(r, ctx) == pytest.approx(T * math.log(9), rel=1e-4)
    assert M.settling_time(r, ctx) == pytest.approx(T * math.log(50), rel=1e-4)
    assert M.overshoot(r, ctx) == 0.0
    # error h exp(-(t-t0)/T) for t > t0: mean square over [0, 1] = h^2 T/2 (1 - e^(-2*0.9/T))
    rms = math.sqrt(h * h * T / 2 * (1 - math.exp(-2 * 0.9 / T)))
    assert M.tracking_rms(r, ctx) == pytest.approx(rms, rel=1e-3)
    assert M.tracking_max(r, ctx) == pytest.approx(h, rel=1e-3)


def test_overshoot_and_limit_cycle():
    t = np.linspace(0, 0.98, 9_801)  # ends between two zero crossings of the sine
    h = 0.01
    x = np.where(t < 0.1, 0.0, h * (1 + 0.3 * np.sin(2 * np.pi * 10 * (t - 0.1))))
    cmd = c.position_control(c.step(h, t0=0.1), kp=100.0)
    ctx = M.Context(cmd, OPTS)
    r = result(t, x=x)
    assert M.overshoot(r, ctx) == pytest.approx(0.3, rel=1e-6)
    assert M.limit_cycle(r, ctx) == pytest.approx(2 * 0.3 * h, rel=1e-6)
    assert math.isnan(M.settling_time(r, ctx))  # never settles


def test_pressure_margins_and_prefixed():
    t = np.linspace(0, 1, 11)
    p1 = np.linspace(-2e5, 8e6, 11)
    r = result(t, p1=p1, p2=np.full(11, 1e6), v=np.linspace(-0.2, 0.1, 11))
    ctx = M.Context(c.step(1.0), OPTS)
    assert M.min_pressure(r, ctx) == -2e5
    assert M.cavitation_margin(r, ctx) == -2e5 - DRIVE.fluid.p_cav
    assert M.supply_margin(r, ctx) == DRIVE.supply.ps - 8e6
    out = M.compute(["final.v", "peak.v", "max.p1", "min.p2"], r, ctx)
    assert out == {"final.v": pytest.approx(0.1), "peak.v": pytest.approx(0.2),
                   "max.p1": 8e6, "min.p2": 1e6}


def test_underlap_time_and_null_metrics():
    """A spool ramp from -2u to 2u over 1 s spends 0.5 s inside the underlap."""
    u = DRIVE.ports.underlap
    t = np.linspace(0, 1, 100_001)
    xs = -2 * u + 4 * u * t
    gain = 2 * DRIVE.supply.ps / u  # blocked-piston null pressure gain (Merritt)
    s_star = -0.2  # hydraulic null at xs = -0.2 u: share 0.4
    r = result(t, xs=xs, ple=gain * xs, p1=3e6 - 1e11 * xs,
               v=xs - s_star * u)
    ctx = M.Context(c.step(1.0), OPTS)
    assert M.underlap_time(r, ctx) == pytest.approx(0.5, abs=2e-5)
    assert M.underlap_share(r, ctx) == pytest.approx(0.5, abs=2e-5)
    assert M.null_pressure_gain(r, ctx) == pytest.approx(gain, rel=1e-9)
    assert M.null_pressure_jump(r, ctx) == pytest.approx(1e11 * 2 * u, rel=1e-4)
    assert M.root_switch_share(r, ctx) == pytest.approx(0.4, rel=1e-9)


def test_supply_flow_null_leakage_and_energy():
    """At null with both ports open by u and P1 = P2 = Ps/2 the supply flow is Merritt's
    null leakage 2 Cd w u sqrt(Ps/rho); p_tr = 0.1 bar changes it by 1/4 (p_tr/dp)^2."""
    d = DRIVE
    w, u, ps = d.ports.w, d.ports.underlap, d.supply.ps
    t = np.linspace(0, 2, 5)
    area = np.full(5, w * u)
    r = result(t, av1=area, av2=area, p1=np.full(5, ps / 2), p2=np.full(5, ps / 2))
    ctx = M.Context(c.constant(0.0), OPTS)
    q0 = 2 * d.fluid.cd * w * u * math.sqrt(ps / d.fluid.rho)
    assert M.null_leakage(r, ctx) == pytest.approx(q0, rel=1e-5)
    assert M.energy(r, ctx) == pytest.approx(ps * q0 * 2.0, rel=1e-5)


def test_names_units_and_bad_names():
    assert M.describe("final.p1")[1] == "Pa"
    assert M.unit_of("tracking_rms", c.velocity_control(c.constant(0.1), kp=1.0)) == "m/s"
    names = M.resolve(None, c.position_control(c.constant(0.1), kp=1.0))
    assert "overshoot" in names and names[-2:] == ["wall_time", "validity"]
    with pytest.raises(ParameterError, match="did you mean 'overshoot'"):
        M.resolve(["overshot"], None)
    with pytest.raises(ParameterError, match="unknown metric"):
        M.resolve(["final.pressure"], None)
    with pytest.raises(ParameterError, match="band"):
        M.options({"band": 2})
    with pytest.raises(ParameterError, match="unknown option"):
        M.options({"bandwidth": 0.1})
