"""Results do not drift: every saved run (the paper's Table 3 cases on every step, each
example on its grid; ``tests/data/make_trajectories.py``) is reproduced to 1e-12 of each
signal's range, with the same number of samples.

The file was written by the tree that restructured the core (docs/architecture.md); its
step-only runs are bit-identical to those of the hand-wired core before it (commit ac54221).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"
_spec = importlib.util.spec_from_file_location("make_trajectories",
                                               DATA / "make_trajectories.py")
make = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make)

SAVED = np.load(DATA / "trajectories.npz")
NAMES = sorted({k.split("/")[0] for k in SAVED.files})


@pytest.fixture(scope="module")
def fresh():
    return dict(make.runs())


def test_every_run_is_saved(fresh):
    # a new example or case must be added to the file, and none may go missing
    assert sorted(fresh) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_run_matches_saved_trajectory(fresh, name):
    res = fresh[name]
    for k in make.SIGNALS:
        saved = SAVED[f"{name}/{k}"]
        now = np.asarray(getattr(res, k))
        assert now.shape == saved.shape, f"{name}: {k} has {now.shape}, saved {saved.shape}"
        scale = max(float(np.max(np.abs(saved))), 1e-300)
        err = float(np.max(np.abs(now - saved))) / scale
        assert err <= 1e-12, f"{name}: {k} differs by {err:.2e} of its range"
