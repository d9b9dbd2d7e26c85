"""The worked example of docs/linear.md runs and prints what the page says it prints."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "linear.md"


@pytest.mark.slow
def test_worked_example_runs_and_prints_what_the_page_shows(tmp_path, monkeypatch):
    text = DOC.read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1
    shown = re.search(r"```\n\nprints\n\n((?:    .*\n)+)", text)
    assert shown, "the example's output must follow it, indented, after 'prints'"
    expected = [line[4:] for line in shown.group(1).splitlines()]
    monkeypatch.chdir(tmp_path)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        exec(compile(blocks[0], str(DOC), "exec"), {"__name__": "__docs__"})
    assert buf.getvalue().splitlines() == expected
