"""The report's figures, drawn with matplotlib's object API (Figure + FigureCanvasAgg).

No pyplot and no global state: every function takes the dict of a ``compute_*`` function of
:mod:`hydrodrive.reproduce.compute` and returns a new :class:`matplotlib.figure.Figure`;
:func:`png_bytes` renders one to PNG in memory.
"""

from __future__ import annotations

import io

import numpy as np

__all__ = ["DPI", "fig10", "fig11", "fig14", "fig15", "fig16_18", "fig_load", "png_bytes"]

DPI = 110
"""Resolution of the PNG files [dots per inch]."""

_EXACT = {"color": "C0", "lw": 1.6, "ls": "-"}
_NUMERICAL = {"color": "C1", "lw": 1.2, "ls": (0, (4, 3))}
_QUARTIC = {"color": "C3", "lw": 1.0, "ls": "-."}
_POLISHED = {"color": "C4", "lw": 1.0, "ls": (0, (1, 1.5))}
_FUND = {"color": "0.35", "lw": 1.0, "ls": ":"}
_QS = {"color": "k", "lw": 1.0, "ls": "--"}
_LABEL = {"exact": "generalised, exact X", "numerical": "generalised, numerical X (eq 25)",
          "quartic": "generalised, paper's quartic + eq 48",
          "quartic-polished": "generalised, quartic + eq 48 polished",
          "fundamental": "fundamental model"}
_STYLE = {"exact": _EXACT, "numerical": _NUMERICAL, "quartic": _QUARTIC,
          "quartic-polished": _POLISHED, "fundamental": _FUND}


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
    g = res["generalised"]
    t_seg, xs_seg = g.t[seg["generalised"]], g.xs[seg["generalised"]]
    inside = np.abs(xs_seg) < s["underlap"]
    if inside.any():  # the rising spool's time inside the underlap, as a time span
        t_in = t_seg[inside] * 1e3
        ax_b.axvspan(float(t_in.min()), float(t_in.max()), color="C2", alpha=0.12, lw=0)
    ax_s = ax_b.twinx()
    ax_s.plot(g.t * 1e3, g.xs * 1e6, color="C2", lw=1.0, label="spool xs (right axis)")
    ax_s.set_ylabel("spool xs [µm]", color="C2")
    ax_b.set_title("(b) against time (shaded: spool inside the underlap)")
    handles, labels = ax_a.get_legend_handles_labels()
    h2, l2 = ax_s.get_legend_handles_labels()
    fig.legend(handles + h2, labels + l2, loc="outside lower center", ncol=4, fontsize=8)
    _grid(ax_a, ax_b)
    return fig


def fig11(data: dict):
    """Fig 11, drawn by :func:`hydrodrive.xfactor.plot.fig11_figure` (the figure
    ``hydrodrive xfactor plot`` writes)."""
    from hydrodrive.xfactor.plot import fig11_figure

    n = data["numbers"]
    return fig11_figure(data["series"], n["gamma"], n["underlap_um"] * 1e-6)


def _zoom_pair(w: float, h: float):
    fig = _figure(w, h)
    axes = fig.subplot_mosaic([["a", "a", "b"]])
    return fig, axes["a"], axes["b"]


def fig14(data: dict):
    """Piston velocity of the 90 mm/s test, both models: (a) the run, (b) the start,
    (c) the creep with the valve back at null, settling."""
    res = data["series"]["results"]
    n = data["numbers"]
    fig = _figure(10.0, 6.4)
    axes = fig.subplot_mosaic([["a", "a", "b"], ["c", "c", "c"]], height_ratios=[3, 2])
    ax, ax_z, ax_c = axes["a"], axes["b"], axes["c"]
    for a in (ax, ax_z, ax_c):
        a.plot(res["generalised"].t, res["generalised"].v * 1e3, **_EXACT,
               label="generalised model (exact X)")
        a.plot(res["fundamental"].t, res["fundamental"].v * 1e3, **_NUMERICAL,
               label="fundamental model")
        a.set_xlabel("time [s]")
    for a in (ax, ax_z):
        a.axhline(n["target_velocity_mm_s"], color="k", lw=0.7, ls="--", label="90 mm/s")
    ax.axvspan(*n["steady_window_s"], color="0.9", lw=0, label="steady-state window")
    ax_z.set_xlim(*n["zoom_s"])
    t_close = n["steady_window_s"][1]
    ax_c.set_xlim(t_close, data["case"].t_end)
    g, f = n["generalised"]["creep_velocity_mm_s"], n["fundamental"]["creep_velocity_mm_s"]
    ax_c.set_ylim(-0.5, 2.0 * max(g, f))
    ax_c.axvspan(*n["creep_window_s"], color="0.9", lw=0, label="creep window")
    ax_c.axvspan(*n["creep_early_window_s"], color="0.95", lw=0, hatch="//",
                 label="earlier window (still settling)")
    ax.set_ylabel("velocity [mm/s]")
    ax_c.set_ylabel("velocity [mm/s]")
    ax.set_title(f"(a) valve step of {n['volts']:.4f} V")
    ax_z.set_title("(b) the start of the step")
    ax_c.set_title(f"(c) valve back at null: creep settles at {g:.4f} (generalised) and "
                   f"{f:.4f} mm/s (fundamental)")
    ax.legend(fontsize=8, loc="center right")
    ax_c.legend(fontsize=8, loc="lower center", ncol=4)
    _grid(ax, ax_z, ax_c)
    return fig


