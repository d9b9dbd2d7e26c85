"""The paper's quartic route at its best ("quartic-polished"), its rounding, its root choice,
and the γ range of every X method (docs/xfactor.md).

The reference is the paper's own formula evaluated with 50 digits: eq 40's coefficients
(eqs 30-39), Ferrari's formula with this project's sign convention of eq 43 (principal
complex roots, as the float64 kernel), and the eq 48 rule. It is written here again in
mpmath, independently of the kernels.
"""

from __future__ import annotations

import math
import warnings

import mpmath as mp
import numpy as np
import pytest

from hydrodrive.errors import ModelValidityWarning, ParameterError
from hydrodrive.xfactor import check_method, kernels, paper, x_factor
from hydrodrive.xfactor.core import VALID_GAMMA

G = paper.GAMMA


def _ferrari_eq48_mp(s: float, gamma: mp.mpf) -> mp.mpf:
    """The root eq 48 picks from Ferrari's formula, in 50-digit arithmetic."""
    with mp.workdps(50):
        sm = mp.mpf(s)
        r = (1 + sm) / (1 - sm)
        k = 1 + gamma**3
        m = k * (r / 2 - gamma**2 / (2 * r))  # eq 30
        n = k * (r / 2 - 1 / (2 * r))  # eq 31
        p = n * n + 1 + gamma**6  # eq 35
        q = 2 * m * n + (1 + gamma**5) * k
        h = m * m
        a4 = p * p - 4 * gamma**6  # eq 39
        a, b = (4 * gamma**5 * (1 + gamma) * k - 2 * p * q) / a4, (
            2 * p * h + q * q - 4 * gamma**5 * k * k) / a4
        c, d = -2 * q * h / a4, h * h / a4  # eq 41
        u = a * a / 4 - 2 * b / 3  # eq 44
        z0 = b * b - 3 * a * c + 12 * d  # eq 45
        z1 = 2 * b**3 - 9 * a * b * c + 27 * a * a * d + 27 * c * c - 72 * b * d
        lz = mp.exp(mp.log((z1 + mp.sqrt(mp.mpc(z1 * z1 - 4 * z0**3))) / 2) / 3)
        v = lz / 3 + z0 / (3 * lz)
        sq = mp.sqrt(u + v)
        w = (a**3 - 4 * a * b + 8 * c) / (4 * sq)
        share_x1 = sum(ci * gamma**i for i, ci in enumerate(reversed(
            [mp.mpf(str(c_)) for c_ in paper.EQ48_COEFFICIENTS])))
        s48 = 1 - 2 * share_x1
        if s < s48:  # X4
            return (-a / 4 - sq / 2 + mp.sqrt(2 * u - v + w) / 2).real
        return (-a / 4 + sq / 2 - mp.sqrt(2 * u - v - w) / 2).real  # X1


def _band(gamma: float) -> tuple[float, float]:
    t = math.sqrt(gamma)
    s_star = -(t - 1) / (t + 1)
    s48 = 1 - 2 * kernels.eq48_share_kernel(gamma)
    return min(s_star, s48), max(s_star, s48)


@pytest.mark.parametrize("gamma_mp", [mp.mpf("1.5"), mp.mpf("11.43") / mp.mpf("5.8"),
                                      mp.mpf("2.5"), mp.mpf(3), mp.mpf(4)])
def test_polished_is_the_papers_formula_without_rounding(gamma_mp) -> None:
    g = float(gamma_mp)
    lo, hi = _band(g)
    s = np.concatenate([np.linspace(-0.9999, 0.9999, 61), np.linspace(lo, hi, 8)[:-1],
                        [-0.999, -0.99, 0.99, 0.999]])
    ref = np.array([float(_ferrari_eq48_mp(float(si), gamma_mp)) for si in s])
    pol = x_factor(1 + s, 1 - s, g, "quartic-polished")
    raw = x_factor(1 + s, 1 - s, g, "quartic")
    np.testing.assert_allclose(pol, ref, rtol=2e-15, atol=0)
    # the float64 expanded quartic is much further off near the ends (its roots cluster)
    assert np.max(np.abs(raw - ref) / ref) > 1e-4


def test_rounding_and_root_choice_are_separate_at_the_papers_gamma() -> None:
    s = np.concatenate([np.linspace(-0.9995, 0.9995, 4001), np.linspace(*_band(G), 2001)])
    a1, a2 = 1 + s, 1 - s
    ex, pol, raw = (x_factor(a1, a2, G, m) for m in ("exact", "quartic-polished", "quartic"))
    lo, hi = _band(G)
    inband = (s >= lo) & (s < hi)
    # root choice: the polished quartic equals the exact X outside the eq 48 band ...
    np.testing.assert_allclose(pol[~inband], ex[~inband], rtol=4e-15, atol=0)
    # ... and inside it is eq 48's wrong root: 2.4e-2 absolute, 8.2e-3 relative at worst
    err = np.abs(pol - ex)[inband]
    assert round(float(err.max()), 3) == 0.024
    assert round(float((err / ex[inband]).max()), 4) == 0.0082
    # rounding: raw minus polished, worst near the ends (1e-3 level); mid-underlap it peaks
    # at the switch s*, where two roots of eq 40 meet (~1e-7), and is ~1e-12 elsewhere
    rnd = np.abs(raw - pol) / pol
    assert rnd[np.abs(s) >= 0.99].max() > 1e-4
    assert rnd[np.abs(s) <= 0.5].max() < 1e-6
    assert rnd[(np.abs(s) <= 0.5) & (np.abs(s - _band(G)[0]) > 0.01)].max() < 1e-10


