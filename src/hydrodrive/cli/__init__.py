"""The ``hydrodrive`` command line (typer). Thin: parsing and printing only.

Every sub-module imports only typer at module level and its heavy dependencies
(numba, scipy, pandas, matplotlib) inside the command functions, so that
``hydrodrive --help`` and the fast commands start quickly.
"""

from __future__ import annotations

import sys

import typer

from hydrodrive import __version__

app = typer.Typer(
    name="hydrodrive",
    help="Simulate servovalve-controlled asymmetric hydraulic cylinder drives.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"hydrodrive {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """hydrodrive: the exact X factor, generalised and fundamental drive models, compiled."""


def _register() -> None:
    """Import the command modules, in the order their commands appear in ``--help``; each
    module adds its commands to ``app`` when imported."""
    from importlib import import_module

    for name in ("run", "reproduce", "xfactor", "linear", "sweep", "bench"):
        import_module(f"hydrodrive.cli.{name}")


_register()


def main(argv: list[str] | None = None) -> None:
    """Entry point of the console script: bad input -> message on stderr, exit code 2.

    ParameterError, SimulationError and file-system errors (OSError) print ``error: ...``
    on stderr and exit with code 2, without a traceback; Ctrl-C prints one line and exits
    with code 130.
    """
    from hydrodrive.errors import ParameterError, SimulationError

    try:
        app(args=argv, standalone_mode=True)
    except (ParameterError, SimulationError) as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(2)
    except OSError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(2)
    except KeyboardInterrupt:
        typer.echo("interrupted (Ctrl-C)", err=True)
        sys.exit(130)
    except SystemExit as exc:
        if exc.code == 130:  # typer turns Ctrl-C inside a command into exit code 130
            typer.echo("interrupted (Ctrl-C)", err=True)
        raise
