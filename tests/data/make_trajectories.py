"""Write ``trajectories.npz``, the saved trajectories that ``tests/test_trajectories.py``
holds every later change to (1e-12 relative).

    python tests/data/make_trajectories.py

Run it only when a change of results is intended and explained (in the commit message and
the changelog): the paper's Table 3 cases, both models, every accepted step; and every
example scenario in ``examples/`` on its own output grid.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import hydrodrive as hd
from hydrodrive.reproduce.cases import TABLE3_CASES
from hydrodrive.scenario import load_scenario

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
SIGNALS = ("t", "x", "v", "xs", "p1", "p2")


def runs():
    """(name, Result) of every saved run."""
    for make in TABLE3_CASES:
        case = make()
        for model in ("generalised", "fundamental"):
            yield (f"{case.name}-{model}",
                   hd.simulate(case.drive, case.command, case.t_end, model=model))
    for path in sorted((ROOT / "examples").glob("*.toml")):
        yield path.stem, load_scenario(path).run()


def main() -> None:
    out = {f"{name}/{k}": np.asarray(getattr(res, k)) for name, res in runs()
           for k in SIGNALS}
    np.savez_compressed(HERE / "trajectories.npz", **out)
    print(f"{len(out) // len(SIGNALS)} runs written to {HERE / 'trajectories.npz'}")


if __name__ == "__main__":
    main()
