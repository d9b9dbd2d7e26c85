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


@pytest.fixture(scope="module")
def square_rows():
    seen = []
    rows = sim.table3(repeats=1, cases=["square"], include_scipy=False,
                      progress=lambda done, total, label: seen.append((done, total, label)))
    return rows, seen


# Table 3 of the paper (seconds, MATLAB Simulink): numerical X, analytical X per case
PAPER_SECONDS = {"square": (5.49, 1.07), "sawtooth": (8.26, 1.23),
                 "underlap-sine": (1647.17, 8.50)}


def test_rows_are_the_runs_asked_for(square_rows):
    rows, _ = square_rows
    # include_scipy=False leaves out the scipy baseline; one row per compiled variant
    assert [r["variant"] for r in rows] == [
        "generalised-exact", "generalised-numerical", "fundamental"
    ]
    # every row has the same columns (a CSV needs that), all of them filled where they apply
    assert len({tuple(r) for r in rows}) == 1
    for r in rows:
        assert r["case"] == "square"
        assert 0.0 < r["wall_s"] <= r["call_s"]  # the integration is part of the call
        assert r["n_steps"] > 0 and r["n_rhs"] >= 6 * r["n_steps"]  # DOPRI5: 6 stages/step
        assert r["n_restarts"] == 3  # the square wave switches at 0.5, 1.0 and 1.5 s


def test_final_position_and_reference_are_the_simulators(square_rows):
    from hydrodrive import paper
    from hydrodrive.simulation import simulate

    rows, _ = square_rows
    case = paper.square()
    gen_exact, gen_num, fund = rows
    # the timed runs' final positions are simulate()'s at rtol 1e-6 (deterministic)
    for r, model, xf in ((gen_exact, "generalised", "exact"),
                         (gen_num, "generalised", "numerical"),
                         (fund, "fundamental", "exact")):
        res = simulate(case.drive, case.command, case.t_end, model=model, x_factor=xf,
                       rtol=1e-6, output_dt=case.output_dt)
        assert r["x_final_m"] == float(res.x[-1]), r["variant"]
    # the reference agrees with an independent tight run (rtol 1e-9, the default solver)
    tight = simulate(case.drive, case.command, case.t_end, rtol=1e-9, output_dt=case.output_dt)
    assert abs(gen_exact["x_ref_m"] - float(tight.x[-1])) < 1e-8
    for r in rows:
        assert math.isfinite(r["err_final_m"]) and math.isfinite(r["ref_uncertainty_m"])
        # the piston moves (mid-stroke 0.125 m start), and the reference is tight
        assert abs(r["x_final_m"] - 0.125) > 1e-3
        assert r["ref_uncertainty_m"] < 1e-8
        # rtol 1e-6 lands within the 1 µm of the rtol 1e-11 reference
        assert r["err_final_m"] <= sim.TARGET_ERROR
    # the two X methods agree to the solver's tolerance; the models differ
    assert gen_exact["x_ref_m"] == pytest.approx(gen_num["x_ref_m"], abs=1e-9)
    assert abs(gen_exact["x_ref_m"] - fund["x_ref_m"]) > 1e-5


def test_paper_columns(square_rows):
    rows, _ = square_rows
    gen_exact, gen_num, fund = rows
    num, ana = PAPER_SECONDS["square"]
    assert (gen_num["paper_s"], gen_exact["paper_s"]) == (num, ana)
    assert fund["paper_s"] is None
    for r in (gen_exact, gen_num):
        assert round(r["paper_ratio_numerical_exact"], 2) == 5.13  # 5.49 s / 1.07 s
    # the measured ratio is one number for the case, shown on both rows
    assert gen_exact["ratio_numerical_exact"] == gen_num["ratio_numerical_exact"] > 0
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


def _forced(rows, realtime_factor, err_final_m):
    """Copies of `rows` whose target rows are given these measurements."""
    out = []
    for r in rows:
        r = dict(r)
        if r["target"]:
            r["realtime_factor"], r["err_final_m"] = realtime_factor, err_final_m
        out.append(r)
    return out


