"""bench sim: structure, reference errors, target check and the CLI (no timed assertions:
speed is measured by ``benchmarks/``, not by unit tests)."""

from __future__ import annotations

import csv
import io
import json
import math

import pytest

from hydrodrive.bench import sim
from hydrodrive.cli import main
from hydrodrive.errors import ParameterError
from hydrodrive.reproduce.cases import PAPER_TABLE3


@pytest.fixture(scope="module")
def square_rows():
    seen = []
    rows = sim.table3(repeats=1, cases=["square"], include_scipy=False,
                      progress=lambda done, total, label: seen.append((done, total, label)))
    return rows, seen


def test_rows_structure(square_rows):
    rows, _ = square_rows
    assert [r["variant"] for r in rows] == [
        "generalised-exact", "generalised-numerical", "fundamental"
    ]
    for r in rows:
        assert tuple(r) == sim.ROW_KEYS
        assert r["case"] == "square"
        assert r["solver"] == "auto"
        assert r["t_end"] == 2.0 and r["rtol"] == 1e-6 and r["repeats"] == 1
        assert r["realtime_factor"] > 0.0
        assert r["realtime_factor"] == pytest.approx(r["t_end"] / r["wall_s"])
        assert 0.0 < r["wall_s"] <= r["call_s"]
        assert r["n_steps"] > 0 and r["n_rhs"] >= 6 * r["n_steps"]
        assert r["n_restarts"] == 3  # the square wave switches at 0.5, 1.0 and 1.5 s
    x_factors = [r["x_factor"] for r in rows]
    assert x_factors == ["exact", "numerical", None]
    assert [r["target"] for r in rows] == [True, False, True]


def test_final_position_error_against_reference(square_rows):
    rows, _ = square_rows
    for r in rows:
        assert math.isfinite(r["err_final_m"]) and math.isfinite(r["ref_uncertainty_m"])
        assert r["err_final_m"] == pytest.approx(abs(r["x_final_m"] - r["x_ref_m"]), abs=0)
        # the piston moves (mid-stroke 0.125 m start), and the reference is tight
        assert abs(r["x_final_m"] - 0.125) > 1e-3
        assert r["ref_uncertainty_m"] < 1e-8
        # rtol 1e-6 lands within the 1 µm of the rtol 1e-11 reference
        assert r["err_final_m"] <= sim.TARGET_ERROR
        assert r["meets_error"] is True
    gen_exact, gen_num, fund = rows
    # the two X methods agree to the solver's tolerance; the models differ
    assert gen_exact["x_ref_m"] == pytest.approx(gen_num["x_ref_m"], abs=1e-9)
    assert abs(gen_exact["x_ref_m"] - fund["x_ref_m"]) > 1e-5


def test_paper_columns(square_rows):
    rows, _ = square_rows
    gen_exact, gen_num, fund = rows
    num, exact = PAPER_TABLE3["square"]
    assert gen_exact["paper_s"] == exact and gen_num["paper_s"] == num
    assert fund["paper_s"] is None
    for r in (gen_exact, gen_num):
        assert r["paper_ratio_numerical_exact"] == pytest.approx(5.13, abs=0.005)
        assert r["ratio_numerical_exact"] == pytest.approx(gen_num["wall_s"] / gen_exact["wall_s"])
    assert fund["ratio_numerical_exact"] is None
    assert all(r["ratio_scipy_compiled"] is None for r in rows)


def test_progress_reports_every_unit(square_rows):
    _, seen = square_rows
    total = 3 + 3  # three variants, three references (model, X method)
    assert [s[0] for s in seen] == list(range(1, total + 1))
    assert all(s[1] == total for s in seen)
    assert any("reference" in s[2] for s in seen)


def _row(rtf, err, target=True, case="c", variant="v"):
    return {"case": case, "variant": variant, "target": target, "realtime_factor": rtf,
            "err_final_m": err}


