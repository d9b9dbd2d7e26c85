"""The generalised (Leaney) actuator: one pressure state PLE (paper eqs 16-26;
docs/models.md, "The two models").

Pressures are measured from tank (the paper's eqs 17-22 take PT = 0): ``ps`` here is
Ps − PT and the returned chamber pressures are relative to PT.
"""

from __future__ import annotations

from numba import njit

from hydrodrive.physics.orifice import orifice_flow, transition_pressure


@njit(cache=True, error_model="numpy")
def chamber_pressures(ple: float, x: float, gamma: float, ps: float) -> tuple[float, float]:
    """Chamber pressures from the effective load pressure (eqs 21-22).

    Parameters
    ----------
    ple : float
        Effective load pressure (P1·A1 − P2·A2)/AE [Pa] (eq 16).
    x : float
        X factor [-] (1 extending, γ² retracting, between them in the underlap).
    gamma : float
        Area ratio A1/A2 [-].
    ps : float
        Supply pressure above tank [Pa].

    Returns
    -------
    (P1, P2) above tank [Pa].
    """
    ig3 = 1.0 / (1.0 + gamma * gamma * gamma)  # (a parameter: ready before the state is)
    h = 0.5 * (1.0 + gamma) * ple
    return (x * ps + gamma * gamma * h) * ig3, (x * gamma * ps - h) * ig3


@njit(cache=True, error_model="numpy")
def load_flow(
    av1: float, av2: float, p2: float, gamma: float, ps: float, cd: float, rho: float,
    p_tr: float, k_re: float = 0.0,
) -> float:
    """Effective load flow QLE [m^3/s] (eq 26).

    Eq 26 is (1+γ)/2 times the rod-side flow Q2 of eq 7 at the P2 of eq 22 (its two square
    roots are √((1+γ³)·P2) and √((1+γ³)·(Ps − P2))); it is evaluated in that form so that the
    same laminar-blended orifice law as the fundamental model applies.

    Parameters
    ----------
    av1, av2 : float
        Port openings Av1 (P→A, B→T) and Av2 (A→T, P→B) [m^2].
    p2 : float
        Rod-side pressure above tank from eq 22 [Pa].
    gamma : float
        Area ratio [-].
    ps : float
        Supply pressure above tank [Pa].
    cd, rho, p_tr : float
        Discharge coefficient [-], density [kg/m^3], laminar transition pressure [Pa].
    k_re : float
        Reynolds-number transition coefficient [Pa·m^4] (physics/orifice.py
        ``transition_pressure``); 0: the fixed ``p_tr``.
    """
    if k_re == 0.0:
        q2 = orifice_flow(av1, p2, cd, rho, p_tr) - orifice_flow(av2, ps - p2, cd, rho, p_tr)
        return 0.5 * (1.0 + gamma) * q2
    q2 = (orifice_flow(av1, p2, cd, rho, transition_pressure(av1, p_tr, k_re))
          - orifice_flow(av2, ps - p2, cd, rho, transition_pressure(av2, p_tr, k_re)))
    return 0.5 * (1.0 + gamma) * q2


@njit(cache=True, error_model="numpy")
def ple_rhs(
    qle: float,
    v: float,
    ae: float,
    gamma: float,
    v1: float,
    v2: float,
    b1: float,
    b2: float,
    ps: float,
    dxdt: float,
) -> float:
    """dPLE/dt [Pa/s] (eqs 23-24, with the optional X-rate term of docs/models.md).

    With one bulk modulus B and ``dxdt = 0`` this is eq 23, dPLE/dt = 4B/VTE·(QLE − AE·v)
    with VTE = (1+γ)(γ²V1 + V2)/(1+γ³) (eq 24). Chamber volumes are weighted by their own
    effective bulk moduli (V1/B1, V2/B2), which reduces to eq 24 when B1 = B2. A non-zero
    ``dxdt`` adds the compressibility flow of the moving X that eqs 23-24 leave out:
    −(V1/B1 − γ·V2/B2)·Ps·dX/dt, derived from eqs 10-15 and 21-22 without holding X constant.

    Parameters
    ----------
    qle : float
        Effective load flow [m^3/s] (eq 26).
    v : float
        Piston velocity [m/s].
    ae : float
        Effective area (A1 + A2)/2 [m^2] (eq 16).
    gamma : float
        Area ratio [-].
    v1, v2 : float
        Chamber volumes [m^3].
    b1, b2 : float
        Effective bulk moduli [Pa].
    ps : float
        Supply pressure above tank [Pa].
    dxdt : float
        Rate of change of X [1/s]; 0 reproduces the paper.
    """
    # c1 = V1/B1, c2 = V2/B2 multiplied through by B1·B2: one division on the state's chain
    c1 = v1 * b2
    c2 = v2 * b1
    num = (2.0 * (1.0 + gamma * gamma * gamma) * (qle - ae * v) * (b1 * b2)
           - (c1 - gamma * c2) * ps * dxdt)
    return num / (0.5 * (1.0 + gamma) * (gamma * gamma * c1 + c2))