def test_the_band_root_solves_eq25_with_its_right_side_negated() -> None:
    lo, hi = _band(G)
    for s in np.linspace(lo, hi, 5)[1:-1]:
        x = x_factor(1 + s, 1 - s, G, "quartic-polished")
        w1, w2 = (1 + s) / (1 - s), 1.0
        f_flip, _ = kernels.quartic_factor(x, w1, w2, G, True)
        f_eq25, _ = kernels.quartic_factor(x, w1, w2, G, False)
        assert abs(f_flip) < 1e-13 < abs(f_eq25)


# ------------------------------------------------------------------- γ ranges
def test_valid_ranges_cover_every_method() -> None:
    assert set(VALID_GAMMA) == set(kernels.METHOD_CODES)
    for lo, hi in VALID_GAMMA.values():
        assert 0 < lo < paper.GAMMA < hi


@pytest.mark.parametrize("method", ["quartic-exact"])
def test_quartic_exact_range_is_where_it_rounds_below_7e_7(method) -> None:
    s = np.linspace(-0.9, 0.9, 20001)
    lo, hi = VALID_GAMMA[method]
    for g, ok in ((lo, True), (G, True), (hi, True), (5.0, False), (10.4, False)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelValidityWarning)
            q = x_factor(1 + s, 1 - s, g, method)
        rel = np.max(np.abs(q - x_factor(1 + s, 1 - s, g)) / x_factor(1 + s, 1 - s, g))
        assert (rel <= 7e-7) == ok, (g, rel)


def test_eq48_range_is_where_its_switch_is_close() -> None:
    # inside [1.5, 4] eq 48's band error stays below 0.1 relative; at 1.1 and 5 it is worse
    # than at either end of the range, and above 6.1 eq 48 puts the whole underlap on X1
    s = np.linspace(-0.999, 0.999, 40001)

    def worst(g):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ModelValidityWarning)
            p = x_factor(1 + s, 1 - s, g, "quartic-polished")
        e = x_factor(1 + s, 1 - s, g)
        return float(np.max(np.abs(p - e) / e))

    assert max(worst(1.5), worst(G), worst(4.0)) < 0.1
    assert worst(1.1) > 0.4 and worst(5.0) > 0.03
    assert kernels.eq48_share_kernel(6.2) > 1.0


def test_check_method_warns_or_refuses_outside_the_range() -> None:
    assert check_method("quartic", G) == "quartic"
    assert check_method("exact") == "exact"
    with pytest.raises(ParameterError, match="must be one of"):
        check_method("ferrari")
    with pytest.raises(ParameterError, match=r"\[1.5, 4\].*10.4"):
        check_method("quartic", 10.4, refuse=True)
    with pytest.raises(ParameterError, match=r"\[0.5, 4\]"):
        check_method("quartic-exact", 90.0, refuse=True)
    with pytest.warns(ModelValidityWarning, match="quartic-exact"):
        check_method("quartic-exact", 10.4)
    with pytest.warns(ModelValidityWarning, match="untested|40-digit"):
        check_method("numerical", 90.0, refuse=True)  # not known to be wrong: a warning
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelValidityWarning)
        check_method("quartic-polished", [1.5, G, 4.0], refuse=True)


def test_x_factor_warns_outside_the_range() -> None:
    with pytest.warns(ModelValidityWarning, match="not at gamma = 10.4"):
        x_factor(1.0, 2.0, 10.4, "quartic")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ModelValidityWarning)
        x_factor(1.0, 2.0, G, "quartic")
        x_factor(1.0, 2.0, 10.4, "exact")


def test_simulator_refuses_a_quartic_outside_its_range() -> None:
    from hydrodrive.models.system import build
    from hydrodrive.presets import moog76_102

    d = moog76_102()
    d10 = d.replace(**{"cylinder.a2": d.cylinder.a1 / 10.4})
    with pytest.raises(ParameterError, match="x_factor.*10.4"):
        build(d10, 0.0, model="generalised", x_factor="quartic", x_rate=False)
    build(d10, 0.0, model="generalised", x_factor="exact", x_rate=False)
    build(d10, 0.0, model="fundamental", x_factor="quartic", x_rate=False)  # X unused
    build(d, 0.0, model="generalised", x_factor="quartic-polished", x_rate=False)


def test_gamma_within_1e_8_of_one_is_valid_for_the_quartics() -> None:
    # the quartic kernels return the exact form there (eq 40 degenerates at γ = 1)
    for m in ("quartic", "quartic-polished", "quartic-exact"):
        assert check_method(m, 1.0 + 1e-12, refuse=True) == m
        assert x_factor(1.0, 2.0, 1.0 + 1e-12, m) == x_factor(1.0, 2.0, 1.0 + 1e-12)
    with pytest.raises(ParameterError):
        check_method("quartic", 1.0 + 1e-6, refuse=True)
