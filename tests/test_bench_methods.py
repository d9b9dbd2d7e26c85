"""The pairs of ``bench methods`` (order conditions, stability) and the bench's own numbers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg
from numba import njit

from hydrodrive.bench import methods as M
from hydrodrive.bench import stepper, unrolled
from hydrodrive.bench.tableaus import ERR_SINGLE, TABLEAUS, Tableau
from hydrodrive.cli import main
from hydrodrive.errors import ParameterError

# (stages, RHS evaluations per step) of each pair, from the papers
SHAPE = {"dopri5": (7, 6), "tsit5": (7, 6), "bs5": (8, 7), "vern6": (9, 8),
         "vern7": (10, 10), "dop853": (12, 12)}
MAT = np.array([[-1.0, 2.0, 0.3], [-2.0, -0.5, 1.0], [0.2, -1.0, -0.8]])
Y0 = np.array([1.0, 0.5, -0.3])


def _fixed_steps(tb: Tableau, n_steps: int):
    """Fixed-step run of y' = MAT·y over [0, 1]: global error, first step's error estimate."""
    h = 1.0 / n_steps
    y = Y0.copy()
    est0 = None
    for _ in range(n_steps):
        K = np.zeros((tb.stages + 1, 3))
        for i in range(tb.stages):
            K[i] = MAT @ (y + h * (tb.A[i, :i] @ K[:i]))
        y1 = y + h * (tb.b @ K[:tb.stages])
        K[-1] = MAT @ y1
        if est0 is None:
            est0 = np.linalg.norm(h * (tb.e @ K))
        y = y1
    return np.linalg.norm(y - scipy.linalg.expm(MAT) @ Y0), est0


@pytest.mark.parametrize("name", list(TABLEAUS))
def test_tableau_shape_row_sums_and_fsal(name):
    tb = TABLEAUS[name]()
    s, evals = SHAPE[name]
    assert tb.stages == s and tb.A.shape == (s, s) and tb.e.shape == (s + 1,)
    assert np.all(np.triu(tb.A) == 0.0)                  # explicit
    # row sums = c (to the rounding of the published 16-digit decimals)
    assert np.max(np.abs(tb.A.sum(axis=1) - tb.c)) < 5e-14
    assert abs(tb.b.sum() - 1.0) < 1e-13 and abs(tb.e.sum()) < 5e-14
    assert tb.evals_per_step == evals


@pytest.mark.parametrize("name", list(TABLEAUS))
def test_observed_orders_against_expm(name):
    """Global error ∝ h^p and the local error estimate ∝ h^(q+1) on y' = M·y."""
    tb = TABLEAUS[name]()
    e1, l1 = _fixed_steps(tb, 8)
    e2, l2 = _fixed_steps(tb, 16)
    assert math.log2(e1 / e2) > tb.order - 0.2
    assert math.log2(l1 / l2) > tb.order_embedded + 1 - 0.2


def test_stability_boundary_of_classical_rk4():
    """RK4: the imaginary-axis interval is 2√2 and the real one 2.785 (Hairer & Wanner II,
    §IV.2), a check of the boundary search on a pair whose values are known."""
    a = np.zeros((4, 4))
    a[1, 0], a[2, 1], a[3, 2] = 0.5, 0.5, 1.0
    rk4 = Tableau("rk4", a, np.array([1, 2, 2, 1]) / 6, np.array([0, 0.5, 0.5, 1.0]),
                  np.zeros(5), np.zeros(5), ERR_SINGLE, 4, 3, "classical")
    assert rk4.stability_boundary() == pytest.approx(2 * math.sqrt(2), abs=1e-6)
    assert rk4.stability_boundary(math.pi) == pytest.approx(2.785, abs=1e-3)
    z = 0.01 + 0.02j  # R(z) = e^z to order 4
    assert abs(rk4.stability(z)[0] - np.exp(z)) < abs(z) ** 5


@njit(cache=True)
def _decay(t, t_ref, y, args, dydt):
    dydt[0] = -args[0][0] * y[0] + (1.0 if t_ref > 0.5 else 0.0)


