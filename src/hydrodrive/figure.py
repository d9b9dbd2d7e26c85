"""The figure of a run (:meth:`hydrodrive.result.Result.plot`): one a user can put in a report.

Panels sharing the time axis [s]:

1. valve command voltage u [V] (the controller's output in a closed loop);
2. spool displacement xs [µm] with the band where the four metering edges are all open
   (underlap) or all shut (overlap), from the per-edge laps, and the X factor [-] on a twin
   axis (generalised model);
3. chamber pressures P1, P2 and the load pressure PLE [bar] with the supply pressure Ps;
4. piston velocity [mm/s] and 5. piston position [mm], each with the reference when a
   controller holds that quantity, and the stroke ends when an end stop was hit;
6. the tracking error (closed loop only) [mm or mm/s].

Legends name quantities in words with units; the title names the case (scenario, model,
command). Several runs overlay with ``plot(ax=fig)``: each keeps the quantity's colour and
takes the next line style, and legends add its label. Built without pyplot (no global state,
no display, the user's backend untouched).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hydrodrive.errors import ParameterError

__all__ = [
    "PANELS", "case_title", "command_text", "envelope", "lap_band", "plot_result", "save",
]

#: panel names, top to bottom (``"error"`` only for a closed loop)
PANELS = ("command", "spool", "pressure", "velocity", "position", "error")
_STYLES = ("-", "--", ":", "-.")
_ATTR = "_hydrodrive_panels"  # Figure attribute: {panel: Axes}, plus the run count
#: drawn samples per pixel column of the figure (a min and a max for each half column)
POINTS_PER_PIXEL = 4
#: lines with more points than this are rasterised in SVG and PDF (small files, fast to open)
RASTER_POINTS = 1000
#: resolution [dpi] of the rasterised lines in SVG and PDF
VECTOR_RASTER_DPI = 200


def lap_band(ports: Any) -> tuple[float, float] | None:
    """Spool positions [m] that bound the band where all four edges are open (underlap,
    lower < upper) or all shut (overlap, lower > upper), from the per-edge laps.

    Edge openings (docs/models.md, physics/ports.py): P→A and B→T open for xs > −lap,
    A→T and P→B for xs < +lap. None for a zero-lapped valve (no band).

    Parameters
    ----------
    ports : hydrodrive.params.Ports
        Port geometry (``edge_laps`` [m]: P→A, B→T, A→T, P→B).

    Returns
    -------
    (lower, upper) [m] or None
        Underlap: all four open for lower < xs < upper; overlap: all four shut for
        upper < xs < lower.

    Examples
    --------
    >>> from hydrodrive.params import Ports
    >>> lap_band(Ports(underlap=4.5e-6))
    (-4.5e-06, 4.5e-06)
    >>> lap_band(Ports(laps=(2e-6, 3e-6, 8e-6, 6e-6)))   # P->A, B->T, A->T, P->B
    (-2e-06, 6e-06)
    """
    pa, bt, at, pb = ports.edge_laps
    if min(pa, bt, at, pb) > 0 or max(pa, bt, at, pb) < 0:
        lower, upper = (-min(pa, bt), min(at, pb)) if pa > 0 else (-max(pa, bt), max(at, pb))
        return float(lower), float(upper)
    return None


def envelope(result: Any, max_points: int) -> Any:
    """`result` reduced to at most about `max_points` samples for drawing, keeping every peak.

    Each bucket of k consecutive samples becomes two: the minimum and the maximum of every
    series, in the order they occur, at the bucket's first and last time (NaNs ignored; an
    all-NaN bucket stays NaN). Drawn at ``max_points`` ≥ 2 points per pixel column, the
    envelope looks the same as every sample (a line through a column spans its min to max);
    a 3,600-s run at 0.1 ms (36 million samples) is drawn from a few thousand points. A
    result short enough is returned as it is.

    Parameters
    ----------
    result : hydrodrive.result.Result
        The run (its series: arrays as long as ``result.t`` [s]).
    max_points : int
        Most samples to keep (about).

    Returns
    -------
    hydrodrive.result.Result
        The reduced copy (or `result` itself).

    Examples
    --------
    >>> import numpy as np
    >>> from hydrodrive import presets
    >>> from hydrodrive.result import VARIABLES, Result, SolverStats
    >>> n = 10_001
    >>> arrays = {name: np.zeros(n) for name in VARIABLES}
    >>> arrays["t"] = np.linspace(0.0, 1.0, n)
    >>> arrays["p1"][1234] = 5e6                      # a one-sample spike
    >>> stats = SolverStats("rk45", 1, 1, 0, 0, 0.1, 1e-6, 1e-6)
    >>> res = Result(**arrays, stats=stats, model="generalised",
    ...              drive=presets.get("moog76-102"))
    >>> view = envelope(res, 1000)
    >>> len(view) <= 1001, float(view.p1.max()), float(view.t[-1])
    (True, 5000000.0, 1.0)
    """
    import dataclasses

    n = len(result)
    k = -(-2 * n // max(int(max_points), 2))  # ceil
    if k <= 2:
        return result
    nb = n // k
    m = nb * k
    t = result.t
    t_out = np.concatenate([np.stack([t[:m:k], t[k - 1:m:k]], axis=1).ravel(), t[m:]])
    changes = {"t": t_out}
    rows = np.arange(nb)
    for f in dataclasses.fields(result):
        a = getattr(result, f.name)
        if f.name == "t" or not (isinstance(a, np.ndarray) and a.shape == (n,)):
            continue
        b = a[:m].reshape(nb, k)
        lo = np.argmin(np.where(np.isnan(b), np.inf, b), axis=1)
        hi = np.argmax(np.where(np.isnan(b), -np.inf, b), axis=1)
        first, last = np.minimum(lo, hi), np.maximum(lo, hi)
        pair = np.stack([b[rows, first], b[rows, last]], axis=1).ravel()
        changes[f.name] = np.concatenate([pair, a[m:]])
    return dataclasses.replace(result, **changes)


def _num(value: Any, scale: float = 1.0, unit: str = "") -> str:
    try:
        text = f"{float(value) * scale:.4g}"
    except (TypeError, ValueError):
        return str(value)
    return f"{text} {unit}".rstrip()


def command_text(d: Any, unit: str = "V") -> str:
    """A short text of a command description (``Result.meta["command"]``, as written by the
    scenario layer: SI values), e.g. ``"square 5 V, 0.5 Hz"``; a string is returned as is.

    Parameters
    ----------
    d : dict or str
        The description (``type`` and the signal's fields, SI).
    unit : str
        Unit of the signal's values: ``"V"`` (open loop), ``"m"`` or ``"m/s"`` (a reference;
        shown in mm, mm/s).

    Examples
    --------
    >>> command_text({"type": "square", "amplitude": 5.0, "frequency": 0.5, "offset": 0.0})
    'square 5 V, 0.5 Hz'
    >>> command_text({"type": "velocity_control", "kp": 5.0, "ki": 2000.0, "u_min": -5.0,
    ...               "u_max": 10.0, "reference": {"type": "constant", "level": 0.09}})
    'velocity control (kp 5 V/(m/s), ki 2000 V/m) to 90 mm/s'
    """
    if not isinstance(d, dict):
        return str(d)
    scale, shown = {"V": (1.0, "V"), "m": (1e3, "mm"), "m/s": (1e3, "mm/s")}[unit]
    kind = str(d.get("type", "command"))
    if kind.endswith("_control"):
        mode = kind.removesuffix("_control")
        ref_unit, kp_u, ki_u = {"position": ("m", "V/m", "V/(m·s)"),
                                "velocity": ("m/s", "V/(m/s)", "V/m")}.get(mode, ("m", "", ""))
        gains = f"kp {_num(d.get('kp'), 1, kp_u)}"
        if d.get("ki"):
            gains += f", ki {_num(d.get('ki'), 1, ki_u)}"
        return f"{mode} control ({gains}) to {command_text(d.get('reference'), ref_unit)}"
    if kind == "sum":
        return " + ".join(command_text(t, unit) for t in d.get("terms", []))
    if kind == "scaled":
        return f"{_num(d.get('gain'))} × ({command_text(d.get('signal'), unit)})"
    if kind == "table":
        return f"table of {d.get('knots')} knots"
    value = lambda key: _num(d.get(key), scale, shown)  # noqa: E731
    if kind in ("square", "sawtooth", "triangle", "sine"):
        text = f"{kind} {value('amplitude')}, {_num(d.get('frequency'), 1, 'Hz')}"
        if d.get("offset"):
            text += f" about {value('offset')}"
        return text
    if kind == "step":
        return f"step {value('level')} at {_num(d.get('t0'), 1, 's')}"
    if kind == "constant":
        return value("level")
    if kind == "ramp":
        return f"ramp {_num(d.get('slope'), scale, shown + '/s')} from {_num(d.get('t0'), 1, 's')}"
    return kind


def case_title(result: Any) -> str:
    """The default title: scenario (file stem) and model (and X method) on the first line,
    the command and the supply pressure on the second."""
    meta = result.meta
    parts = []
    if meta.get("scenario"):
        parts.append(Path(str(meta["scenario"])).stem)
    model = f"{result.model} model"
    if result.model == "generalised" and meta.get("x_factor"):
        model += f" (X: {meta['x_factor']})"
    parts.append(model)
    second = []
    if meta.get("command") is not None:
        second.append(command_text(meta["command"]))
    elif meta.get("control", "open loop") != "open loop":
        second.append(f"{meta['control']} control")
    second.append(f"supply {result.drive.supply.ps / 1e5:.4g} bar")
    return " — ".join(parts) + "\n" + ", ".join(second)


def _panels(result: Any, ax: Any, show_x: bool):
    """(figure, {panel: Axes}, run index) for a new figure or an overlay on ``ax``."""
    closed = result.meta.get("control", "open loop") != "open loop"
    if ax is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        names = PANELS if closed else PANELS[:-1]
        # a fixed layout (_place), not layout="constrained": that one measures every tick
        # label and legend on each save, about a third of the time a PNG takes
        fig = Figure(figsize=(10.0, 1.7 * len(names) + 1.2))
        FigureCanvasAgg(fig)
        axes = fig.subplots(len(names), 1, sharex=True)
        panels = dict(zip(names, axes, strict=True))
        setattr(fig, _ATTR, {"panels": panels, "runs": 0, "twin": None})
        return fig, getattr(fig, _ATTR), 0
    state = getattr(ax, _ATTR, None)
    if state is None:
        raise ParameterError("ax", type(ax).__name__, "must be a Figure returned by "
                             "Result.plot (to overlay another run on it)")
    state["runs"] += 1
    return ax, state, state["runs"]


def plot_result(result: Any, path: Any = None, *, show_x: bool = True, ax: Any = None,
                title: str | None = None, label: str | None = None):
    """Draw (or overlay) a run; see :meth:`hydrodrive.result.Result.plot`."""
    fig, state, k = _panels(result, ax, show_x)
    # drawn from its min/max envelope at the figure's pixel width: every peak stays
    result = envelope(result, POINTS_PER_PIXEL * int(fig.get_figwidth() * fig.dpi))
    kw = {"ls": _STYLES[k % len(_STYLES)],
          "rasterized": len(result) > RASTER_POINTS}  # long lines: rasterised in SVG/PDF
    panels = state["panels"]
    tag = "" if label is None and k == 0 else f", {label if label is not None else k + 1}"
    first = k == 0
    t = result.t
    closed = result.meta.get("control", "open loop") != "open loop"

    # 1. command voltage
    a = panels["command"]
    what = "controller output" if closed else "open loop"
    a.plot(t, result.u, color="C0", **kw, label=f"valve command u [V], {what}{tag}")
    a.set_ylabel("command [V]")

    # 2. spool and X factor
    a = panels["spool"]
    a.plot(t, result.xs * 1e6, color="C0", **kw, label=f"spool position xs [µm] (left){tag}")
    band = lap_band(result.drive.ports)
    if band is not None and first:
        lo, hi = sorted(band)
        kind = ("underlap, all 4 edges open" if band[0] < band[1]
                else "overlap, all 4 edges shut")
        sym = abs(band[0] + band[1]) < 1e-15
        span = (f"±{hi * 1e6:.3g} µm" if sym else f"{band[0] * 1e6:.3g} to "
                f"{band[1] * 1e6:.3g} µm")
        a.axhspan(lo * 1e6, hi * 1e6, color="0.85", lw=0, label=f"{kind} ({span})")
        for y in (lo, hi):
            a.axhline(y * 1e6, color="0.45", lw=0.8, ls="--")
    a.set_ylabel("spool xs [µm]")
    if show_x and np.any(np.isfinite(result.X)):
        if state["twin"] is None:
            state["twin"] = a.twinx()
            state["twin"].set_ylabel("X factor [-]", color="C3")
        state["twin"].plot(t, result.X, color="C3", lw=1.0, **kw,
                           label=f"X factor [-] (right){tag}")

    # 3. pressures
    a = panels["pressure"]
    a.plot(t, result.p1 / 1e5, color="C1", **kw, label=f"P1 piston side [bar]{tag}")
    a.plot(t, result.p2 / 1e5, color="C2", **kw, label=f"P2 rod side [bar]{tag}")
    a.plot(t, result.ple / 1e5, color="C4", **kw, lw=1.0, label=f"PLE load pressure [bar]{tag}")
    ps = result.drive.supply.ps
    if ps not in state.setdefault("supplies", []):
        state["supplies"].append(ps)
        a.axhline(ps / 1e5, color="k", lw=0.8, ls=(0, (6, 3)),
                  label=f"supply Ps = {ps / 1e5:.4g} bar")
    a.set_ylabel("pressure [bar]")

    # 4.-5. velocity and position, with the reference of a closed loop
    control = result.meta.get("control", "open loop")
    for name, arr, unit in (("velocity", result.v, "mm/s"), ("position", result.x, "mm")):
        a = panels[name]
        a.plot(t, arr * 1e3, color="C0", **kw, label=f"piston {name} [{unit}]{tag}")
        if control == name:
            a.plot(t, result.ref * 1e3, color="k", lw=1.0, **kw,
                   label=f"reference [{unit}]{tag}")
        a.set_ylabel(f"{name} [{unit}]")
    if result.meta.get("contacts"):
        a = panels["position"]
        ends = {ct["end"] for ct in result.meta["contacts"]}
        for end, y in (("cap", 0.0), ("rod", result.drive.cylinder.stroke)):
            if end in ends:
                a.axhline(y * 1e3, color="C3", lw=0.8, ls=":",
                          label=f"{end}-end stop{tag}")

    # 6. tracking error
    if "error" in panels and control != "open loop":
        unit = "mm" if control == "position" else "mm/s"
        a = panels["error"]
        a.plot(t, result.error * 1e3, color="C5", **kw,
               label=f"{control} error, reference − measured [{unit}]{tag}")
        a.axhline(0.0, color="0.5", lw=0.6)
        a.set_ylabel(f"tracking error [{unit}]")

    axes = list(panels.values())
    axes[-1].set_xlabel("time [s]")
    for a in axes:
        a.grid(True, lw=0.4, alpha=0.6)
        handles, labels = a.get_legend_handles_labels()
        if a is panels["spool"] and state["twin"] is not None:
            h2, l2 = state["twin"].get_legend_handles_labels()
            handles, labels = handles + h2, labels + l2
        if handles:
            # outside, right of the panel (past the twin X axis): never over the data
            right = 1.1 if a is panels["spool"] and state["twin"] is not None else 1.01
            a.legend(handles, labels, loc="upper left", bbox_to_anchor=(right, 1.0),
                     fontsize="x-small", frameon=False)
    if title is not None or first:
        fig.suptitle(title if title is not None else case_title(result), fontsize="medium",
                     y=1.0 - 0.08 / fig.get_figheight(), va="top")
    _place(fig, state)
    if path is not None:
        save(fig, path)
    return fig


def save(fig: Any, path: Any) -> None:
    """Write `fig` to `path` atomically, in the format its suffix names (.png, .svg, .pdf).

    PNG with fast zlib compression (level 1: about a third of the encoding time of the
    default, files within a few per cent); the rasterised long lines of SVG and PDF at
    ``VECTOR_RASTER_DPI``.
    """
    from hydrodrive._io import atomic_path

    fmt = Path(path).suffix.lower().lstrip(".")
    kw: dict[str, Any] = ({"pil_kwargs": {"compress_level": 1}} if fmt == "png"
                          else {"dpi": VECTOR_RASTER_DPI})
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, **kw)


#: fixed margins [in]: left (tick labels and y label), bottom (x tick labels and label),
#: top (the two-line title), gap between panels, and the space past the widest legend
_LEFT, _BOTTOM, _TOP, _GAP, _PAD = 0.78, 0.5, 0.5, 0.17, 0.06
#: the y label and tick pads [in], and the width of one tick-label character [in] (10 pt)
_LABEL, _CHAR = 0.36, 0.09


def _place(fig: Any, state: dict) -> None:
    """Lay the panels out with fixed margins and a right margin that fits the widest
    legend (each sits right of its panel, past the twin X axis on the spool panel): only
    the legends are measured, not every tick label as a constrained layout does."""
    renderer = fig.canvas.get_renderer()
    width, height = fig.get_size_inches()
    dpi = fig.dpi
    # wide y tick labels (e.g. "−0.0025") need more room left of the panels
    chars = max(len(text) for a in state["panels"].values()
                for text in [*a.yaxis.get_major_formatter().format_ticks(
                    a.yaxis.get_majorticklocs()), ""])
    left = max(_LEFT, _LABEL + _CHAR * chars)
    axes_width = width - left - _PAD  # no legend
    for a in state["panels"].values():
        leg = a.get_legend()
        if leg is None:
            continue
        anchor = leg.get_bbox_to_anchor()  # in display units, from the axes' current size
        frac = (anchor.x0 - a.bbox.x0) / max(a.bbox.width, 1.0)  # 1.01 or 1.1
        w = leg.get_window_extent(renderer).width / dpi
        axes_width = min(axes_width, (width - left - _PAD - w) / frac)
    n = len(state["panels"])
    panel = (height - _BOTTOM - _TOP - _GAP * (n - 1)) / n
    fig.subplots_adjust(left=left / width, right=(left + max(axes_width, 1.0)) / width,
                        bottom=_BOTTOM / height, top=1.0 - _TOP / height,
                        hspace=_GAP / panel)
