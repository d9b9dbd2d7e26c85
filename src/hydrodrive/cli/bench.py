"""``hydrodrive bench``: benchmarks (timings, not tests). Logic in :mod:`hydrodrive.bench`."""

from __future__ import annotations

import typer

from hydrodrive.cli import app

bench_app = typer.Typer(
    help="Benchmarks: ns per evaluation, best of several runs.", no_args_is_help=True
)


@bench_app.command("xfactor")
def xfactor(
    n: int = typer.Option(1_000_000, "--n", help="Points for the vectorised/compiled runs."),
    n_fsolve: int = typer.Option(2_000, "--n-fsolve", help="Points for scipy fsolve."),
    repeat: int = typer.Option(5, "--repeat", help="Runs per method; the best is kept."),
    fmt: str = typer.Option("table", "--format", help="table, csv or json."),
) -> None:
    """X factor: exact (vectorised, compiled loop), quartic, compiled numerical, fsolve."""
    from hydrodrive.cli.xfactor import _check_format, emit
    from hydrodrive.errors import ParameterError

    _check_format(fmt)
    for option, value, low in (
        ("--n", n, 10),
        ("--n-fsolve", n_fsolve, 1),
        ("--repeat", repeat, 1),
    ):
        if value < low:
            raise ParameterError(option, value, f"must be an integer >= {low}")
    from hydrodrive.bench.xfactor import run

    rows = run(n=n, n_fsolve=n_fsolve, repeat=repeat)
    cols = [
        ("name", "method", ""),
        ("n", "points", ""),
        ("ns_per_eval", "ns / eval", ".1f"),
        ("evals_per_s", "evals / s", ".3g"),
        ("ratio_to_exact_loop", "× exact (loop)", ".1f"),
        ("ratio_to_exact_vectorised", "× exact (vectorised)", ".1f"),
    ]
    emit(rows, cols, fmt, "hydrodrive bench xfactor (best of runs, points in the underlap)")


app.add_typer(bench_app, name="bench")
