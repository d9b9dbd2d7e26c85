"""``hydrodrive xfactor``: the paper's Table 1, Table 2 and Fig 11, recomputed.

Only typer is imported at module level; numba, numpy and matplotlib load inside commands.
"""

from __future__ import annotations

import typer

from hydrodrive.cli import app

xfactor_app = typer.Typer(
    help="The X factor: the paper's Table 1, Table 2 and Fig 11 by every method.",
    no_args_is_help=True,
)

_PAPER_GAMMA = 11.43 / 5.8
_FORMATS = ("table", "csv", "json")
_FORMAT_HELP = "Output: table (rich, for a terminal), csv or json (for scripts)."


def _check_format(fmt: str) -> str:
    if fmt not in _FORMATS:
        from hydrodrive.errors import ParameterError

        raise ParameterError("--format", fmt, "must be one of " + ", ".join(_FORMATS))
    return fmt


def _check_positive(option: str, value: float, unit: str = "") -> float:
    import math

    if not (math.isfinite(value) and value > 0.0):
        from hydrodrive.errors import ParameterError

        raise ParameterError(option, value, "must be finite and > 0", unit)
    return value


def emit(rows: list[dict], columns: list[tuple[str, str, str]], fmt: str, title: str) -> None:
    """Print ``rows`` (list of dicts) as a rich table, CSV or JSON.

    ``columns`` is a list of (key, heading, number format) for the rich table; CSV and JSON
    carry every key at full precision.
    """
    if fmt == "json":
        import json

        typer.echo(json.dumps(rows, indent=1))
        return
    if fmt == "csv":
        import csv
        import sys

        keys = list(rows[0]) if rows else []
        for r in rows:
            keys += [k for k in r if k not in keys]
        w = csv.DictWriter(sys.stdout, fieldnames=keys, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title)
    for _, heading, _ in columns:
        table.add_column(heading, justify="right")
    for r in rows:
        cells = []
        for key, _, spec in columns:
            v = r.get(key, "")
            cells.append(format(v, spec) if isinstance(v, float) and spec else str(v))
        table.add_row(*cells)
    console = Console()
    if not console.is_terminal:  # piped: do not squeeze the columns to 80 characters
        console = Console(width=200)
    console.print(table)


@xfactor_app.command("table")
def table(
    gamma: float = typer.Option(_PAPER_GAMMA, "--gamma", help="Area ratio A1/A2 [-], > 0."),
    underlap: float = typer.Option(4.5, "--underlap", help="Valve underlap u [µm], > 0."),
    points: int = typer.Option(
        None, "--points", help="N evenly spaced positions over [-u, u] instead of the paper's 15."
    ),
    fmt: str = typer.Option("table", "--format", help=_FORMAT_HELP),
) -> None:
    """Table 1: X against spool displacement by every method, beside the paper's value."""
    _check_format(fmt)
    _check_positive("--gamma", gamma)
    _check_positive("--underlap", underlap, "µm")
    if points is not None and points < 2:
        from hydrodrive.errors import ParameterError

        raise ParameterError("--points", points, "must be an integer >= 2")
    from hydrodrive.xfactor import table1

    rows = table1(gamma, underlap * 1e-6, points)
    cols = [
        ("xs_mm", "xs (mm)", ".6f"),
        ("X_exact", "exact", ".10f"),
        ("X_quartic", "quartic (eq 48)", ".10f"),
        ("X_quartic-exact", "quartic-exact", ".10f"),
        ("X_numerical", "numerical", ".10f"),
        ("quartic_root", "eq 48 root", ""),
        ("exact_root", "exact root", ""),
    ]
    if rows and "X_paper" in rows[0]:
        cols += [
            ("X_paper", "X paper", ".9f"),
            ("paper_root", "paper root", ""),
            ("rel_err_exact", "exact vs paper", ".1e"),
        ]
    emit(rows, cols, fmt, f"Table 1: X factor, γ = {gamma:.6g}, u = {underlap:g} µm")


@xfactor_app.command("roots")
def roots(fmt: str = typer.Option("table", "--format", help=_FORMAT_HELP)) -> None:
    """Table 2: share of the underlap on roots X4 and X1 — paper, eq 48, exact 1/(1+√γ)."""
    _check_format(fmt)
    from hydrodrive.xfactor import table2

    cols = [
        ("gamma", "γ", ".4f"),
        ("paper_share_x4", "X4 paper", ".4f"),
        ("eq48_share_x4", "X4 eq 48", ".4f"),
        ("exact_share_x4", "X4 exact 1/(1+√γ)", ".4f"),
        ("paper_share_x1", "X1 paper", ".4f"),
        ("eq48_share_x1", "X1 eq 48", ".4f"),
        ("exact_share_x1", "X1 exact", ".4f"),
        ("s_star", "switch xs/u exact", ".5f"),
        ("s_eq48", "switch xs/u eq 48", ".5f"),
    ]
    emit(table2(), cols, fmt, "Table 2: root shares of the underlap")


@xfactor_app.command("plot")
def plot(
    output: str = typer.Option(..., "-o", "--output", help="PNG file to write."),
    gamma: float = typer.Option(_PAPER_GAMMA, "--gamma", help="Area ratio A1/A2 [-], > 0."),
    underlap: float = typer.Option(4.5, "--underlap", help="Valve underlap u [µm], > 0."),
    points: int = typer.Option(401, "--points", help="Number of spool positions, >= 2."),
) -> None:
    """Fig 11: the four Ferrari roots across the underlap (a) and the physical X (b)."""
    _check_positive("--gamma", gamma)
    _check_positive("--underlap", underlap, "µm")
    if points < 2:
        from hydrodrive.errors import ParameterError

        raise ParameterError("--points", points, "must be an integer >= 2")
    from pathlib import Path

    parent = Path(output).resolve().parent
    if not parent.is_dir():
        from hydrodrive.errors import ParameterError

        raise ParameterError("--output", output, "its folder must exist")
    from hydrodrive.xfactor.plot import plot_fig11

    path = plot_fig11(output, gamma, underlap * 1e-6, points)
    typer.echo(f"wrote {path}")


app.add_typer(xfactor_app, name="xfactor")