def test_meets_targets_logic():
    ok = sim.meets_targets([_row(3000.0, 1e-8), _row(2000.0, 1e-6), _row(5.0, 1.0, False)])
    assert ok["met"] is True and ok["checked"] == 2 and ok["misses"] == []
    assert ok["min_realtime_factor"] == 2000.0 and ok["max_err_final_m"] == 1e-6
    assert ok["min_realtime_factor_call"] is None and ok["call_met"] is False
    calls = [dict(_row(3000.0, 1e-8), realtime_factor_call=1500.0)]
    assert sim.meets_targets(calls)["met"] is True
    assert sim.meets_targets(calls)["call_met"] is False
    assert sim.meets_targets(calls)["min_realtime_factor_call"] == 1500.0
    bad = sim.meets_targets([_row(1999.0, 1e-8, variant="slow"),
                             _row(5000.0, 2e-6, variant="off"),
                             _row(10.0, 1e-3, variant="both"),
                             _row(float("nan"), 0.0, variant="nan")])
    assert bad["met"] is False
    assert [m["variant"] for m in bad["misses"]] == ["slow", "off", "both", "nan"]
    assert [len(m["missed"]) for m in bad["misses"]] == [1, 1, 2, 1]
    assert "real time" in bad["misses"][0]["missed"][0]
    assert "final position" in bad["misses"][1]["missed"][0]
    assert sim.meets_targets([_row(1.0, 1.0, False)])["met"] is False  # nothing checked
    assert sim.meets_targets([_row(500.0, 1e-8)], realtime=100.0)["met"] is True


@pytest.mark.parametrize("kwargs", [
    {"cases": ["nope"]}, {"cases": []}, {"repeats": 0}, {"repeats": 1.5}, {"rtol": 0.0},
    {"rtol": 0.5}, {"scipy_method": "Euler"},
])
def test_bad_arguments(kwargs):
    with pytest.raises(ParameterError):
        sim.table3(**kwargs)


def test_machine_info():
    m = sim.machine()
    for key in ("platform", "cpu_count", "numba", "numpy", "scipy", "python"):
        assert m[key]


def run(capsys, *args):
    with pytest.raises(SystemExit) as info:
        main(list(args))
    out = capsys.readouterr()
    return info.value.code, out.out, out.err


def test_cli_json_and_table(capsys):
    code, out, err = run(capsys, "bench", "sim", "--repeats", "1", "--case", "sawtooth",
                         "--no-scipy", "--format", "json")
    assert code in (0, None)
    rows = json.loads(out)
    assert [r["variant"] for r in rows] == [
        "generalised-exact", "generalised-numerical", "fundamental"
    ]
    assert all(tuple(r) == sim.ROW_KEYS and r["case"] == "sawtooth" for r in rows)
    assert all(r["realtime_factor"] > 0 and math.isfinite(r["err_final_m"]) for r in rows)
    assert "numba" in err and "targets" in err and "numerical/exact X" in err

    code, out, _ = run(capsys, "bench", "sim", "--repeats", "1", "--case", "sawtooth",
                       "--no-scipy", "--format", "csv")
    assert code in (0, None)
    got = list(csv.DictReader(io.StringIO(out)))
    assert len(got) == 3 and set(got[0]) == set(sim.ROW_KEYS)

    code, out, _ = run(capsys, "bench", "sim", "--repeats", "1", "--case", "sawtooth",
                       "--no-scipy")
    assert code in (0, None)
    assert "machine:" in out and "scipy" in out and "cpu" in out.lower()
    assert "generalised-numerical" in out and "paper" in out
    assert "targets met" in out or "targets NOT met" in out


@pytest.mark.parametrize("args", [
    ["--case", "nope"], ["--repeats", "0"], ["--rtol", "0"], ["--format", "xml"],
    ["--scipy-method", "Euler"],
])
def test_cli_bad_input_exit_2(capsys, args):
    code, _, err = run(capsys, "bench", "sim", "--no-scipy", *args)
    assert code == 2
    assert err.startswith("error: ")


def test_bench_dense_rows():
    # the dense-output benchmark: same steps with and without the 20,001-sample grid
    from hydrodrive.bench.sim import DENSE_SAMPLES, dense

    rows = dense(repeats=1, cases="square")
    assert [r["model"] for r in rows] == ["generalised", "fundamental"]
    for r in rows:
        assert r["samples"] == DENSE_SAMPLES
        assert r["n_steps"] > 0 and r["wall_grid_s"] > 0 and r["wall_steps_s"] > 0
        assert math.isfinite(r["ns_per_sample"])