@pytest.mark.parametrize("name", list(TABLEAUS))
def test_generic_loop_solves_a_forcing_with_a_jump(name):
    """y' = -2y + [t > 0.5], y(0) = 1, two restart segments: the exact solution at t = 1."""
    seg = np.array([[0.0, 0.5, 0.25], [0.5, 1.0, 0.75]])
    st, ts, trefs, ys, cnt, _ = stepper.run(_decay, (np.array([2.0]),), np.array([1.0]), seg,
                                            TABLEAUS[name](), rtol=1e-10,
                                            atol=np.array([1e-12]), weights=np.ones(1))
    y_half = math.exp(-1.0)
    exact = y_half * math.exp(-1.0) + 0.5 * (1 - math.exp(-1.0))
    assert st == stepper.DONE and ts[-1] == 1.0 and 0.5 in ts
    assert abs(ys[-1, 0] - exact) < 1e-9
    assert cnt[stepper.N_STORE] == ts.size and cnt[stepper.N_STEPS] == ts.size - 1


@pytest.mark.parametrize("name", list(TABLEAUS))
def test_written_out_loop_takes_the_generic_steps(name):
    """The loop of bench.unrolled, coefficients inlined, is the generic loop step for step."""
    seg = np.array([[0.0, 0.5, 0.25], [0.5, 1.0, 0.75]])
    kw = dict(rtol=1e-6, atol=np.array([1e-8]), weights=np.ones(1))
    args, y0 = (np.array([2.0]),), np.array([1.0])
    g = stepper.run(_decay, args, y0, seg, TABLEAUS[name](), **kw)
    u = unrolled.run(_decay, args, y0, seg, TABLEAUS[name](), **kw)
    assert u[0] == g[0] == stepper.DONE and list(u[4]) == list(g[4])
    # the same steps up to rounding: the loops sum in another order, and the error estimate
    # of vern6 (stage weights up to 207, error weights ±103) amplifies rounding ~1e3 times,
    # so its h agrees to ~3e-3 here (~1e-8 for the others)
    np.testing.assert_allclose(u[1], g[1], rtol=1e-2, atol=0)
    for ts, ys in ((g[1], g[3]), (u[1], u[3])):
        t2 = np.maximum(ts - 0.5, 0.0)
        exact = np.where(ts <= 0.5, np.exp(-2 * ts),
                         np.exp(-1.0) * np.exp(-2 * t2) + 0.5 * (1 - np.exp(-2 * t2)))
        np.testing.assert_allclose(ys[:, 0], exact, rtol=0, atol=1e-6)


def test_generated_source_inlines_the_coefficients():
    text = unrolled.source(TABLEAUS["tsit5"]())
    assert "0.161 * k0[i]" in text and "RHS(tn, tref, yt, args, k6)" in text
    assert "k0[i] = k6[i]" in text                          # FSAL: no extra evaluation
    text = unrolled.source(TABLEAUS["vern7"]())
    assert "RHS(tn, tref, y1, args, k0)" in text           # not FSAL: f(y1) after acceptance


def test_generic_dopri5_takes_the_production_steps():
    """The generic loop with the DOPRI5 tableau is the production loop, step for step."""
    system, y0, seg, _, _ = M._case("square")
    _, ts, _, ys, cnt, _ = M._runner("dopri5")(system, y0, seg, 1e-6)
    _, pts, _, pys, pcnt, _ = M._production(system, y0, seg, 1e-6, "rk45")
    assert list(cnt[:3]) == list(pcnt[:3])               # steps, rejected, RHS evaluations
    np.testing.assert_allclose(ts, pts, rtol=0, atol=1e-9)  # rounding of a different sum order
    tol = 1e-7 * np.abs(pys) + 1e-9 * np.abs(pys).max(axis=0)
    assert np.all(np.abs(ys - pys) <= tol)
    _, uts, _, uys, ucnt, _ = M._runner("dopri5-unrolled")(system, y0, seg, 1e-6)
    assert list(ucnt[:3]) == list(pcnt[:3])              # and so does the written-out loop
    assert np.all(np.abs(uys - pys) <= tol)


def test_at_accuracy_interpolates_at_the_last_crossing():
    err = np.array([1e-3, 1e-4, 1e-5, 1e-6, 1e-7])           # loose -> tight
    wall = 2.0 * err ** -0.2
    v, extra = M.at_accuracy(err, wall, 3e-6)
    assert v == pytest.approx(2.0 * 3e-6 ** -0.2, rel=1e-12) and not extra
    assert M.at_accuracy(err, wall, 1e-6) == (pytest.approx(wall[3], rel=1e-12), False)
    assert M.at_accuracy(err, wall, 1e-9)[1] and M.at_accuracy(err, wall, 1e-2)[1]
    # a lucky loose run below the target does not count: the last crossing does
    noisy = np.array([1e-3, 1e-7, 1e-5, 1e-6, 1e-7])
    assert M.at_accuracy(noisy, wall, 3e-6)[0] == pytest.approx(v, rel=1e-12)


