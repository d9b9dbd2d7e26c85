"""Butcher tableaus of the explicit embedded Runge-Kutta pairs compared by ``bench methods``.

Each pair is data: ``A`` (s×s, strictly lower triangular), ``b`` (the propagated solution),
``c`` and the error weights ``e`` (length s+1: the s stages, then dy/dt at the new state,
which a non-FSAL pair evaluates anyway as the next step's first stage), for the one
generic stepper of :mod:`hydrodrive.bench.methods`. Only the bench imports this module.

Sources (coefficients as published; the test suite checks row sums = c and the observed
orders of solution and error estimate, tests/test_bench_methods.py):

* ``dopri5`` — Dormand & Prince (1980), the production pair
  (:mod:`hydrodrive.integrate.dopri5`; Hairer, Nørsett & Wanner I, §II.5, Table 5.2).
* ``tsit5`` — Ch. Tsitouras, "Runge-Kutta pairs of order 5(4) satisfying only the first
  column simplifying assumption", Comput. Math. Appl. 62 (2011) 770-775, Table 1
  (the double-precision values of OrdinaryDiffEq.jl's ``Tsit5`` tableau).
* ``bs5`` — P. Bogacki & L. F. Shampine, "An efficient Runge-Kutta (4,5) pair",
  Comput. Math. Appl. 32(6) (1996) 15-28: 8 stages (FSAL) and their two error
  estimates, the step accepted when both pass (exact rationals of the paper).
* ``vern6``, ``vern7`` — J. H. Verner, "Numerically optimal Runge-Kutta pairs with
  interpolants", Numer. Algorithms 53 (2010) 383-396, the "efficient" 6(5) (9 stages,
  FSAL) and 7(6) (10 stages) pairs from Verner's site; their lazy interpolants cost
  extra stages only when output between steps is asked for, which this bench does not.
* ``dop853`` — Hairer's ``dop853`` (Hairer, Nørsett & Wanner I, §II.10): 12 stages and
  its combined 5th/3rd-order error estimate, the arrays of
  ``scipy.integrate._ivp.dop853_coefficients``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction as Fr

import numpy as np

#: error estimate: one embedded pair / the larger of two (bs5) / dop853's 5th-3rd blend
ERR_SINGLE, ERR_MAX2, ERR_DOP853 = 0, 1, 2


@dataclass(frozen=True)
class Tableau:
    """One explicit embedded pair.

    Attributes
    ----------
    name : str
    A : ndarray, shape (s, s)
        Stage coefficients [-].
    b : ndarray, shape (s,)
        Weights of the propagated solution [-].
    c : ndarray, shape (s,)
        Nodes [-] (fractions of the step).
    e : ndarray, shape (s + 1,)
        Error weights [-] on the stages and on dy/dt at the new state.
    e2 : ndarray, shape (s + 1,)
        Second error weights (``ERR_MAX2``: bs5's second estimate; ``ERR_DOP853``: the
        3rd-order estimate); zeros otherwise.
    err_mode : int
        ERR_SINGLE, ERR_MAX2 or ERR_DOP853.
    order : int
        Order of the propagated solution (the q of the step-size control).
    order_embedded : int
        Order of the embedded solution (local error estimate O(h^(order_embedded+1))).
    source : str
    """

    name: str
    A: np.ndarray
    b: np.ndarray
    c: np.ndarray
    e: np.ndarray
    e2: np.ndarray
    err_mode: int
    order: int
    order_embedded: int
    source: str

    @property
    def stages(self) -> int:
        """Stages s [-]."""
        return self.b.shape[0]

    @property
    def fsal(self) -> bool:
        """True when the last stage is dy/dt at the new state (first same as last)."""
        return bool(self.c[-1] == 1.0 and np.array_equal(self.A[-1], self.b))

    @property
    def evals_per_step(self) -> int:
        """RHS evaluations per accepted step [-] (the first stage is the last step's)."""
        return self.stages - 1 if self.fsal else self.stages

    def stability(self, z):
        """Stability function R(z) = 1 + z·bᵀ(I − zA)⁻¹·1 [-] at complex z = h·λ [-]."""
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        s = self.stages
        out = np.empty(z.shape, dtype=complex)
        one = np.ones(s)
        for i, zi in enumerate(z.ravel()):
            out.flat[i] = 1.0 + zi * self.b @ np.linalg.solve(np.eye(s) - zi * self.A, one)
        return out

    def stability_boundary(self, angle: float = np.pi / 2, r_max: float = 10.0,
                           n: int = 20_001) -> float:
        """Largest r [-] with |R(r'·e^{i·angle})| <= 1 for all 0 < r' <= r: the stability
        interval along the ray of angle [rad] (π/2: the imaginary axis)."""
        r = np.linspace(0.0, r_max, n)[1:]
        g = np.abs(self.stability(r * np.exp(1j * angle)))
        bad = np.nonzero(g > 1.0 + 1e-12)[0]
        if bad.size == 0:
            return float(r_max)
        if bad[0] == 0:
            return 0.0
        lo, hi = r[bad[0] - 1], r[bad[0]]
        for _ in range(60):  # bisection on |R| = 1 between the last good and first bad r
            mid = 0.5 * (lo + hi)
            if abs(self.stability(mid * np.exp(1j * angle))[0]) > 1.0 + 1e-12:
                hi = mid
            else:
                lo = mid
        return float(lo)


def _lower(rows, s: int) -> np.ndarray:
    """A (s×s) from its rows below the diagonal (row i lists a_i1..a_i,i-1)."""
    a = np.zeros((s, s))
    for i, row in enumerate(rows, start=1):
        a[i, :len(row)] = [float(v) for v in row]
    return a


def _vec(vals, s: int) -> np.ndarray:
    v = np.zeros(s)
    v[:len(vals)] = [float(x) for x in vals]
    return v


def dopri5() -> Tableau:
    """Dormand-Prince 5(4), 7 stages FSAL: the production pair's coefficients."""
    from hydrodrive.integrate import dopri5 as d

    rows = [[d.A21], [d.A31, d.A32], [d.A41, d.A42, d.A43], [d.A51, d.A52, d.A53, d.A54],
            [d.A61, d.A62, d.A63, d.A64, d.A65], [d.A71, 0.0, d.A73, d.A74, d.A75, d.A76]]
    b = _vec([d.A71, 0.0, d.A73, d.A74, d.A75, d.A76, 0.0], 7)
    e = _vec([d.E1, 0.0, d.E3, d.E4, d.E5, d.E6, d.E7, 0.0], 8)
    return Tableau("dopri5", _lower(rows, 7), b, _vec([0, d.C2, d.C3, d.C4, d.C5, 1, 1], 7),
                   e, np.zeros(8), ERR_SINGLE, 5, 4,
                   "Dormand & Prince 1980; Hairer, Nørsett & Wanner I, Table 5.2")


def tsit5() -> Tableau:
    """Tsitouras 5(4), 7 stages FSAL (Comput. Math. Appl. 62 (2011) 770, Table 1)."""
    rows = [
        [0.161],
        [-0.008480655492356989, 0.335480655492357],
        [2.8971530571054935, -6.359448489975075, 4.3622954328695815],
        [5.325864828439257, -11.748883564062828, 7.4955393428898365, -0.09249506636175525],
        [5.86145544294642, -12.92096931784711, 8.159367898576159, -0.071584973281401,
         -0.028269050394068383],
        [0.09646076681806523, 0.01, 0.4798896504144996, 1.379008574103742,
         -3.290069515436081, 2.324710524099774],
    ]
    b = _vec(rows[-1] + [0.0], 7)
    e = _vec([-0.00178001105222577714, -0.0008164344596567469, 0.007880878010261995,
              -0.1447110071732629, 0.5823571654525552, -0.45808210592918697,
              0.015151515151515152, 0.0], 8)
    c = _vec([0.0, 0.161, 0.327, 0.9, 0.9800255409045097, 1.0, 1.0], 7)
    return Tableau("tsit5", _lower(rows, 7), b, c, e, np.zeros(8), ERR_SINGLE, 5, 4,
                   "Tsitouras, Comput. Math. Appl. 62 (2011) 770-775")


def bs5() -> Tableau:
    """Bogacki-Shampine 5(4), 8 stages FSAL, two error estimates (Comput. Math. Appl.
    32(6) (1996) 15-28), as exact rationals."""
    rows = [
        [Fr(1, 6)],
        [Fr(2, 27), Fr(4, 27)],
        [Fr(183, 1372), Fr(-162, 343), Fr(1053, 1372)],
        [Fr(68, 297), Fr(-4, 11), Fr(42, 143), Fr(1960, 3861)],
        [Fr(597, 22528), Fr(81, 352), Fr(63099, 585728), Fr(58653, 366080), Fr(4617, 20480)],
        [Fr(174197, 959244), Fr(-30942, 79937), Fr(8152137, 19744439), Fr(666106, 1039181),
         Fr(-29421, 29068), Fr(482048, 414219)],
        [Fr(587, 8064), 0, Fr(4440339, 15491840), Fr(24353, 124800), Fr(387, 44800),
         Fr(2152, 5985), Fr(7267, 94080)],
    ]
    b = _vec(rows[-1] + [0], 8)
    e = _vec([Fr(-3817, 1959552), 0, Fr(140181, 15491840), Fr(-4224731, 272937600),
              Fr(8557, 403200), Fr(-57928, 4363065), Fr(-23930231, 4366535040),
              Fr(3293, 556956), 0], 9)
    e2 = _vec([Fr(-3, 1280), 0, Fr(6561, 632320), Fr(-343, 20800), Fr(243, 12800),
               Fr(-1, 95)], 9)
    c = _vec([0, Fr(1, 6), Fr(2, 9), Fr(3, 7), Fr(2, 3), Fr(3, 4), 1, 1], 8)
    return Tableau("bs5", _lower(rows, 8), b, c, e, e2, ERR_MAX2, 5, 4,
                   "Bogacki & Shampine, Comput. Math. Appl. 32(6) (1996) 15-28")


def vern6() -> Tableau:
    """Verner's efficient 6(5), 9 stages FSAL (Numer. Algorithms 53 (2010) 383)."""
    rows = [
        [0.06],
        [0.019239962962962962, 0.07669337037037037],
        [0.035975, 0.0, 0.107925],
        [1.3186834152331484, 0.0, -5.042058063628562, 4.220674648395414],
        [-41.87259166432751, 0.0, 159.43256216313748, -122.11921356501004,
         5.531743066200053],
        [-54.430156935316504, 0.0, 207.06725136501848, -158.61081378459,
         6.991816585950242, -0.01859723106220323],
        [-54.66374178728198, 0.0, 207.95280625538936, -159.2889574744995,
         7.018743740796944, -0.018338785905045722, -0.0005119484997882099],
        [0.03438957868357036, 0.0, 0.0, 0.25826245556335037, 0.4209371189673537,
         4.40539646966931, -176.48311902429865, 172.36413340141507],
    ]
    b = _vec(rows[-1] + [0.0], 9)
    e = _vec([0.008623404282200854, 0.0, 0.0, -0.019434029953152708, 0.028450072588037983,
              -2.1097110610652914, 103.45854289996397, -101.39980461914912,
              0.03333333333333333, 0.0], 10)
    c = _vec([0.0, 0.06, 0.09593333333333333, 0.1439, 0.4973, 0.9725, 0.9995, 1.0, 1.0], 9)
    return Tableau("vern6", _lower(rows, 9), b, c, e, np.zeros(10), ERR_SINGLE, 6, 5,
                   "Verner, Numer. Algorithms 53 (2010) 383-396, efficient 6(5)")


def vern7() -> Tableau:
    """Verner's efficient 7(6), 10 stages, not FSAL (Numer. Algorithms 53 (2010) 383)."""
    rows = [
        [0.005],
        [-1.07679012345679, 1.185679012345679],
        [0.04083333333333333, 0.0, 0.1225],
        [0.6389139236255726, 0.0, -2.455672638223657, 2.272258714598084],
        [-2.6615773750187572, 0.0, 10.804513886456137, -8.3539146573962, 0.820487594956657],
        [6.067741434696772, 0.0, -24.711273635911088, 20.427517930788895,
         -1.9061579788166472, 1.006172249242068],
        [12.054670076253203, 0.0, -49.75478495046899, 41.142888638604674,
         -4.461760149974004, 2.042334822239175, -0.09834843665406107],
        [10.138146522881808, 0.0, -42.6411360317175, 35.76384003992257,
         -4.3480228403929075, 2.0098622683770357, 0.3487490460338272,
         -0.27143900510483127],
        [-45.030072034298676, 0.0, 187.3272437654589, -154.02882369350186,
         18.56465306347536, -7.141809679295079, 1.3088085781613787],
    ]
    b = _vec([0.04715561848627222, 0.0, 0.0, 0.25750564298434153, 0.26216653977412624,
              0.15216092656738558, 0.4939969170032485, -0.29430311714032503,
              0.08131747232495111, 0.0], 10)
    e = _vec([0.002547011879931045, 0.0, 0.0, -0.00965839487279575, 0.04206470975639691,
              -0.0666822437469301, 0.2650097464621281, -0.29430311714032503,
              0.08131747232495111, -0.02029518466335628, 0.0], 11)
    c = _vec([0.0, 0.005, 0.10888888888888888, 0.16333333333333333, 0.4555,
              0.6095094489978381, 0.884, 0.925, 1.0, 1.0], 10)
    return Tableau("vern7", _lower(rows, 10), b, c, e, np.zeros(11), ERR_SINGLE, 7, 6,
                   "Verner, Numer. Algorithms 53 (2010) 383-396, efficient 7(6)")


def dop853() -> Tableau:
    """Hairer's DOP853: 12 stages, 5th/3rd-order error blend (scipy's coefficient arrays)."""
    from scipy.integrate._ivp import dop853_coefficients as d

    s = d.N_STAGES
    return Tableau("dop853", np.array(d.A[:s, :s], dtype=float), np.array(d.B, dtype=float),
                   np.array(d.C[:s], dtype=float), np.array(d.E5, dtype=float),
                   np.array(d.E3, dtype=float), ERR_DOP853, 8, 5,
                   "Hairer's dop853 (Hairer, Nørsett & Wanner I, §II.10), via scipy")


#: the pairs, by name, in the order of the bench's table
TABLEAUS = {"dopri5": dopri5, "tsit5": tsit5, "bs5": bs5, "vern6": vern6, "vern7": vern7,
            "dop853": dop853}
