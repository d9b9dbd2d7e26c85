"""The paper's published X-factor numbers, as data, in one place.

Source: "Analysis of Underlapped Symmetrically Ported Valve Controlled Asymmetric Cylinder
Drive" (the project's reference paper), Table 1 and Table 2, and eq 48. Used by the tests,
the CLI and the reproduce report; nothing here is computed.
"""

from __future__ import annotations

#: Area ratio of the paper's rig, γ = A1/A2 = 11.43/5.8 [-] (§2, Table 1).
GAMMA = 11.43 / 5.8
#: Underlap of the paper's Moog valve [m] (4.5 µm, §2).
UNDERLAP = 4.5e-6
#: Relative precision of the paper's numerically solved X (MATLAB fsolve), Table 1 [-].
TABLE1_RTOL = 1e-8

#: Table 1: (spool displacement xs [mm], X [-] by fsolve, root named by the paper).
TABLE1: tuple[tuple[float, float, str], ...] = (
    (-0.0045, 3.883617722, "X4"),
    (-0.004404, 3.867534491, "X4"),
    (-0.004296, 3.848941124, "X4"),
    (-0.004101, 3.814000308, "X4"),
    (-0.0009, 2.963117621, "X4"),
    (-0.000753, 2.911892307, "X4"),
    (-0.000735, 2.905559937, "X1"),
    (0.0, 2.637188916, "X1"),
    (0.0012, 2.172727301, "X1"),
    (0.00255, 1.65272018, "X1"),
    (0.004101, 1.119970977, "X1"),
    (0.0042, 1.0894822, "X1"),
    (0.004302, 1.058563937, "X1"),
    (0.00441, 1.026380398, "X1"),
    (0.0045, 1.0, "X1"),
)

#: Table 2: (γ [-], share of the underlap on root X4 [-], share on X1 [-]), as printed
#: (percentages divided by 100; precision as printed: 2 to 4 digits).
TABLE2: tuple[tuple[float, float, float], ...] = (
    (1.5, 0.46, 0.54),
    (1.9707, 0.4167, 0.5833),
    (2.5, 0.39, 0.61),
    (3.0, 0.37, 0.63),
    (4.0, 0.333, 0.667),
)

#: eq 48: X1 share = c3·γ³ + c2·γ² + c1·γ + c0 (MATLAB CFTOOL fit to Table 2).
EQ48_COEFFICIENTS = (0.00999, -0.09352, 0.3228, 0.2328)
