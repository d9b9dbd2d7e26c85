"""The integrator on reference problems with known solutions (hydrodrive.integrate)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from numba import njit
from scipy.integrate import solve_ivp

from hydrodrive import integrate as I


@njit(cache=True)
def _linear(t, t_ref, y, args, dydt):
    A = args[0]
    for i in range(y.shape[0]):
        s = 0.0
        for j in range(y.shape[0]):
            s += A[i, j] * y[j]
        dydt[i] = s


@njit(cache=True)
def _vdp(t, t_ref, y, args, dydt):
    mu = args[0][0]
    dydt[0] = y[1]
    dydt[1] = mu * ((1.0 - y[0] * y[0]) * y[1] - y[0])


@njit(cache=True)
def _pieces(t, t_ref, y, args, dydt):
    # y' = u(t), u piecewise constant: the piece is chosen by t_ref, the segment's midpoint
    levels, edges = args[0], args[1]
    k = np.searchsorted(edges, t_ref)
    dydt[0] = levels[k]
    dydt[1] = -y[1] + levels[k]


# a lightly damped oscillator plus a slow decay: complex and real eigenvalues
A = np.array([[0.0, 1.0, 0.0], [-40.0, -0.4, 0.0], [0.0, 0.0, -0.5]])
Y0 = np.array([1.0, 0.0, 1.0])
T_END = 10.0


def _solve_linear(rtol, **kw):
    return I.integrate(_linear, (A,), Y0, np.array([[0.0, T_END, T_END / 2]]), rtol=rtol,
                       atol=np.full(3, rtol * 1e-2), method="rk45", **kw)


def test_observed_order_5_on_a_linear_system_against_expm():
    # fixed steps h = T/N (N one-step calls, first_step = h, a tolerance loose enough that
    # no step is rejected): the global error against exp(A·T)·y0 falls as h^5 for DOPRI5
    # (Hairer I, §II.5); the log-error slope is the observed order. The oscillator's error
    # is measured in its energy norm sqrt(40·e0² + e1²): its components alone oscillate with
    # the phase error.
    exact = scipy.linalg.expm(A * T_END) @ Y0
    ns = np.array([200, 400, 800, 1600])
    errs = []
    for n in ns:
        h = T_END / n
        y = Y0.copy()
        for k in range(n):
            run = I.integrate(_linear, (A,), y, np.array([[k * h, (k + 1) * h, 0.0]]),
                              rtol=10.0, atol=np.full(3, 10.0), method="rk45", first_step=h)
            assert run.counters["steps"] == 1 and run.counters["rejected"] == 0
            y = run.y
        e = y - exact
        errs.append((np.sqrt(40.0 * e[0] ** 2 + e[1] ** 2), abs(e[2])))
    errs = np.array(errs)
    for col, k in ((0, 4), (1, 3)):  # the decay's error reaches round-off (1e-17) at N = 1600
        slope = np.polyfit(np.log(T_END / ns[:k]), np.log(errs[:k, col]), 1)[0]
        print(f"\nobserved order {slope:.3f}, errors {errs[:, col]}")
        assert 4.9 < slope < 5.1
    # and with its own step control, the error follows the tolerance down to 1e-10
    for rtol in (1e-6, 1e-8, 1e-10):
        err = np.max(np.abs(_solve_linear(rtol).y - exact))
        assert err < 100 * rtol


def test_dense_output_is_the_order_4_interpolant_and_changes_no_step():
    # grid output: the same steps as storing every step, the samples at step ends are the
    # step states bit for bit, the samples in between within the interpolant's O(h^5) error
    steps = _solve_linear(1e-8)
    grid = np.linspace(0.0, T_END, 20_001)[1:]
    dense = _solve_linear(1e-8, grid=grid)
    assert dense.counters["steps"] == steps.counters["steps"]
    assert np.array_equal(dense.y, steps.y)
    common, i_d, i_s = np.intersect1d(dense.ts, steps.ts, return_indices=True)
    assert common.size >= 2
    assert np.array_equal(dense.ys[i_d], steps.ys[i_s])
    exact = np.array([scipy.linalg.expm(A * t) @ Y0 for t in dense.ts[1::50]])
    err_dense = np.max(np.abs(dense.ys[1::50] - exact))
    err_steps = np.max(np.abs(steps.ys - np.array([scipy.linalg.expm(A * t) @ Y0
                                                   for t in steps.ts])))
    print(f"\ndense {err_dense:.2e} vs at the steps {err_steps:.2e}")
    assert err_dense < 5 * err_steps


@pytest.mark.slow
def test_stiff_van_der_pol_through_the_stiffness_switch_against_radau():
    # y1'' - mu (1 - y1^2) y1' + y1 = 0 at mu = 1000 on its slow branch: |λ| ≈ 3·mu, so
    # DOPRI5 is held at its stability limit (h ≈ 1e-3 s) and Hairer's test switches "auto"
    # to the L-stable Rosenbrock pair; reference: scipy's Radau IIA at rtol 1e-9 with the
    # exact Jacobian (~20 s on the loaded 2-core host)
    mu = 1000.0
    t_end = 30.0
    y0 = np.array([2.0, 0.0])

    def f(t, y):
        return [y[1], mu * ((1 - y[0] ** 2) * y[1] - y[0])]

    def jac(t, y):
        return [[0.0, 1.0], [-2.0 * mu * y[0] * y[1] - mu, mu * (1.0 - y[0] ** 2)]]

    ref = solve_ivp(f, (0, t_end), y0, method="Radau", rtol=1e-9, atol=1e-11, jac=jac,
                    dense_output=True)
    checks = np.array([5.0, 10.0, 20.0, t_end])
    run = I.integrate(_vdp, (np.array([mu]),), y0, np.array([[0.0, t_end, t_end / 2]]),
                      rtol=1e-5, atol=np.full(2, 1e-5), method="auto", stiff_h=np.inf,
                      grid=checks)
    assert run.status == I.DONE
    c = run.counters
    assert c["stiff"] == 1 and c["jac"] > 0.9 * c["steps"]  # it switched, early
    err = np.max(np.abs(run.ys[1:, 0] - ref.sol(checks)[0]))
    print(f"\nVan der Pol mu=1000: {c['steps']} steps, {c['jac']} Jacobians, "
          f"max|Δy1| = {err:.2e}")
    # measured 2.0e-3 (y1 ≈ 1.9): the second-order pair's global error at rtol 1e-5
    assert err < 5e-3
    # without the switch (plain DOPRI5 at the same tolerance) the answer is as good
    plain = I.integrate(_vdp, (np.array([mu]),), y0, np.array([[0.0, t_end, t_end / 2]]),
                        rtol=1e-5, atol=np.full(2, 1e-5), method="rk45", grid=checks)
    assert plain.counters["jac"] == 0
    assert np.max(np.abs(plain.ys[1:, 0] - ref.sol(checks)[0])) < 5e-3


def test_restarts_land_exactly_on_the_breakpoints_of_a_forcing_with_jumps():
    edges = np.array([0.3, 0.7, 1.1, np.pi / 2])   # breakpoints [s]
    levels = np.array([1.0, -2.0, 0.5, 3.0, -1.0])
    bps = np.concatenate([[0.0], edges, [2.0]])
    seg = np.column_stack([bps[:-1], bps[1:], 0.5 * (bps[:-1] + bps[1:])])
    run = I.integrate(_pieces, (levels, edges), np.zeros(2), seg, rtol=1e-10,
                      atol=np.full(2, 1e-12))
    assert run.status == I.DONE
    for b in bps[1:]:
        assert b in run.ts          # every segment ends exactly on its breakpoint
    # y0 is piecewise linear: exact to round-off at every stored time
    pieces = np.searchsorted(bps, run.ts, side="left") - 1
    pieces = np.clip(pieces, 0, levels.size - 1)
    y_exact = np.array([np.sum(np.diff(np.clip(bps, 0, t)) * levels) for t in run.ts])
    np.testing.assert_allclose(run.ys[:, 0], y_exact, rtol=0, atol=1e-13)
    # y1' = -y1 + u: the solution across the jumps, closed form per piece
    y1 = 0.0
    for a, b, u in zip(bps[:-1], bps[1:], levels, strict=True):
        y1 = u + (y1 - u) * np.exp(-(b - a))
    assert run.y[1] == pytest.approx(y1, abs=1e-9)
    # the same forcing integrated over one segment (stepping over the jumps) is far worse
    one = I.integrate(_pieces, (levels, edges), np.zeros(2), np.array([[0.0, 2.0, 0.1]]),
                      rtol=1e-10, atol=np.full(2, 1e-12))
    assert abs(one.y[0] - y_exact[-1]) > 1e-3


@pytest.mark.parametrize("budget", [1, 7, 1000])
def test_pausing_changes_no_step(budget):
    # the compiled loop returns every `budget` attempted steps and at pause times; resumed,
    # it continues with the same step, error history and stiffness state: bit-identical
    full = _solve_linear(1e-9)
    calls = []
    paused = _solve_linear(1e-9, budget=budget, pause_times=np.linspace(0.1, 9.9, 37),
                           on_pause=calls.append)
    assert len(calls) >= 37
    assert np.array_equal(full.ts, paused.ts) and np.array_equal(full.ys, paused.ys)
    assert tuple(full.counters) == tuple(paused.counters)


def test_hydrodrive_run_and_simulate_are_bit_identical(tmp_path):
    # `hydrodrive run` always passes a progress callback (and the example a wall-time
    # limit); they pause the compiled loop between steps and change no step
    import subprocess
    import sys
    from pathlib import Path

    import pandas as pd

    import hydrodrive as hd
    from hydrodrive.scenario import load_scenario

    example = Path(__file__).resolve().parents[1] / "examples" / "square.toml"
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "hydrodrive", "run", str(example), "-o",
                           str(out), "--format", "parquet"], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    cli = pd.read_parquet(out / "timeseries.parquet")
    sc = load_scenario(example)
    settings = {k: v for k, v in sc.settings.items() if k != "max_wall_time"}
    api = hd.simulate(sc.drive, sc.command, sc.t_end, **settings)
    assert len(cli) == api.t.size
    for name in ("t", "x", "v", "p1", "p2", "ple", "xs"):
        assert np.array_equal(cli[name].to_numpy(), getattr(api, name)), name


@pytest.mark.parametrize("seed", range(5))
def test_rosenbrock_lu_solves_like_lapack(seed):
    """The Rosenbrock step's own LU (partial pivoting) against numpy's LAPACK solve, on
    matrices that need row interchanges (a tiny leading pivot)."""
    from hydrodrive.integrate.rosenbrock import lu_factor, lu_solve

    rng = np.random.default_rng(seed)
    n = 7
    a = rng.normal(size=(n, n))
    a[0, 0] = 1e-12  # forces a pivot swap on the first column
    b = rng.normal(size=n)
    lu, piv, x = a.copy(), np.zeros(n, dtype=np.int64), b.copy()
    lu_factor(lu, piv)
    lu_solve(lu, piv, x)
    np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)
    assert piv[0] != 0