def fig15(data: dict):
    """Load pressure PLE and the chamber pressures P1, P2 of the 90 mm/s test, both models:
    (a) the run, (b) the start."""
    res = data["series"]["results"]
    n = data["numbers"]
    fig, ax, ax_z = _zoom_pair(10.0, 4.6)
    g, f = res["generalised"], res["fundamental"]
    lines = (("ple", "PLE", "C0"), ("p1", "P1", "C2"), ("p2", "P2", "C3"))
    for a in (ax, ax_z):
        for key, name, col in lines:
            lw = 1.6 if key == "ple" else 1.0
            a.plot(g.t, getattr(g, key) / 1e5, color=col, lw=lw, ls="-",
                   label=f"{name} generalised (exact X)")
            a.plot(f.t, getattr(f, key) / 1e5, color=col, lw=lw, ls=(0, (4, 3)),
                   label=f"{name} fundamental")
        a.set_xlabel("time [s]")
    ax_z.set_xlim(*n["zoom_s"])
    ax.set_xlim(0.0, data["case"].t_end)
    ax.set_ylabel("pressure [bar]")
    ax.set_title("(a) PLE = (P1·A1 − P2·A2)/AE and the chamber pressures")
    ax_z.set_title("(b) the start of the step")
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8)
    _grid(ax, ax_z)
    return fig


def fig16_18(data: dict, *, quantity: str, title: str):
    """(a) velocity (``quantity="v"``) or chamber pressures (``"p"``) of the generalised
    model with every X method (exact, numerical, the paper's quartic + eq 48 in float64 and
    polished) and of the fundamental model; (b) a zoom (when the data has
    ``numbers["zoom_s"]``); (c) each method's difference from the exact X, the quartic's
    split into rounding and root choice; (d) the spool position relative to the underlap."""
    runs = data["series"]["results"]
    u = data["series"]["underlap"]
    zoom = data["numbers"].get("zoom_s")
    ex = runs["exact"]
    fig = _figure(10.0, 8.0)
    if zoom is None:
        axes = fig.subplot_mosaic([["a"], ["d"], ["s"]], height_ratios=[3, 1.6, 1.1],
                                  sharex=True)
        main = [axes["a"]]
    else:
        axes = fig.subplot_mosaic([["a", "a", "z"], ["d", "d", "d"], ["s", "s", "s"]],
                                  height_ratios=[3, 1.6, 1.1])
        axes["s"].sharex(axes["a"])
        axes["d"].sharex(axes["a"])
        main = [axes["a"], axes["z"]]
    ax, ax_d, ax_s = axes["a"], axes["d"], axes["s"]
    # numerical and polished lie on exact and quartic at this scale: they are in (c)
    order = ("exact", "quartic", "fundamental")
    for a in main:
        for m in order:
            r = runs[m]
            if quantity == "v":
                a.plot(r.t, r.v * 1e3, **_STYLE[m], label=_LABEL[m])
            else:
                for name, col in (("p1", "C0"), ("p2", "C2")):
                    st = dict(_STYLE[m])
                    if m == "exact":
                        st["color"] = col
                    a.plot(r.t, getattr(r, name) / 1e5, **st,
                           label=f"{name.upper()} {_LABEL[m]}")
    ax.set_ylabel("velocity [mm/s]" if quantity == "v" else "chamber pressure [bar]")
    ax.set_title("(a) " + title)
    lo_y, hi_y = ax.get_ylim()
    ax.set_ylim(lo_y, hi_y + 0.45 * (hi_y - lo_y))  # room for the legend above the curves
    ax.legend(fontsize=6.5, loc="upper center", ncol=2 if quantity == "p" else 3,
              framealpha=0.9)
    if zoom is not None:
        z = axes["z"]
        z.set_xlim(*zoom)
        from matplotlib.ticker import MaxNLocator

        z.xaxis.set_major_locator(MaxNLocator(4))
        sel = (ex.t >= zoom[0]) & (ex.t <= zoom[1])
        shown_runs = [runs[m] for m in order]
        if quantity == "v":
            vals = np.concatenate([r.v[sel] for r in shown_runs]) * 1e3
        else:
            vals = np.concatenate([r.p2[sel] for r in shown_runs[:2]]) / 1e5
        pad = 0.05 * (np.ptp(vals) or 1.0)
        z.set_ylim(vals.min() - pad, vals.max() + pad)
        z.set_title(f"(b) zoom: {zoom[0]:g}–{zoom[1]:g} s"
                    + (", P2" if quantity != "v" else ""))
        z.set_xlabel("time [s]")
        ax.axvspan(*zoom, color="0.85", lw=0)
        _grid(z)
    # (c) differences from the exact X
    if quantity == "v":
        key, scale, unit = "v", 1e3, "mm/s"
    else:
        key, scale, unit = "p2", 1e-5, "bar"
    diffs = (("numerical", "exact", _NUMERICAL, "numerical − exact"),
             ("quartic", "exact", _QUARTIC, "paper's quartic − exact (rounding + root choice)"),
             ("quartic", "quartic-polished", {"color": "C5", "lw": 0.9, "ls": "-"},
              "rounding: quartic − polished"),
             ("quartic-polished", "exact", _POLISHED, "root choice: polished − exact"))
    for a_, b_, st, lab in diffs:
        ax_d.plot(ex.t, (getattr(runs[a_], key) - getattr(runs[b_], key)) * scale, **st,
                  label=lab)
    name = "velocity" if quantity == "v" else "P2"
    ax_d.set_ylabel(f"Δ{'v' if quantity == 'v' else 'P2'} [{unit}]")
    ax_d.set_title(f"({'c' if zoom is not None else 'b'}) difference in {name} from the "
                   "generalised model with the exact X", fontsize=9)
    ax_d.legend(fontsize=6.5, loc="upper left", ncol=2)
    s = np.asarray(ex.xs) / u
    ax_s.axhspan(-1.0, 1.0, color="C2", alpha=0.15, lw=0, label="underlap |xs| < u")
    ax_s.plot(ex.t, s, color="C2", lw=1.0, label="spool xs / u")
    ax_s.set_ylabel("xs / u [-]")
    ax_s.set_xlabel("time [s]")
    ax_s.set_title(("(d)" if zoom is not None else "(c)") + " spool position", fontsize=9)
    ax_s.legend(fontsize=7, loc="upper right")
    _grid(ax, ax_d, ax_s)
    return fig


