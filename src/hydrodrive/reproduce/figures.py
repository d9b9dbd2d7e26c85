"""The report's figures, drawn with matplotlib's object API (Figure + FigureCanvasAgg).

No pyplot and no global state: every function takes the dict of a ``compute_*`` function of
:mod:`hydrodrive.reproduce.compute` and returns a new :class:`matplotlib.figure.Figure`;
:func:`png_bytes` renders one to PNG in memory.
"""

from __future__ import annotations

import io

import numpy as np

__all__ = ["DPI", "fig10", "fig11", "fig14", "fig15", "fig16_18", "png_bytes"]

DPI = 110
"""Resolution of the PNG files [dots per inch]."""

_EXACT = {"color": "C0", "lw": 1.6, "ls": "-"}
_NUMERICAL = {"color": "C1", "lw": 1.2, "ls": (0, (4, 3))}
_FUND = {"color": "0.35", "lw": 1.0, "ls": ":"}
_QS = {"color": "k", "lw": 1.0, "ls": "--"}


def _figure(w: float, h: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def png_bytes(fig) -> bytes:
    """The figure as PNG bytes (rendered with Agg at :data:`DPI`)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    return buf.getvalue()


def _grid(*axes) -> None:
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.6)


def _underlap_band(ax, u_um: float, *, horizontal: bool) -> None:
    if horizontal:
        ax.axhspan(-u_um, u_um, color="C2", alpha=0.12, lw=0, label="underlap ±u")
    else:
        ax.axvspan(-u_um, u_um, color="C2", alpha=0.12, lw=0, label="underlap ±u")


def fig10(data: dict):
    """(a) P1, P2, PLE against the spool position, both models and the quasi-static
    eqs 21-22; (b) the same pressures and the spool against time."""
    s = data["series"]
    res, seg = s["results"], s["seg"]
    u_um = s["underlap"] * 1e6
    fig = _figure(10.0, 5.0)
    ax_a, ax_b = fig.subplots(1, 2)
    _underlap_band(ax_a, u_um, horizontal=False)
    for m, style in (("generalised", _EXACT), ("fundamental", _FUND)):
        r, sl = res[m], seg[m]
        xs = r.xs[sl] * 1e6
        kw = {k: v for k, v in style.items() if k != "color"}
        ax_a.plot(xs, r.p1[sl] / 1e5, color="C0", **kw, label=f"P1 {m}")
        ax_a.plot(xs, r.p2[sl] / 1e5, color="C3", **kw, label=f"P2 {m}")
        ax_a.plot(xs, r.ple[sl] / 1e5, color="C4", **kw, label=f"PLE {m}")
    ax_a.plot(s["xs_qs"] * 1e6, s["p1_qs"] / 1e5, **_QS,
              label="P1, P2 of eqs 21-22 with PLE = 0, exact X(xs)")
    ax_a.plot(s["xs_qs"] * 1e6, s["p2_qs"] / 1e5, **_QS)
    ax_a.set_xlabel("spool displacement xs [µm]")
    ax_a.set_ylabel("pressure [bar]")
    ax_a.set_title("(a) against the spool position (rising spool)")
    for m, style in (("generalised", _EXACT), ("fundamental", _FUND)):
        r = res[m]
        kw = {k: v for k, v in style.items() if k != "color"}
        ax_b.plot(r.t * 1e3, r.p1 / 1e5, color="C0", **kw)
        ax_b.plot(r.t * 1e3, r.p2 / 1e5, color="C3", **kw)
        ax_b.plot(r.t * 1e3, r.ple / 1e5, color="C4", **kw)
    ax_b.set_xlabel("time [ms]")
    ax_b.set_ylabel("pressure [bar]")
    ax_s = ax_b.twinx()
    ax_s.axhspan(-u_um, u_um, color="C2", alpha=0.08, lw=0)
    ax_s.plot(res["generalised"].t * 1e3, res["generalised"].xs * 1e6, color="C2", lw=1.0,
              label="spool xs (right axis)")
    ax_s.set_ylabel("spool xs [µm]", color="C2")
    ax_b.set_title("(b) against time")
    handles, labels = ax_a.get_legend_handles_labels()
    h2, l2 = ax_s.get_legend_handles_labels()
    fig.legend(handles + h2, labels + l2, loc="outside lower center", ncol=4, fontsize=8)
    _grid(ax_a, ax_b)
    return fig


def fig11(data: dict):
    """(a) real parts of the four Ferrari roots X1..X4; (b) the physical X (exact and the
    compiled numerical solve of eq 25), with the exact and the eq 48 switch points."""
    d = data["series"]
    n = data["numbers"]
    fig = _figure(10.0, 4.2)
    ax_a, ax_b = fig.subplots(1, 2, sharey=True)
    xs = d["xs_mm"] * 1e3  # µm
    for i, ls in enumerate(["-", "--", "-.", ":"]):
        ax_a.plot(xs, d["roots"][:, i].real, ls=ls, lw=1.3, label=f"X{i + 1}")
    ax_b.plot(xs, d["X_exact"], color="C0", lw=1.8, label="exact closed form")
    ax_b.plot(xs[::10], d["X_numerical"][::10], "o", color="C1", ms=3.0,
              label="numerical (eq 25)")
    ax_b.plot(xs, d["X_quartic"], color="C3", lw=0.9, ls="--", label="quartic + eq 48 rule")
    for ax in (ax_a, ax_b):
        ax.axvline(n["xs_star_um"], color="k", lw=0.8, label="exact switch s*")
        ax.axvline(n["xs_eq48_um"], color="r", lw=0.8, ls="--", label="eq 48 switch")
        ax.set_xlabel("spool displacement xs [µm]")
        ax.legend(fontsize=7)
    g = n["gamma"]
    lo, hi = 1.0, g * g
    ax_a.set_ylim(lo - 0.5 * (hi - lo), hi + 0.5 * (hi - lo))
    ax_a.set_ylabel("X [-]")
    ax_a.set_title(f"(a) the four roots of eq 42 (real parts), γ = {g:.4f}")
    ax_b.set_title("(b) the physical X")
    _grid(ax_a, ax_b)
    return fig


def _zoom_pair(w: float, h: float):
    fig = _figure(w, h)
    axes = fig.subplot_mosaic([["a", "a", "b"]])
    return fig, axes["a"], axes["b"]


def fig14(data: dict):
    """Piston velocity of the 90 mm/s test, both models: (a) the run, (b) the start."""
    res = data["series"]["results"]
    n = data["numbers"]
    fig, ax, ax_z = _zoom_pair(10.0, 4.0)
    for a in (ax, ax_z):
        a.plot(res["generalised"].t, res["generalised"].v * 1e3, **_EXACT,
               label="generalised model (exact X)")
        a.plot(res["fundamental"].t, res["fundamental"].v * 1e3, **_NUMERICAL,
               label="fundamental model")
        a.axhline(n["target_velocity_mm_s"], color="k", lw=0.7, ls="--", label="90 mm/s")
        a.set_xlabel("time [s]")
    ax.axvspan(*n["steady_window_s"], color="0.9", lw=0, label="steady-state window")
    ax_z.set_xlim(*n["zoom_s"])
    ax.set_ylabel("velocity [mm/s]")
    ax.set_title(f"(a) valve step of {n['volts']:.4f} V")
    ax_z.set_title("(b) the start of the step")
    ax.legend(fontsize=8, loc="center right")
    _grid(ax, ax_z)
    return fig


def fig15(data: dict):
    """Load pressure PLE of the 90 mm/s test, both models (P1, P2 thin): (a) the run,
    (b) the start."""
    res = data["series"]["results"]
    n = data["numbers"]
    fig, ax, ax_z = _zoom_pair(10.0, 4.0)
    g, f = res["generalised"], res["fundamental"]
    for a in (ax, ax_z):
        a.plot(g.t, g.ple / 1e5, **_EXACT, label="PLE generalised (exact X)")
        a.plot(f.t, f.ple / 1e5, **_NUMERICAL, label="PLE fundamental")
        a.plot(g.t, g.p1 / 1e5, color="C0", lw=0.7, alpha=0.5, label="P1, P2 generalised")
        a.plot(g.t, g.p2 / 1e5, color="C0", lw=0.7, alpha=0.5)
        a.plot(f.t, f.p1 / 1e5, color="C1", lw=0.7, alpha=0.5, ls="--",
               label="P1, P2 fundamental")
        a.plot(f.t, f.p2 / 1e5, color="C1", lw=0.7, alpha=0.5, ls="--")
        a.set_xlabel("time [s]")
    ax_z.set_xlim(*n["zoom_s"])
    ax.set_ylabel("pressure [bar]")
    ax.set_title("(a) load pressure PLE = (P1·A1 − P2·A2)/AE")
    ax_z.set_title("(b) the start of the step")
    ax.legend(fontsize=8, loc="upper right")
    _grid(ax, ax_z)
    return fig


def fig16_18(data: dict, *, quantity: str, title: str):
    """(a) velocity (``quantity="v"``) or chamber pressures (``"p"``): generalised model
    with exact and numerical X overlaid, and the fundamental model; (b) a zoom (when the
    data has ``numbers["zoom_s"]``); (c) the spool position relative to the underlap."""
    runs = data["series"]["results"]
    u = data["series"]["underlap"]
    zoom = data["numbers"].get("zoom_s")
    ex, num, fu = runs["exact"], runs["numerical"], runs["fundamental"]
    fig = _figure(10.0, 5.6)
    if zoom is None:
        axes = fig.subplot_mosaic([["a"], ["s"]], height_ratios=[3, 1.2], sharex=True)
        main = [axes["a"]]
    else:
        axes = fig.subplot_mosaic([["a", "a", "z"], ["s", "s", "s"]], height_ratios=[3, 1.2])
        axes["s"].sharex(axes["a"])
        main = [axes["a"], axes["z"]]
    ax, ax_s = axes["a"], axes["s"]
    for a in main:
        if quantity == "v":
            a.plot(ex.t, ex.v * 1e3, **_EXACT, label="generalised, exact X")
            a.plot(num.t, num.v * 1e3, **_NUMERICAL, label="generalised, numerical X (eq 25)")
            a.plot(fu.t, fu.v * 1e3, **_FUND, label="fundamental model")
        else:
            for name, col in (("p1", "C0"), ("p2", "C3")):
                a.plot(ex.t, getattr(ex, name) / 1e5, color=col, lw=1.6,
                       label=f"{name.upper()} generalised, exact X")
                a.plot(num.t, getattr(num, name) / 1e5, color="C1", lw=1.1, ls=(0, (4, 3)),
                       label=f"{name.upper()} generalised, numerical X")
                a.plot(fu.t, getattr(fu, name) / 1e5, color="0.35", lw=1.0, ls=":",
                       label=f"{name.upper()} fundamental")
    ax.set_ylabel("velocity [mm/s]" if quantity == "v" else "chamber pressure [bar]")
    ax.set_title("(a) " + title)
    ax.legend(fontsize=7, loc="best")
    if zoom is not None:
        z = axes["z"]
        z.set_xlim(*zoom)
        sel = (ex.t >= zoom[0]) & (ex.t <= zoom[1])
        if quantity == "v":
            vals = np.concatenate([ex.v[sel], fu.v[sel]]) * 1e3
        else:
            vals = np.concatenate([ex.p1[sel], ex.p2[sel], fu.p1[sel], fu.p2[sel]]) / 1e5
        pad = 0.05 * (np.ptp(vals) or 1.0)
        z.set_ylim(vals.min() - pad, vals.max() + pad)
        z.set_title(f"(b) zoom: {zoom[0]:g}–{zoom[1]:g} s")
        z.set_xlabel("time [s]")
        ax.axvspan(*zoom, color="0.85", lw=0)
        _grid(z)
    s = np.asarray(ex.xs) / u
    ax_s.axhspan(-1.0, 1.0, color="C2", alpha=0.15, lw=0, label="underlap |xs| < u")
    ax_s.plot(ex.t, s, color="C2", lw=1.0, label="spool xs / u")
    ax_s.set_ylabel("xs / u [-]")
    ax_s.set_xlabel("time [s]")
    ax_s.set_title(("(c)" if zoom is not None else "(b)") + " spool position", fontsize=9)
    ax_s.legend(fontsize=7, loc="upper right")
    _grid(ax, ax_s)
    return fig
