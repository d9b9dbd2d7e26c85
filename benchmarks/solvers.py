"""Compare the integrators on the paper's Table 3 cases: compiled DOPRI5 and Rosenbrock 2(3),
scipy LSODA and Radau on the same compiled RHS (the evidence for the default solver,
docs/models.md). Prints one Markdown row per case and model.

Run: python benchmarks/solvers.py
"""

from __future__ import annotations

import hydrodrive as hd
from hydrodrive.reproduce import cases

SOLVERS = (("rk45", {}), ("rosenbrock", {}), ("scipy", {"scipy_method": "LSODA"}),
           ("scipy", {"scipy_method": "Radau"}))


def main(repeats: int = 3) -> None:
    print("| case, model | DOPRI5 (compiled) | Rosenbrock 2(3) (compiled) "
          "| scipy LSODA (compiled RHS) | scipy Radau (compiled RHS) |")
    print("|---|---|---|---|---|")
    for make in cases.TABLE3_CASES:
        c = make()
        for model in ("generalised", "fundamental"):
            ref = hd.simulate(c.drive, c.command, c.t_end, model=model, rtol=1e-11,
                              solver="rk45").x[-1]
            cells = []
            for solver, kw in SOLVERS:
                runs = [hd.simulate(c.drive, c.command, c.t_end, model=model, solver=solver,
                                    **kw) for _ in range(repeats)]
                best = min(r.stats.wall_time for r in runs)
                r = runs[-1]
                cells.append(f"{best * 1e3:.3g} ms, {r.stats.n_steps} steps, "
                             f"{abs(r.x[-1] - ref) * 1e6:.2g} µm")
            print(f"| {c.name}, {model} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
