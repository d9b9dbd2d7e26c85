"""``hydrodrive reproduce``: the paper's tables and figures as one report (docs/reproduce.md).

Only typer (and the standard library) is imported at module level; the report code, numba,
matplotlib and rich are imported inside the command. The logic lives in
:mod:`hydrodrive.reproduce.report`; this module parses, shows progress and prints.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import typer

from hydrodrive.cli import app

__all__ = ["reproduce"]


@app.command()
def reproduce(
    output: Annotated[Path, typer.Option(
        "-o", "--output", help="Report folder (report.html, report.md, report.json, PNGs).")
    ] = Path("paper-report"),
    force: Annotated[bool, typer.Option(
        "--force", help="Replace an existing report folder (never a folder holding other "
        "files).")] = False,
    repeats: Annotated[int, typer.Option(
        "--repeats", help="Timed runs per Table 3 variant; each time is the best of them.",
        min=1)] = 5,
    quiet: Annotated[bool, typer.Option(
        "--quiet", "-q", help="No progress bar, no summary.")] = False,
) -> None:
    """Regenerate the paper's Tables 1-3 and Figs 10, 11, 14-18 as a self-contained report."""
    from hydrodrive.errors import ParameterError
    from hydrodrive.reproduce.report import build_report, check_output

    t0 = time.perf_counter()
    check_output(output, force)  # bad destination: message, exit 2, before any progress bar
    try:
        with _Bar(quiet) as bar:
            data = build_report(output, repeats=repeats, progress=bar, force=force)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ParameterError("output", str(output), f"{reason} ({type(exc).__name__})"
                             ) from None
    if not quiet:
        wall = time.perf_counter() - t0
        typer.echo(f"report written to {data.out_dir}  ({wall:.1f} s)")
        typer.echo(f"  {data.html_path}  (self-contained)")
        typer.echo(f"  {data.out_dir / 'report.md'}, report.json, "
                   f"{len(data.figures)} figures (PNG)")


class _Bar:
    """``progress(done, total, label)`` callback drawing a rich bar on stderr."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.bar: Any = None
        self.task: Any = None

    def __enter__(self) -> _Bar:
        if not self.quiet:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                Progress,
                TaskProgressColumn,
                TextColumn,
                TimeElapsedColumn,
            )

            self.bar = Progress(
                TextColumn("reproduce"), BarColumn(), TaskProgressColumn(),
                TimeElapsedColumn(), TextColumn("{task.description}"),
                console=Console(stderr=True), transient=False,
            )
            self.bar.start()
            self.task = self.bar.add_task("starting", total=1.0)
        return self

    def __call__(self, done: float, total: float, label: str) -> None:
        if self.bar is not None:
            self.bar.update(self.task, completed=done, total=total, description=label)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()
