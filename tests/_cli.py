"""Run the hydrodrive CLI in-process from a test: :func:`cli`."""

from __future__ import annotations

import pytest

from hydrodrive.cli import main


def cli(args: list[object], capsys) -> tuple[int, str, str]:
    """``hydrodrive ARGS`` in this process: (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as info:
        main([str(a) for a in args])
    out = capsys.readouterr()
    code = info.value.code
    return (0 if code is None else int(code)), out.out, out.err
