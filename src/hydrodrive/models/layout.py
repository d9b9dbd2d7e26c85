"""Index layout of the packed arrays that link a Drive into the compiled right-hand side.

The state vector ``y`` (length ``N_STATES``) is the same for both models:

==========  =================================  ======================================
index       generalised model                  fundamental model
==========  =================================  ======================================
S_XS        spool position xs [m]              same
S_VS        spool velocity [m/s] (order 2)     same
S_X         piston position x [m]              same
S_V         piston velocity v [m/s]            same
S_PA        effective load pressure PLE [Pa]   piston-side pressure P1 [Pa]
S_PB        (unused, stays 0)                  rod-side pressure P2 [Pa]
S_IE        controller integral [m·s or m]     same
==========  =================================  ======================================

``P`` holds the float parameters in SI, ``IP`` the integer switches. Module-level ints are
compile-time constants inside numba code.
"""

from __future__ import annotations

# state vector
S_XS, S_VS, S_X, S_V, S_PA, S_PB, S_IE = range(7)
N_STATES = 7

# float parameters
(
    P_GAIN, P_SSTROKE, P_TAU, P_WN, P_ZETA,
    P_W, P_LAP_PA, P_LAP_BT, P_LAP_AT, P_LAP_PB, P_CLEAR,
    P_RHO, P_CD, P_PTR, P_BULK, P_AIR, P_PCAV,
    P_A1, P_A2, P_STROKE, P_V01, P_V02, P_KLEAK, P_KSTOP, P_CSTOP,
    P_MASS, P_VISC, P_COUL, P_STAT, P_VSTR, P_VSMOOTH, P_FEXT,
    P_PS, P_PT, P_GAMMA, P_AE,
) = range(36)
N_P = 36

# integer switches
I_MODEL, I_XMETHOD, I_ORDER, I_XRATE, I_FSIGNAL = range(5)
N_IP = 5

# outputs, in the order of Result's fields after t
OUTPUTS = ("u", "xs", "av1", "av2", "X", "x", "v", "p1", "p2", "ple", "q1", "q2")
(O_U, O_XS, O_AV1, O_AV2, O_X, O_POS, O_VEL, O_P1, O_P2, O_PLE, O_Q1, O_Q2) = range(12)
N_OUT = 12

MODELS = {"generalised": 0, "fundamental": 1}
