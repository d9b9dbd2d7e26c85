"""Every ```python block of README.md and docs/*.md runs, and does what the text says.

The blocks of one file run in order in one namespace (as a reader would type them into one
session), in a temporary folder that holds a copy of ``examples/`` (so ``"examples/..."``
paths resolve and written files land there). A block written as a doctest (``>>>`` lines with
the output below them) has its printed results checked; any other block must run without an
error. A claim in a plain block's comment is not checked, so docs state what they promise as
doctest output.
"""

from __future__ import annotations

import doctest
import re
import shutil
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_BLOCK = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
_FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def python_blocks(text: str) -> list[tuple[int, str]]:
    """(line number, source) of every ```python block of a Markdown text."""
    return [(text.count("\n", 0, m.start(1)) + 1, m.group(1)) for m in _BLOCK.finditer(text)]


def test_the_block_extractor_finds_python_blocks_only():
    text = ("intro\n```python\na = 1\n```\n```text\nnot = python\n```\n"
            "```python\n>>> a + 1\n2\n```\n")
    assert python_blocks(text) == [(3, "a = 1\n"), (9, ">>> a + 1\n2\n")]


def test_a_failing_doctest_block_is_caught(tmp_path):
    # the harness must be able to fail: a wrong output and a raising plain block
    with pytest.raises(AssertionError, match="doctest"):
        _run_blocks(tmp_path / "x.md", "```python\n>>> 1 + 1\n3\n```\n", {})
    with pytest.raises(AssertionError, match="ZeroDivisionError"):
        _run_blocks(tmp_path / "x.md", "```python\n1 / 0\n```\n", {})


def _run_blocks(path: Path, text: str, globs: dict) -> int:
    parser = doctest.DocTestParser()
    n = 0
    for line, src in python_blocks(text):
        name = f"{path.name}:{line}"
        if ">>>" in src:
            test = parser.get_doctest(src, globs, name, str(path), line)
            runner = doctest.DocTestRunner(optionflags=_FLAGS)
            out: list[str] = []
            runner.run(test, out=out.append, clear_globs=False)
            globs.update(test.globs)  # DocTest works on a copy: carry names to the next block
            if runner.failures:
                raise AssertionError(f"doctest {name} failed:\n" + "".join(out))
        else:
            try:
                exec(compile(src, name, "exec"), globs)
            except Exception as exc:  # noqa: BLE001 - reported with the block's place
                raise AssertionError(f"block {name} raised {type(exc).__name__}: {exc}") from exc
        n += 1
    return n


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_doc_examples_run(doc: Path, tmp_path, monkeypatch) -> None:
    text = doc.read_text(encoding="utf-8")
    if not python_blocks(text):
        pytest.skip("no python blocks")
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        # an example that leaves its model's validity is a doc bug: make it an error
        import hydrodrive as hd

        warnings.simplefilter("error", hd.ModelValidityWarning)
        assert _run_blocks(doc, text, {"__name__": "__docs__"}) > 0
