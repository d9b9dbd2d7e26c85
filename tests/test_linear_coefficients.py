"""Valve coefficients against Merritt's null values and the asymmetric null of docs/linear.md;
the position of the lowest hydraulic natural frequency."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hydrodrive as hd
from hydrodrive.errors import ParameterError

OFF = 1e-6  # [Pa] laminar transition pressure: the blend's effect (OFF/Ps)^2 ~ 1e-25


def _rig(**changes):
    return hd.presets.moog76_102().replace(**changes)


# "Zero" dead volumes: Drive refuses v0 <= ps*a1*a2/endstop_stiffness (the end stop's static
# squeeze), so the test takes 1e-14 m^3 behind a 1e16 N/m stop (squeeze ~5e-15 m^3). Against
# the swept volumes A*x ~ 1e-4 m^3 that changes omega_h by ~1e-10 relative, far below the
# tolerances asserted; the end stop acts only at the stroke's ends, outside the positions used.
NO_DEAD = {"cylinder.v01": 1e-14, "cylinder.v02": 1e-14, "cylinder.endstop_stiffness": 1e16}


def _rel(a, b):
    return abs(a - b) / abs(b)


def test_merritt_null_coefficients_symmetric_cylinder():
    """γ = 1: Kq0 = 2·Cd·w·√(Ps/ρ), Kc0 = Cd·w·U/√(ρ·Ps) (Merritt eqs 5-46, 5-47)."""
    d = _rig(**{"cylinder.a2": 11.43e-4, "fluid.p_transition": OFF})
    cd, w, u = d.fluid.cd, d.ports.w, d.ports.underlap
    ps, rho = d.supply.ps, d.fluid.rho
    kq0 = 2 * cd * w * math.sqrt(ps / rho)
    kc0 = cd * w * u / math.sqrt(rho * ps)
    k = hd.valve_coefficients(d, 0.0)
    assert _rel(k.kq, kq0) <= 1e-9
    assert _rel(k.kc, kc0) <= 1e-9
    assert _rel(k.kp, kq0 / kc0) <= 1e-9
    # each edge pair carries the load flow; its pressure moves by half of PL = P1 - P2
    for kq, kc in ((k.kq1, k.kc1), (k.kq2, k.kc2)):
        assert _rel(kq, kq0) <= 1e-9
        assert _rel(kc, 2 * kc0) <= 1e-9


def test_merritt_null_coefficients_with_the_laminar_blend_on():
    """The blend q ∝ Δp/(Δp² + p_tr²)^¼ changes ∂q/∂A by −e/4 and ∂q/∂Δp by +3e/4 with
    e = (p_tr/Δp)² (docs/models.md); at null Δp = Ps/2 on every edge."""
    d = _rig(**{"cylinder.a2": 11.43e-4, "fluid.p_transition": 1e5})
    cd, w, u = d.fluid.cd, d.ports.w, d.ports.underlap
    ps, rho = d.supply.ps, d.fluid.rho
    e = (d.fluid.p_transition / (ps / 2)) ** 2
    k = hd.valve_coefficients(d, 0.0)
    kq0 = 2 * cd * w * math.sqrt(ps / rho)
    kc0 = cd * w * u / math.sqrt(rho * ps)
    assert k.kq / kq0 - 1 == pytest.approx(-e / 4, rel=0.02)
    assert k.kc / kc0 - 1 == pytest.approx(3 * e / 4, rel=0.02)


def test_asymmetric_null_coefficients_as_derived_in_docs():
    """The hydraulic null of the asymmetric rig (docs/linear.md, "Null coefficients")."""
    d = _rig(**{"fluid.p_transition": OFF})
    g, cd, w, u = d.gamma, d.fluid.cd, d.ports.w, d.ports.underlap
    ps, rho = d.supply.ps, d.fluid.rho
    t = math.sqrt(g)
    xs0 = -u * (t - 1) / (t + 1)
    x0 = 1 - g + g * g
    kq_pair = cd * w * math.sqrt(2 * ps / (rho * (1 + g))) * (1 + t)
    kc_pair = cd * w * u * math.sqrt(2 * (1 + g) / (rho * ps)) * (1 + g) / (t * (1 + t))
    dx_dxs = t * x0 * (1 - g) * (1 + t) ** 2 / (u * (1 + g) * (1 + g * g))
    kq_load = (1 + g) / 2 * (kq_pair + kc_pair * g * ps / (1 + g**3) * dx_dxs)
    kc_load = kc_pair * (1 + g) ** 2 / (4 * (1 + g**3))
    # the null is the steady state of the model at v = 0 without load
    for model in ("fundamental", "generalised"):
        op = hd.linear.operating_point(d, model=model, v=0.0)
        assert _rel(op.xs, xs0) <= 1e-9
        assert _rel(op.p1, ps / (1 + g)) <= 1e-9
    k = hd.valve_coefficients(d, xs0)
    assert _rel(k.X, x0) <= 1e-9
    assert _rel(k.p1, ps / (1 + g)) <= 1e-9
    assert _rel(k.p2, g * ps / (1 + g)) <= 1e-9
    for got, want in ((k.kq1, kq_pair), (k.kq2, kq_pair), (k.kc1, kc_pair), (k.kc2, kc_pair),
                      (k.kq, kq_load), (k.kc, kc_load)):
        assert _rel(got, want) <= 1e-9


def test_natural_frequency_minimum_without_dead_volumes():
    """Zero dead volumes, one bulk modulus: ω_h² = B/m·(A1/x + A2/(L−x)) is lowest at
    x/L = √γ/(1+√γ) (Jelali & Kroll §4.3). p_cav = −1 Pa makes the gas nuclei's
    softening α·(−p_cav)·B/p² negligible (1e-9), i.e. B constant."""
    d = _rig(**NO_DEAD, **{"fluid.p_cav": -1.0})
    g, L = d.gamma, d.cylinder.stroke
    nf = hd.natural_frequency(d)
    assert abs(nf.x_min - L * math.sqrt(g) / (1 + math.sqrt(g))) <= 1e-6 * L
    x = np.array([[0.05, 0.1], [0.15, 0.2]])
    nf = hd.natural_frequency(d, x)
    assert nf.omega_h.shape == x.shape and nf.zeta_h.shape == x.shape
    B, m, a1, a2 = d.fluid.bulk, d.load.mass, d.cylinder.a1, d.cylinder.a2
    want = np.sqrt(B / m * (a1 / x + a2 / (L - x)))
    np.testing.assert_allclose(nf.omega_h, want, rtol=1e-8)


def test_natural_frequency_with_gas_nuclei_shifts_the_minimum():
    """With the default p_cav the two chambers' B differ (nuclei, docs/models.md) and the
    minimum moves by more than the 1e-6 of the test above: that test can fail."""
    d = _rig(**NO_DEAD)
    g, L = d.gamma, d.cylinder.stroke
    nf = hd.natural_frequency(d)
    assert abs(nf.x_min - L * math.sqrt(g) / (1 + math.sqrt(g))) > 1e-6 * L


@pytest.mark.parametrize("kw, field", [
    ({"xs": 1e-3}, "xs"), ({"x": 0.3}, "x"), ({"x": -0.01}, "x")])
def test_bad_input(kw, field):
    d = _rig()
    with pytest.raises(ParameterError) as e:
        if field == "xs":
            hd.valve_coefficients(d, kw["xs"])
        else:
            hd.natural_frequency(d, kw["x"])
    assert e.value.field == field
