"""`hydrodrive bench freqresp` runs and reports (timings are not asserted)."""

from __future__ import annotations

from hydrodrive.bench.freqresp import TARGET_S, run


def test_bench_freqresp_rows():
    rows = run(repeats=1, points=3, models=("fundamental",))
    assert [r["case"] for r in rows] == ["null", "extending"]
    for r in rows:
        assert r["points"] == 3 and r["wall_s"] > 0 and r["target_s"] == TARGET_S
        assert r["min_coherence"] > 0.99
