"""Figures of a sweep dataset: a metric against a parameter (lines per hue), or a heat map.

Axes carry units, shown in engineering units (bar, mm, mm/s, L/min, µm, ms) converted from
the dataset's SI values; the unit of every column comes from the dataset's marker.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from hydrodrive.errors import ParameterError

__all__ = ["heatmap", "line", "plot_dataset"]

#: SI unit -> (display unit, factor)
_DISPLAY = {
    "Pa": ("bar", 1e-5), "m": ("mm", 1e3), "m/s": ("mm/s", 1e3), "m^3/s": ("L/min", 6e4),
    "s": ("s", 1.0), "m^2": ("cm²", 1e4), "m^3": ("cm³", 1e6), "Pa/m": ("bar/µm", 1e-11),
}
_SMALL = {"m": ("µm", 1e6), "s": ("ms", 1e3)}


def _scale(values: np.ndarray, unit: str) -> tuple[str, float]:
    shown, k = _DISPLAY.get(unit, (unit, 1.0))
    finite = np.abs(values[np.isfinite(values)]) if values.size else values
    if unit in _SMALL and finite.size and 0 < np.max(finite) * k < 0.1:
        shown, k = _SMALL[unit]
    return shown, k


def _label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit and unit != "-" else (f"{name} [-]" if unit else name)


def _column(df: Any, name: str) -> np.ndarray:
    if name not in df.columns:
        from hydrodrive.scenario.schema import unknown

        cols = [c for c in df.columns if not c.startswith("trace.")]
        raise ParameterError("column", name, unknown("column", name, cols))
    return df[name].to_numpy()


def line(df: Any, x: str, y: str, units: dict[str, str], hue: str | None = None,
         ax: Any = None) -> Any:
    """`y` against `x` for the cases with status ok; one line per value of `hue`."""
    import matplotlib.pyplot as plt

    ok = df[df["status"] == "ok"]
    xs, ys = _column(ok, x).astype(float), _column(ok, y).astype(float)
    xu, xk = _scale(xs, units.get(x, ""))
    yu, yk = _scale(ys, units.get(y, ""))
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    groups = [(None, ok)] if hue is None else list(ok.groupby(hue, sort=True))
    hu, hk = _scale(_column(ok, hue).astype(float), units.get(hue, "")) if hue else ("", 1.0)
    for value, g in groups:
        g = g.sort_values(x)
        label = None if hue is None else f"{hue} = {float(value) * hk:.4g} {hu}".strip()
        many = len(g) > 60 and len(np.unique(g[x])) < len(g) / 2
        style = dict(ls="none", marker=".", alpha=0.5) if many else dict(marker="o", ms=3)
        ax.plot(g[x].to_numpy(float) * xk, g[y].to_numpy(float) * yk, label=label, **style)
    ax.set_xlabel(_label(x, xu))
    ax.set_ylabel(_label(y, yu))
    ax.grid(True, alpha=0.3)
    if hue is not None:
        ax.legend(fontsize="small")
    return ax.figure


def heatmap(df: Any, x: str, y: str, z: str, units: dict[str, str], ax: Any = None) -> Any:
    """`z` over a 2-D grid of `x` and `y` (cells of failed cases are blank)."""
    import matplotlib.pyplot as plt

    xv = np.unique(_column(df, x).astype(float))
    yv = np.unique(_column(df, y).astype(float))
    grid = np.full((yv.size, xv.size), np.nan)
    zs = _column(df, z).astype(float)
    zs = np.where(df["status"].to_numpy() == "ok", zs, np.nan)
    ix = np.searchsorted(xv, df[x].to_numpy(float))
    iy = np.searchsorted(yv, df[y].to_numpy(float))
    grid[iy, ix] = zs
    xu, xk = _scale(xv, units.get(x, ""))
    yu, yk = _scale(yv, units.get(y, ""))
    zu, zk = _scale(zs, units.get(z, ""))
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.8), layout="constrained")

    def geometric(v: np.ndarray) -> bool:
        """A log-spaced axis (a logspace range): cells and axis in log scale."""
        if v.size < 3 or np.any(v <= 0):
            return False
        r = np.diff(np.log(v))
        return bool(np.ptp(r) < 1e-6 * np.mean(r) and np.ptp(np.diff(v)) > 1e-6 * np.mean(v))

    def edges(v: np.ndarray, log: bool) -> np.ndarray:
        if v.size == 1:
            return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] == 0 else v[0] * np.array(
                [0.95, 1.05])
        w = np.log(v) if log else v
        mid = 0.5 * (w[1:] + w[:-1])
        e = np.concatenate([[2 * w[0] - mid[0]], mid, [2 * w[-1] - mid[-1]]])
        return np.exp(e) if log else e

    xlog, ylog = geometric(xv), geometric(yv)
    mesh = ax.pcolormesh(edges(xv, xlog) * xk, edges(yv, ylog) * yk, grid * zk, shading="flat")
    if xlog:
        ax.set_xscale("log")
    if ylog:
        ax.set_yscale("log")
    ax.figure.colorbar(mesh, ax=ax, label=_label(z, zu))
    ax.set_xlabel(_label(x, xu))
    ax.set_ylabel(_label(y, yu))
    return ax.figure


def plot_dataset(out: str | Path, x: str, y: str, *, hue: str | None = None,
                 z: str | None = None, path: str | Path | None = None) -> Path:
    """Plot a sweep folder; write the figure (PNG or SVG by suffix) atomically.

    Parameters
    ----------
    out : str or pathlib.Path
        The sweep folder.
    x, y : str
        Columns: a swept key or a metric. With `z`, the two axes of the heat map.
    hue : str, optional
        A column whose values get one line each.
    z : str, optional
        Heat-map colour column (then `hue` is not used).
    path : str or pathlib.Path, optional
        Figure file; default ``OUT/_plots/<y>_vs_<x>.png`` (or ``<z>_over_<x>_<y>.png``).
        A figure inside `out` is listed by the folder's marker and written holding its
        lock (so not while a sweep is writing there: docs/sweeps.md).

    Returns
    -------
    pathlib.Path
        The figure written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hydrodrive._io import atomic_write
    from hydrodrive.sweep.store import PLOTS, claim, read_dataset, read_marker

    out = Path(out)
    df = read_dataset(out)
    units = (read_marker(out) or {}).get("units", {})
    if z is not None:
        fig = heatmap(df, x, y, z, units)
        name = f"{z}_over_{x}_{y}.png"
    else:
        fig = line(df, x, y, units, hue=hue)
        name = f"{y}_vs_{x}.png"
    path = Path(os.path.abspath(out / PLOTS / name if path is None else path))
    fmt = path.suffix.lower().lstrip(".") or "png"
    inside = Path(os.path.abspath(out)) in path.parents
    try:
        if inside:  # listed by the folder's marker, written while holding its lock
            with claim(out, "keep") as c:
                c.write(path.relative_to(os.path.abspath(out)).as_posix(),
                        lambda tmp: fig.savefig(tmp, format=fmt, dpi=120))
        else:
            atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=120))
    finally:
        plt.close(fig)
    return path