@pytest.fixture(scope="module")
def small():
    return M.run(cases=["square"], methods=["bs5", "bs5-unrolled"], repeats=1,
                 rtols=(1e-5, 1e-6, 1e-7), rtols_rosenbrock=())


def test_small_bench_is_self_consistent(small):
    rows = {r["method"]: r for r in small["rows"]}
    assert set(rows) == {"dopri5", "bs5", "bs5-unrolled", "dopri5-production"}
    prod = next(p for p in small["sweeps"]["square"]
                if p["method"] == "dopri5-production" and p["rtol"] == 1e-6)
    base = rows["dopri5"]
    # the target is the production run's own error; the generic dopri5 takes the same steps,
    # so it meets it at rtol 1e-6 with the same RHS count
    assert all(r["target_error"] == prod["error"] for r in rows.values())
    assert base["rtol_needed"] == pytest.approx(1e-6, rel=1e-6)
    assert base["rhs"] == pytest.approx(prod["rhs"], rel=1e-6)
    assert base["speedup"] == 1.0 and base["rhs_ratio"] == pytest.approx(1.0, rel=1e-9)
    assert rows["dopri5-production"]["speedup"] == 1.0
    # like-for-like baselines: generic against generic, written-out against production
    assert rows["bs5"]["baseline"] == "dopri5"
    assert rows["bs5-unrolled"]["baseline"] == "dopri5-production"
    assert rows["bs5-unrolled"]["speedup"] == rows["bs5-unrolled"]["speedup_vs_production"]
    assert rows["bs5"]["speedup"] == pytest.approx(base["wall_ms"] / rows["bs5"]["wall_ms"])
    # the same pair in both loops takes the same steps, so meets E* with the same RHS count
    assert rows["bs5-unrolled"]["rhs"] == pytest.approx(rows["bs5"]["rhs"], rel=1e-9)
    for r in rows.values():
        assert r["wall_ms"] > 0 and r["rhs"] > 0 and 0 < r["hl_median"] <= r["hl_p95"]
        assert 0 <= r["zeta"] < 1 and 100 < r["lam_abs"] < 1e5  # the lightly damped mode
    assert rows["bs5"]["evals_per_step"] == 7
    assert rows["bs5"]["reach_per_eval"] == pytest.approx(rows["bs5"]["ray_boundary"] / 7)
    # errors shrink as rtol does, and the reference is far tighter than the target
    errs = {p["rtol"]: p["error"] for p in small["sweeps"]["square"] if p["method"] == "bs5"}
    assert errs[1e-7] < errs[1e-5]
    chk = small["reference_check"][0]
    assert chk["dop853_1e-12_error"] < 1e-3 * chk["target_error"]
    json.dumps(small)  # plain types only (the CLI's --format json)


@pytest.mark.parametrize("kwargs, field", [
    ({"cases": ["nope"]}, "--case"), ({"methods": ["rk4"]}, "--method"),
    ({"repeats": 0}, "--repeats"),
])
def test_bad_arguments(kwargs, field):
    with pytest.raises(ParameterError) as info:
        M.run(**kwargs)
    assert info.value.field == field


@pytest.mark.parametrize("args", [["--case", "nope"], ["--method", "euler"],
                                  ["--repeats", "0"], ["--format", "xml"]])
def test_cli_bad_input_exit_2(capsys, args):
    with pytest.raises(SystemExit) as info:
        main(["bench", "methods", *args])
    assert info.value.code == 2
    assert capsys.readouterr().err.startswith("error: ")


def test_cli_json_and_table(capsys):
    with pytest.raises(SystemExit) as info:
        main(["bench", "methods", "--case", "hopsan-rig", "--method", "tsit5",
              "--repeats", "1", "--format", "json"])
    assert info.value.code in (0, None)
    out = json.loads(capsys.readouterr().out)
    assert [r["method"] for r in out["rows"]] == ["dopri5", "tsit5", "dopri5-production"]
    assert all(r["case"] == "hopsan-rig" and r["model"] == "fundamental" for r in out["rows"])
    with pytest.raises(SystemExit) as info:
        main(["bench", "methods", "--case", "hopsan-rig", "--method", "tsit5",
              "--repeats", "1"])
    text = capsys.readouterr().out
    assert "tsit5" in text and "load average" in text and "reference checked" in text
