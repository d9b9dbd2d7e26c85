"""Proofs of the closed form (docs/specification.md §4.3-4.4), not trust in it.

1. sympy: eq 40, built from eqs 30-39, factors over t = √γ into two quadratics in X, and the
   closed form is the larger root of one of them (Vieta with its conjugate).
2. mpmath: "exact" equals a 40-digit bracketed solve of eq 25 to <= 4e-15 relative over
   γ in [0.05, 50] and r = av1/av2 in [0, ∞]; it is monotone in r, between 1 and γ², and hits
   1 and γ² at the ends; "numerical" within its tolerance; "quartic" is the paper's choice.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydrodrive.xfactor import eq48_share, root_switch, x_factor
from test_xfactor_mpref import mp_eq25, mp_ferrari

EXACT_RTOL = 4e-15
NUMERICAL_RTOL = 4e-15  # Brent to 4·eps on the bracket; asserted against 40 digits

gammas = st.floats(0.05, 50.0, allow_nan=False)
# r = av1/av2 over [0, ∞]: log-uniform over 1e-12..1e12 plus the two ends
ratios = st.one_of(
    st.floats(-12.0, 12.0).map(lambda e: (10.0**e, 1.0)),
    st.just((0.0, 1.0)),
    st.just((1.0, 0.0)),
    st.floats(1e-300, 1e300).map(lambda a: (a, a)),
)


def _rel(x, ref) -> float:
    with mp.workdps(40):
        return float(abs(mp.mpf(x) - ref) / abs(ref))


# --- 1. symbolic ---------------------------------------------------------------------------


def _eq40_numerator():
    r, t, X = sp.symbols("r t X", positive=True)
    g = t**2
    k = 1 + g**3
    m = k * (r / 2 - g**2 / (2 * r))  # eq 30 with r = Av1/Av2
    n = k * (r / 2 - 1 / (2 * r))  # eq 31
    p = n**2 + 1 + g**6  # eq 35
    q = 2 * m * n + (1 + g**5) * k
    h = m**2
    a4 = p**2 - 4 * g**6  # eq 39
    a3 = 4 * g**5 * (1 + g) * k - 2 * p * q
    a2 = (2 * p * h + q**2) - 4 * g**5 * k**2
    a1 = -2 * q * h
    a0 = h**2
    num, den = sp.fraction(sp.together(a4 * X**4 + a3 * X**3 + a2 * X**2 + a1 * X + a0))
    return r, t, X, sp.expand(num), den


def test_eq40_factors_into_two_quadratics_and_closed_form_is_a_larger_root():
    r, t, X, num, den = _eq40_numerator()
    assert sp.simplify(den - 16 * r**4) == 0
    _, factors = sp.factor_list(num)
    quads = [f for f, _ in factors if sp.Poly(f, X).degree() == 2]
    rest = [f for f, _ in factors if sp.Poly(f, X).degree() == 0]
    assert len(quads) == 2 and all(e == 1 for f, e in factors if f in quads)
    assert len(rest) + len(quads) == len(factors)  # nothing of degree 1, 3 or 4 is left
    # the closed form of docs/specification.md §4.3: X = (P + C·√D)/E
    P = (
        r**4 * (t**6 + 1)
        + 2 * r**3 * t**3
        + r**2 * (t**6 - 1) * (t**4 - 1)
        + 2 * r * t**7
        + t**10
        + t**4
    )
    C = 2 * r * t**2 * (r * t**3 + 1)
    D = r**2 * (t**6 - t**2 + 1) + 2 * r * t**3 + t**6 - t**4 + 1
    E = (r**2 + 1) * (r**2 * (t**6 + 1) + 4 * r * t**3 + t**6 + 1)
    hits = []
    for quad in quads:
        alpha, beta, delta = sp.Poly(quad, X).all_coeffs()
        # (P ± C√D)/E are the two roots of quad iff sum and product match (Vieta)
        s_ok = sp.expand(2 * P * alpha + beta * E) == 0
        p_ok = sp.expand((P**2 - C**2 * D) * alpha - delta * E**2) == 0
        hits.append(s_ok and p_ok)
    assert hits.count(True) == 1
    # C > 0 and E > 0 for r, t > 0 (every term positive): the + sign is the larger root
    assert all(c > 0 for c in sp.Poly(sp.expand(C), r, t).coeffs())
    assert all(c > 0 for c in sp.Poly(sp.expand(E), r, t).coeffs())


# --- 2. against a 40-digit solve of eq 25 ------------------------------------------------------


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gamma=gammas, av=ratios)
def test_exact_matches_40_digit_eq25(gamma, av):
    av1, av2 = av
    ref = mp_eq25(av1, av2, gamma)
    x = x_factor(av1, av2, gamma)
    assert _rel(x, ref) <= EXACT_RTOL
    lo, hi = sorted((1.0, gamma * gamma))
    assert lo <= x <= hi


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(gamma=gammas, av=ratios)
def test_numerical_within_its_tolerance(gamma, av):
    av1, av2 = av
    ref = mp_eq25(av1, av2, gamma)
    assert _rel(x_factor(av1, av2, gamma, "numerical"), ref) <= NUMERICAL_RTOL


@settings(max_examples=100, deadline=None)
@given(gamma=gammas, e=st.lists(st.floats(-15.0, 15.0), min_size=2, max_size=40))
def test_exact_monotone_in_r(gamma, e):
    r = np.sort(10.0 ** np.array(e))
    x = x_factor(r, 1.0, gamma)
    d = np.diff(x) * math.copysign(1.0, gamma - 1.0)
    # decreasing in r for γ > 1, increasing for γ < 1 (to rounding: a few ulps)
    assert np.all(d <= 4e-15 * x[1:])


@given(gamma=gammas)
def test_exact_hits_the_ends(gamma):
    assert x_factor(1.0, 0.0, gamma) == 1.0
    assert x_factor(0.0, 1.0, gamma) == pytest.approx(gamma * gamma, rel=1e-15)
    assert x_factor(1e300, 1e-300, gamma) == 1.0
    assert x_factor(1e-300, 1e300, gamma) == pytest.approx(gamma * gamma, rel=1e-15)


def test_exact_worst_case_over_a_grid():
    """A deterministic sweep (no hypothesis): worst relative error over 20 γ × 41 r."""
    worst = 0.0
    for g in np.geomspace(0.05, 50.0, 20):
        for r in np.concatenate([[0.0], np.logspace(-10, 10, 39), [np.inf]]):
            av1, av2 = (1.0, 0.0) if r == np.inf else (float(r), 1.0)
            worst = max(worst, _rel(x_factor(av1, av2, float(g)), mp_eq25(av1, av2, float(g))))
    assert worst <= EXACT_RTOL


# --- 3. the paper's quartic route --------------------------------------------------------------


def _paper_choice(s: float, gamma: float, s_switch: float):
    """The paper's rule at 40 digits: X4 for s < switch, X1 above (γ > 1)."""
    with mp.workdps(40):
        r = mp.mpf(1 + s) / mp.mpf(1 - s)  # the same float64 openings as x_factor gets
        x1, _, _, x4 = mp_ferrari(r, gamma)
    return (x4 if s < s_switch else x1).real, (x1 if s < s_switch else x4).real


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(gamma=st.floats(1.5, 4.0), s=st.floats(-0.9, 0.9))
def test_quartic_is_the_papers_choice(gamma, s):
    """x_quartic equals eq 43's root that eq 48 picks (40-digit Ferrari), and outside the
    band between eq 48's switch and the exact one that root is the physical X."""
    s48 = 1.0 - 2.0 * eq48_share(gamma)
    chosen, _ = _paper_choice(s, gamma, s48)
    x = x_factor(1 + s, 1 - s, gamma, "quartic")
    # float64 Ferrari keeps ~6 digits for |s| <= 0.9, γ <= 4 (worst measured 8e-7)
    assert _rel(x, chosen) <= 2e-6
    s_star = root_switch(gamma).s_star
    ref = mp_eq25(1 + s, 1 - s, gamma)
    in_band = min(s_star, s48) <= s < max(s_star, s48)
    if not in_band:
        assert _rel(chosen, ref) <= 1e-30
    elif abs(s - s_star) > 1e-3:
        assert _rel(chosen, ref) > 1e-4  # the wrong root: the paper's mis-selection