@pytest.mark.parametrize("fmt", ["table", "json"])
def test_cli_verdict_for_a_forced_pass_and_a_forced_miss(capsys, monkeypatch, square_rows, fmt):
    """The verdict follows the measurements: rows that meet the targets print "targets met",
    a row 10x real time or 2 µm off prints "targets NOT met" naming the row and the miss.
    A miss is a result of the benchmark, not an error: the exit code stays 0."""
    rows, _ = square_rows
    cases = {
        "pass": (_forced(rows, 1e5, 1e-9), "targets met: all 2 target rows"),
        "slow": (_forced(rows, 10.0, 1e-9), "targets NOT met: 2 of 2 target rows miss"),
        "off": (_forced(rows, 1e5, 2e-6), "targets NOT met: 2 of 2 target rows miss"),
    }
    for name, (fake, verdict) in cases.items():
        monkeypatch.setattr(sim, "table3", lambda *a, _rows=fake, **k: _rows)
        code, out, err = run(capsys, "bench", "sim", "--repeats", "1", "--case", "square",
                             "--no-scipy", "--format", fmt)
        assert code in (0, None), name
        text = out if fmt == "table" else err
        assert verdict in text, (name, text[-400:])
        if name == "pass":
            assert "NOT met" not in text
            assert "(min 100000×)" in text and "(max 0.001 µm)" in text
        elif name == "slow":
            assert "square/generalised-exact: real time 10× < 2000×" in text
            assert "square/fundamental: real time 10× < 2000×" in text
        else:
            assert "final position error 2.00e-06 m > 1e-06 m" in text


@pytest.mark.parametrize("args", [
    ["--case", "nope"], ["--repeats", "0"], ["--rtol", "0"], ["--format", "xml"],
    ["--scipy-method", "Euler"],
])
def test_cli_bad_input_exit_2(capsys, args):
    code, _, err = run(capsys, "bench", "sim", "--no-scipy", *args)
    assert code == 2
    assert err.startswith("error: ")


def test_bench_and_reproduce_share_the_paper_without_importing_each_other() -> None:
    """The paper's cases, γ, eq 48's coefficients and Table 3 live in one neutral module
    (hydrodrive.paper, with the X-factor tables in hydrodrive.xfactor.paper)."""
    import ast
    from pathlib import Path

    import hydrodrive

    root = Path(hydrodrive.__file__).parent

    def imports(folder: str) -> set[str]:
        out = set()
        for f in (root / folder).glob("*.py"):
            for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
                if isinstance(node, ast.ImportFrom) and node.module:
                    out.add(node.module)
                elif isinstance(node, ast.Import):
                    out.update(a.name for a in node.names)
        return out

    assert not any(m.startswith("hydrodrive.bench") for m in imports("reproduce"))
    assert not any(m.startswith("hydrodrive.reproduce") for m in imports("bench"))
    from hydrodrive import paper
    from hydrodrive.bench import sim
    from hydrodrive.xfactor import kernels

    assert sim.PAPER_TABLE3 is paper.PAPER_TABLE3 and sim.PAPER_RATIO is paper.PAPER_RATIO
    assert (kernels._C3, kernels._C2, kernels._C1, kernels._C0) == paper.EQ48_COEFFICIENTS
    # the eq 48 numbers are written once in the package (xfactor/paper.py)
    hits = [f for f in root.rglob("*.py") if "0.09352" in f.read_text(encoding="utf-8")]
    assert [f.relative_to(root).as_posix() for f in hits] == ["xfactor/paper.py"]


def test_bench_dense_rows():
    # the dense-output benchmark: same steps with and without the 20,001-sample grid
    from hydrodrive.bench.sim import DENSE_SAMPLES, dense

    rows = dense(repeats=1, cases="square")
    assert [r["model"] for r in rows] == ["generalised", "fundamental"]
    for r in rows:
        assert r["samples"] == DENSE_SAMPLES
        assert r["n_steps"] > 0 and r["wall_grid_s"] > 0 and r["wall_steps_s"] > 0
        assert math.isfinite(r["ns_per_sample"])