def fig_load(data: dict):
    """Beyond the paper: (a) creep at valve null against the external force, fundamental
    model and generalised model with eq 25's X and with the loaded X; (b) the generalised
    model's difference from the fundamental one; (c) the square wave around the switch
    where the optional X-rate term widens the gap to the fundamental model."""
    load, xr = data["load"], data["x_rate"]
    f = load["series"]["forces"]
    v = load["series"]["v"]
    fig = _figure(10.0, 7.4)
    axes = fig.subplot_mosaic([["a", "b"], ["c", "c"]], height_ratios=[1, 1])
    ax_a, ax_b, ax_c = axes["a"], axes["b"], axes["c"]
    styles = {"fundamental": ({"color": "0.2", "lw": 1.6, "ls": "-"}, "fundamental model"),
              "generalised_paper_x": ({"color": "C3", "lw": 1.3, "ls": "--"},
                                      "generalised, eq 25's X (the paper's)"),
              "generalised_loaded_x": ({"color": "C0", "lw": 1.0, "ls": "-", "marker": "o",
                                        "ms": 3}, "generalised, loaded X")}
    for k, (st, lab) in styles.items():
        ax_a.plot(f, v[k] * 1e3, **st, label=lab)
    ax_a.axhline(0.0, color="k", lw=0.5)
    ax_a.set_xlabel("external force opposing extension [N]")
    ax_a.set_ylabel("creep velocity at valve null [mm/s]")
    ax_a.set_title("(a) creep at null against load (steady state)")
    ax_a.legend(fontsize=7)
    tiny = 1e-9
    for k in ("generalised_paper_x", "generalised_loaded_x"):
        st, lab = styles[k]
        ax_b.semilogy(f, np.abs(v[k] - v["fundamental"]) * 1e3 + tiny, **st, label=lab)
    ax_b.set_xlabel("external force opposing extension [N]")
    ax_b.set_ylabel("|creep − fundamental| [mm/s]")
    ax_b.set_title("(b) difference from the fundamental model")
    ax_b.legend(fontsize=7)
    sq = xr["square"]
    t = sq["series"]["t"]
    t0 = sq["t_of_max_gap_s"]
    sel = (t >= t0 - 0.02) & (t <= t0 + 0.06)
    ax_c.plot(t[sel], sq["series"]["fundamental"][sel] * 1e3, **_FUND, label="fundamental model")
    ax_c.plot(t[sel], sq["series"]["without"][sel] * 1e3, **_EXACT,
              label="generalised (the paper's eq 23)")
    ax_c.plot(t[sel], sq["series"]["with"][sel] * 1e3, color="C3", lw=1.1, ls="--",
              label="generalised with the X-rate term")
    ax_c.set_xlabel("time [s]")
    ax_c.set_ylabel("velocity [mm/s]")
    g = sq["max_abs_v_gap_mm_s"]
    ax_c.set_title(f"(c) square wave at a switch: largest gap to the fundamental model "
                   f"{g['without']:.0f} mm/s, with the X-rate term {g['with']:.0f} mm/s")
    from matplotlib.ticker import MaxNLocator

    for ax in (ax_a, ax_b):
        ax.xaxis.set_major_locator(MaxNLocator(5))
    ax_c.legend(fontsize=7)
    _grid(ax_a, ax_b, ax_c)
    return fig