@pytest.mark.parametrize(
    "gamma, band_err",
    [(1.5, 0.0949), (1.9707, 0.00819), (2.5, 0.00328), (3.0, 0.00936), (4.0, 0.000421)],
)
def test_quartic_misselection_band(gamma, band_err):
    """The largest X error of the eq 48 rule sits at the band's far end; documented in
    docs/xfactor.md (relative error, 3 digits)."""
    s_star, s48 = root_switch(gamma).s_star, 1.0 - 2.0 * eq48_share(gamma)
    lo, hi = min(s_star, s48), max(s_star, s48)
    s = np.linspace(lo, hi, 2001)[:-1] if s48 > s_star else np.linspace(lo, hi, 2001)[1:]
    s = s[(s >= lo) & (s < hi)]
    err = np.abs(x_factor(1 + s, 1 - s, gamma, "quartic") / x_factor(1 + s, 1 - s, gamma) - 1)
    assert err.max() == pytest.approx(band_err, rel=5e-3)
    outside = np.concatenate([np.linspace(-0.9, lo - 1e-3, 200), np.linspace(hi + 1e-3, 0.9, 200)])
    good = x_factor(1 + outside, 1 - outside, gamma, "quartic")
    np.testing.assert_allclose(good, x_factor(1 + outside, 1 - outside, gamma), rtol=2e-6)
