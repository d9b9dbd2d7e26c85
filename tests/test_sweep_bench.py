"""``hydrodrive bench sweep`` runs (on a few cases: the 10,000-case figures are a benchmark,
not a test) and refuses bad options."""

from __future__ import annotations

from typer.testing import CliRunner

from hydrodrive.bench.sweep import run, space
from hydrodrive.cli import app


def test_bench_sweep_small():
    out = run(n=16, workers=(1,), sample=4)
    assert out["cases"] == 16 and out["sample"] == 4
    (r,) = out["runs"]
    assert r["cases"] == 16 and r["failed"] == 0
    assert r["wall_s"] >= r["start_s"] > 0 and r["cases_per_s"] > 0
    assert out["sim_ms"] > 0 and out["case_ms"] > 0
    assert len(space(10)["grid"]) == 4  # the benchmark's 4 swept parameters


def test_bench_sweep_bad_options():
    res = CliRunner().invoke(app, ["bench", "sweep", "--n", "0"])
    assert res.exit_code != 0 and "--n" in str(res.exception or res.output)
