"""Every docstring example of the installed package runs and prints what it says.

The doctests are collected from the imported modules (not from the source tree), so they run
against the same installed package as the rest of the suite, however it was installed.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import hydrodrive

MODULES = sorted(
    m.name for m in pkgutil.walk_packages(hydrodrive.__path__, prefix="hydrodrive.")
    if m.name != "hydrodrive.__main__"
)


def _examples(name: str) -> list[doctest.DocTest]:
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    return [t for t in finder.find(module) if t.examples]


WITH_EXAMPLES = [name for name in MODULES if _examples(name)]


def test_the_package_has_doctests():
    """The collection itself works: the package's public entry points carry examples."""
    assert "hydrodrive.simulation" in WITH_EXAMPLES
    assert "hydrodrive.xfactor" in WITH_EXAMPLES or "hydrodrive.xfactor.core" in WITH_EXAMPLES


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_doctests(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in _examples(name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, (
        f"{result.failed} of {result.attempted} doctest examples failed in {name}")
