"""Benchmark of the X-factor methods: ns per evaluation, best of several runs.

Points are spread over the underlap (-0.99 <= xs/u <= 0.99), where the numerical solve
works hardest; every compiled function is called once before timing (compilation or cache
load), and each figure is the best of ``repeat`` runs.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from hydrodrive.xfactor import kernels as k
from hydrodrive.xfactor import paper


@numba.njit(cache=True)
def _loop(av1, av2, gamma, code):
    acc = 0.0
    for i in range(av1.size):
        acc += k.x_by_method(av1[i], av2[i], gamma, code)
    return acc


@numba.njit(cache=True)
def _loop_exact(av1, av2, gamma):
    acc = 0.0
    for i in range(av1.size):
        acc += k.x_exact(av1[i], av2[i], gamma)
    return acc


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(
    n: int = 1_000_000, n_fsolve: int = 2_000, repeat: int = 5, gamma: float = paper.GAMMA
) -> list[dict]:
    """Time every method; return rows ``name``, ``n``, ``ns_per_eval``, ``evals_per_s``,
    ``ratio_to_exact_loop`` (how many times slower than the exact kernel in a loop)."""
    from scipy.optimize import fsolve

    from hydrodrive.xfactor import x_factor

    s = np.linspace(-0.99, 0.99, n)
    av1, av2 = 1.0 + s, 1.0 - s
    out = np.empty(n)
    # warm up (compile or load the cache)
    x_factor(av1[:10], av2[:10], gamma)
    k.exact_ufunc(av1[:10], av2[:10], gamma, out=out[:10])
    k.exact_fill(av1[:10], av2[:10], gamma, out[:10])
    _loop_exact(av1[:10], av2[:10], gamma)
    for code in k.METHOD_CODES.values():
        _loop(av1[:10], av2[:10], gamma, code)

    rows = []

    def add(name, n_eval, seconds):
        rows.append({"name": name, "n": n_eval, "ns_per_eval": seconds / n_eval * 1e9})

    add(
        "exact, x_factor() vectorised (with validation)",
        n,
        _best(lambda: x_factor(av1, av2, gamma), repeat),
    )
    add(
        "exact, compiled array kernel (exact_fill, checks fused)",
        n,
        _best(lambda: k.exact_fill(av1, av2, gamma, out), repeat),
    )
    add(
        "exact, numpy ufunc (the path of an array gamma)",
        n,
        _best(lambda: k.exact_ufunc(av1, av2, gamma, out=out), repeat),
    )
    add(
        "exact, scalar kernel in a compiled loop (calls summed, no SIMD)",
        n,
        _best(lambda: _loop_exact(av1, av2, gamma), repeat),
    )
    n_q = max(n // 10, 1)
    for name, code in (("quartic", 1), ("quartic-polished", 4), ("quartic-exact", 2),
                       ("numerical (Brent, compiled)", 3)):
        add(
            f"{name}, scalar kernel in a compiled loop",
            n_q,
            _best(
                lambda code=code: _loop(av1[: n_q * 10 : 10], av2[: n_q * 10 : 10], gamma, code),
                repeat,
            ),
        )

    sf = np.linspace(-0.99, 0.99, n_fsolve)
    a1f, a2f = 1.0 + sf, 1.0 - sf
    kk = 1.0 + gamma**3

    def eq25(x, a1, a2):  # eq 25, Python, as the paper's fsolve call sees it
        x = x[0]
        return [
            a1 * np.sqrt(kk - x)
            - a2 * np.sqrt(x)
            - gamma * (a1 * np.sqrt(x * gamma) - a2 * np.sqrt(kk - x * gamma))
        ]

    x0 = 0.5 * (1.0 + gamma * gamma)

    def fsolve_all():
        for i in range(n_fsolve):
            fsolve(eq25, [x0], args=(a1f[i], a2f[i]), xtol=1e-10)

    add("scipy fsolve per point (Python loop)", n_fsolve, _best(fsolve_all, max(1, repeat // 2)))
    ref = next(r["ns_per_eval"] for r in rows if r["name"].startswith("exact, scalar"))
    vec = next(r["ns_per_eval"] for r in rows if r["name"].startswith("exact, x_factor"))
    for r in rows:
        r["evals_per_s"] = 1e9 / r["ns_per_eval"]
        r["ratio_to_exact_loop"] = r["ns_per_eval"] / ref
        r["ratio_to_exact_vectorised"] = r["ns_per_eval"] / vec
    return rows
