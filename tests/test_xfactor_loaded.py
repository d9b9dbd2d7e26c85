"""The X factor under load (hydrodrive.xfactor.loaded; docs/xfactor.md): against a 40-digit
solve of the loaded balance, its ends, its zero-load limit (eq 25), the flow balance it
stands for, and the absence of a quadratic closed form."""

from __future__ import annotations

import itertools

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from hydrodrive.errors import ParameterError
from hydrodrive.xfactor import paper, x_factor
from hydrodrive.xfactor.loaded import x_factor_loaded

G = paper.GAMMA
PS = 70e5


def _x_loaded_mp(s: float, gamma: float, c: float) -> float:
    """X of Q1 = γ·Q2 with eqs 21-22 at load c = ½(1+γ)·PLE/Ps, solved with 40 digits."""
    with mp.workdps(40):
        g, c_, sm = mp.mpf(gamma), mp.mpf(c), mp.mpf(s)
        r = (1 + sm) / (1 - sm)
        k = 1 + g**3

        def ss(v):  # signed square root: a flow reverses with its pressure drop
            return mp.sqrt(v) if v >= 0 else -mp.sqrt(-v)

        def f(x):  # eqs 6-7 with P1, P2 of eqs 21-22 (over Ps), Q1 - γ·Q2
            p1 = (x + g**2 * c_) / k
            p2 = (g * x - c_) / k
            return (r * ss(1 - p1) - ss(p1)) - g * (r * ss(p2) - ss(1 - p2))

        lo, hi = -10 * k, 10 * k
        assert f(lo) > 0 > f(hi)  # f decreases in X: bisect (160 halvings: 1e-40 of X)
        for _ in range(160):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if f(mid) > 0 else (lo, mid)
        return float((lo + hi) / 2)


def test_zero_load_is_eq25() -> None:
    s = np.linspace(-0.999, 0.999, 2001)
    for g in (0.5, 1.5, G, 4.0, 20.0):
        np.testing.assert_allclose(x_factor_loaded(1 + s, 1 - s, g, 0.0, PS),
                                   x_factor(1 + s, 1 - s, g), rtol=4e-15, atol=0)


@pytest.mark.parametrize("seed", range(3))
def test_against_a_40_digit_solve(seed) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(40):
        g = float(rng.uniform(1.2, 4.0))
        s = float(rng.uniform(-0.95, 0.95))
        c = float(rng.uniform(-0.25, 0.25))
        ple = c * PS / (0.5 * (1 + g))
        x = x_factor_loaded(1 + s, 1 - s, g, ple, PS)
        assert x == pytest.approx(_x_loaded_mp(s, g, c), rel=1e-13, abs=0), (g, s, c)


def test_ends_are_those_of_eq25_for_every_load() -> None:
    for ple in (-40e5, -10e5, 0.0, 13e5, 40e5):
        assert x_factor_loaded(3e-6, 0.0, G, ple, PS) == 1.0
        assert x_factor_loaded(0.0, 3e-6, G, ple, PS) == G * G


def test_it_is_the_flow_balance_of_a_steadily_moving_piston() -> None:
    # P1, P2 of eqs 21-22 with the loaded X give Q1 = γ·Q2 (eqs 6-7); with eq 25's X they
    # do not once PLE != 0
    s, ple = -0.3, 13e5
    a1, a2 = 1 + s, 1 - s
    k = 1 + G**3
    h = 0.5 * (1 + G) * ple

    def imbalance(x):
        p1 = (x * PS + G**2 * h) / k
        p2 = (x * G * PS - h) / k
        q1 = a1 * np.sqrt(PS - p1) - a2 * np.sqrt(p1)
        q2 = a1 * np.sqrt(p2) - a2 * np.sqrt(PS - p2)
        return (q1 - G * q2) / (a1 * np.sqrt(PS))

    assert abs(imbalance(x_factor_loaded(a1, a2, G, ple, PS))) < 1e-14
    assert abs(imbalance(x_factor(a1, a2, G))) > 1e-3


def test_vectorised_and_validated() -> None:
    out = x_factor_loaded(np.array([1.0, 2.0]), 1.0, G, np.array([[0.0], [1e6]]), PS)
    assert out.shape == (2, 2)
    assert type(x_factor_loaded(1.0, 1.0, G, 0.0, PS)) is float
    with pytest.raises(ParameterError, match="ple"):
        x_factor_loaded(1.0, 1.0, G, np.nan, PS)
    with pytest.raises(ParameterError, match="ps"):
        x_factor_loaded(1.0, 1.0, G, 0.0, 0.0)
    with pytest.raises(ParameterError, match="av1"):
        x_factor_loaded(-1.0, 1.0, G, 0.0, PS)


def test_loaded_quartic_has_no_quadratic_factors() -> None:
    """Squaring the loaded balance gives a quartic (the product of its 8 sign variants).
    At zero load it splits into two quadratics over Q (the exact closed form,
    docs/xfactor.md); under load it is irreducible: no closed form of that kind."""
    y = sp.symbols("Y")
    t, r = sp.Integer(2), sp.Rational(1, 3)  # γ = t² = 4: rational coefficients
    g = t**2
    k = 1 + g**3

    def quartic(c):
        a, b = sp.sqrt(k - y), sp.sqrt(y)
        cc, d = sp.sqrt(g * y - k * c), sp.sqrt(k * (1 + c) - g * y)
        prod = 1
        for s1, s2, s3 in itertools.product((1, -1), repeat=3):
            prod *= r * a + s1 * b + s2 * g * r * cc + s3 * g * d
        return sp.Poly(sp.expand(prod), y)

    degrees = {c: sorted(sp.Poly(f, y).degree() for f, _ in sp.factor_list(
        quartic(c).as_expr())[1]) for c in (0, sp.Rational(1, 5), sp.Rational(-1, 7))}
    assert degrees[0] == [2, 2]
    assert degrees[sp.Rational(1, 5)] == [4] and degrees[sp.Rational(-1, 7)] == [4]


@pytest.mark.parametrize("gamma", [0.5, 0.8, 6.0, 20.0])
def test_against_a_40_digit_solve_over_the_valid_range(gamma) -> None:
    # VALID_GAMMA["loaded"] = (0.5, 20): the area ratios proven here and above
    rng = np.random.default_rng(int(gamma * 10))
    for _ in range(25):
        s = float(rng.uniform(-0.95, 0.95))
        c = float(rng.uniform(-0.25, 0.25))
        ple = c * PS / (0.5 * (1 + gamma))
        x = x_factor_loaded(1 + s, 1 - s, gamma, ple, PS)
        assert x == pytest.approx(_x_loaded_mp(s, gamma, c), rel=1e-13, abs=0), (s, c)
