"""The paper's Fig 11: the four Ferrari roots across the underlap, the physical X, the eq 48
band and the quartic's error (rounding and root choice).

Drawn with matplotlib's object API (:class:`matplotlib.figure.Figure`): no pyplot, no
``matplotlib.use``, nothing in the user's matplotlib session changes. The report
(``hydrodrive reproduce``) and ``hydrodrive xfactor plot`` draw the same figure from here.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from hydrodrive.errors import ParameterError
from hydrodrive.xfactor import paper
from hydrodrive.xfactor.tables import fig11_data

#: File formats :func:`plot_fig11` writes, chosen by the file's suffix.
FORMATS = ("png", "svg", "pdf")
DPI = 110
"""Resolution of PNG output [dots per inch]."""


def fig11_figure(d: dict, gamma: float, underlap: float):
    """Fig 11 as a new :class:`matplotlib.figure.Figure` from :func:`fig11_data` output.

    Panels: (a) real parts of X1..X4 (eq 43); (b) the physical X (exact, numerical, the
    quartic with the eq 48 rule); (c) a zoom onto the eq 48 band, sampled densely; (d) the
    quartic's error split into rounding (float64 vs polished) and root choice (polished vs
    exact), on a log scale. Spool positions in µm; ``gamma`` = A1/A2 [-] and ``underlap``
    u [m] are the values ``d`` was computed for.
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    u_um = underlap * 1e6
    s_star, s48 = float(d["s_star"]), float(d["s_eq48"])
    xs_star, xs48 = s_star * u_um, s48 * u_um
    fig = Figure(figsize=(10.0, 7.6), layout="constrained")
    axes = fig.subplot_mosaic([["a", "b"], ["c", "d"]])
    ax_a, ax_b, ax_c, ax_d = (axes[k] for k in "abcd")
    xs = d["s"] * u_um
    for i, ls in enumerate(["-", "--", "-.", ":"]):
        ax_a.plot(xs, d["roots"][:, i].real, ls=ls, lw=1.3, label=f"X{i + 1}")
    ax_b.plot(xs, d["X_exact"], color="C0", lw=1.8, label="exact closed form")
    step = max(1, xs.size // 40)
    ax_b.plot(xs[::step], d["X_numerical"][::step], "o", color="C1", ms=3.0,
              label="numerical (eq 25)")
    ax_b.plot(xs, d["X_quartic"], color="C3", lw=0.9, ls="--", label="quartic + eq 48 rule")
    bx = d["band_s"] * u_um
    ax_c.plot(bx, d["band_X_exact"], color="C0", lw=1.8, label="exact X (physical root)")
    ax_c.plot(bx, d["band_X_quartic"], color="C3", lw=1.2, ls="--",
              label="quartic + eq 48 (float64)")
    bstep = max(1, bx.size // 50)
    ax_c.plot(bx[::bstep], d["band_X_quartic_polished"][::bstep], "s", color="C4", ms=3.0,
              mfc="none", label="quartic + eq 48, polished")
    for ax in (ax_a, ax_b, ax_c):
        ax.axvline(xs_star, color="k", lw=0.8, label="exact switch s*")
        ax.axvline(xs48, color="r", lw=0.8, ls="--", label="eq 48 switch")
        ax.set_xlabel("spool displacement xs [µm]")
        ax.legend(fontsize=7)
    for ax in (ax_a, ax_b, ax_c, ax_d):
        ax.xaxis.set_major_locator(MaxNLocator(6))
    pad = 0.15 * abs(xs48 - xs_star)
    ax_c.set_xlim(min(xs_star, xs48) - pad, max(xs_star, xs48) + pad)
    lo, hi = sorted((1.0, gamma * gamma))
    ax_a.set_ylim(lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo))
    ax_b.set_ylim(ax_a.get_ylim())
    for ax in (ax_a, ax_c):
        ax.set_ylabel("X [-]")
    in_band = int(np.sum((d["s"] >= min(s_star, s48)) & (d["s"] < max(s_star, s48))))
    ax_a.set_title(f"(a) the four roots of eq 42 (real parts), γ = {gamma:.4g}")
    ax_b.set_title("(b) the physical X")
    ax_c.set_title(f"(c) zoom: the eq 48 band, {bx.size} points "
                   f"({in_band} of (b)'s {xs.size} fall in it)")
    s_all = np.concatenate([d["s"], d["band_s"]])
    order = np.argsort(s_all)
    q = np.concatenate([d["X_quartic"], d["band_X_quartic"]])[order]
    p = np.concatenate([d["X_quartic_polished"], d["band_X_quartic_polished"]])[order]
    e = np.concatenate([d["X_exact"], d["band_X_exact"]])[order]
    floor = 1e-17  # |ΔX| = 0 drawn at the floor of the log axis
    ax_d.semilogy(s_all[order] * u_um, np.abs(q - p) + floor, color="C3", lw=0.9,
                  label="rounding: |float64 quartic − polished|")
    ax_d.semilogy(s_all[order] * u_um, np.abs(p - e) + floor, color="C4", lw=1.2,
                  label="root choice: |polished − exact|")
    ax_d.set_ylim(floor, 1.0)
    ax_d.set_xlabel("spool displacement xs [µm]")
    ax_d.set_ylabel("|ΔX| [-]")
    ax_d.set_title("(d) the quartic's error: rounding and root choice")
    ax_d.legend(fontsize=7, loc="upper center")
    for ax in (ax_a, ax_b, ax_c, ax_d):
        ax.grid(True, lw=0.4, alpha=0.6)
    return fig


def plot_fig11(
    path: str | os.PathLike,
    gamma: float = paper.GAMMA,
    underlap: float = paper.UNDERLAP,
    n: int = 401,
) -> Path:
    """Draw Fig 11 to ``path``, in the format its suffix names (.png, .svg or .pdf).

    Parameters
    ----------
    path : path-like
        Output file; written atomically (temporary file in the same folder, then
        ``os.replace``).
    gamma : float
        Area ratio A1/A2 [-].
    underlap : float
        Underlap u [m].
    n : int
        Number of spool positions [-] (plus 2001 inside the eq 48 band).

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ParameterError
        If the suffix is not one of :data:`FORMATS`, or a parameter is out of range.
    """
    out = Path(path)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ParameterError("output", str(path), "must end in " + ", ".join(
            "." + f for f in FORMATS) + " (the format is taken from the suffix)")
    fig = fig11_figure(fig11_data(gamma, underlap, n), gamma, underlap)
    fd, tmp = tempfile.mkstemp(prefix="." + out.name + ".", suffix=".tmp",
                               dir=out.parent if str(out.parent) else ".")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=DPI, format=fmt, metadata={"Software": None} if fmt == "png"
                    else None)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out
