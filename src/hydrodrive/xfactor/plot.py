"""The paper's Fig 11: the four Ferrari roots across the underlap, and the physical X."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from hydrodrive.xfactor import paper
from hydrodrive.xfactor.tables import fig11_data


def plot_fig11(
    path: str | os.PathLike,
    gamma: float = paper.GAMMA,
    underlap: float = paper.UNDERLAP,
    n: int = 401,
) -> Path:
    """Draw Fig 11 (a: real parts of X1..X4 of eq 43; b: physical X) to ``path`` (PNG).

    Parameters
    ----------
    path : path-like
        Output file [-]; written atomically (temporary file in the same folder, then
        ``os.replace``).
    gamma : float
        Area ratio A1/A2 [-].
    underlap : float
        Underlap u [m].
    n : int
        Number of spool positions [-].

    Returns
    -------
    pathlib.Path
        The file written.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    d = fig11_data(gamma, underlap, n)
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    ax_a, ax_b = fig.subplots(1, 2, sharey=True)
    styles = ["-", "--", "-.", ":"]
    for i in range(4):
        ax_a.plot(d["xs_mm"], d["roots"][:, i].real, styles[i], label=f"X{i + 1}")
    ax_b.plot(d["xs_mm"], d["X_exact"], "-", label="exact closed form")
    ax_b.plot(d["xs_mm"][::8], d["X_numerical"][::8], "o", ms=3, label="numerical (eq 25)")
    for ax in (ax_a, ax_b):
        ax.axvline(float(d["s_star"]) * underlap * 1e3, color="k", lw=0.8, label="exact switch")
        ax.axvline(
            float(d["s_eq48"]) * underlap * 1e3, color="r", lw=0.8, ls="--", label="eq 48 switch"
        )
        ax.set_xlabel("spool displacement xs [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax_a.set_ylabel("X [-]")
    lo, hi = sorted((1.0, gamma * gamma))
    ax_a.set_ylim(lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo))
    ax_a.set_title(f"(a) roots of eq 42 (real parts), γ = {gamma:.4g}")
    ax_b.set_title("(b) the physical X")
    out = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=out.name + ".", suffix=".tmp.png", dir=out.parent or ".")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=120, format="png")
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out
