"""bench compare (hydrodrive side by side with scipy and CVODE): what is run, how the table is
computed from the runs, the CVODE runner, the CLI. No timed assertions: speed is measured by
``benchmarks/``, not by unit tests."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from hydrodrive import paper
from hydrodrive.bench import compare, cvode
from hydrodrive.cli import main
from hydrodrive.errors import ParameterError
from hydrodrive.simulation import simulate


def short_square():
    """The square-wave case cut to 0.6 s: one jump of the command (at 0.5 s), fast."""
    return dataclasses.replace(paper.square(), t_end=0.6)


@pytest.fixture(scope="module")
def record():
    seen = []
    rec = compare.run(cases=[short_square()], models=["generalised"],
                      names=["hydrodrive", "scipy-LSODA", "scipy-DOP853"], repeats=2,
                      progress=seen.append)
    return rec, seen


# --- the table from the runs (fake timings) ------------------------------------------------

def _fake(contender, wall, call, err, setting="common", rms=1e-8):
    return {"case": "c", "model": "generalised", "contender": contender, "setting": setting,
            "rtol": 1e-6, "t_end": 2.0, "wall": list(wall), "call": list(call),
            "err_final_m": err, "rms_x_m": rms, "rms_v_m_s": rms, "rms_p1_pa": rms,
            "rms_p2_pa": rms}


def test_ratios_are_computed_from_the_rounds():
    base = _fake("hydrodrive", [2.0, 1.0, 3.0], [4.0, 5.0, 6.0], err=1e-7)
    other = _fake("cvode-BDF", [20.0, 30.0, 9.0], [40.0, 10.0, 60.0], err=2e-7)
    rows = compare.rows_from_entries([base, other])
    b, o = rows
    assert b["ratio_wall"] == 1.0 and b["ratio_call"] == 1.0
    assert b["matches_hydrodrive"] is None
    # best over best: 9 / 1, 10 / 4
    assert o["wall_s"] == 9.0 and o["call_s"] == 10.0
    assert o["ratio_wall"] == 9.0 and o["ratio_call"] == 2.5
    # round by round: 20/2, 30/1, 9/3 -> median 10; 40/4, 10/5, 60/6 -> 10
    assert o["ratio_wall_median"] == 10.0 and o["ratio_call_median"] == 10.0
    assert o["wall_median_s"] == 20.0 and o["realtime_factor"] == 2.0 / 9.0
    assert o["repeats"] == 3 and o["matches_hydrodrive"] is False  # 2e-7 m > 1e-7 m
    assert list(o) == list(compare.ROW_KEYS)
    assert o["wall_grid_s"] is None and o["ratio_wall_grid"] is None  # not timed on a grid


def test_grid_ratios_are_computed_from_their_own_rounds():
    base = _fake("hydrodrive", [1.0, 1.0], [2.0, 2.0], err=1e-7)
    other = _fake("scipy-LSODA", [10.0, 10.0], [20.0, 20.0], err=1e-7)
    base.update(wall_grid=[2.0, 4.0], call_grid=[3.0, 5.0])
    other.update(wall_grid=[50.0, 40.0], call_grid=[60.0, 45.0])
    _, o = compare.rows_from_entries([base, other])
    assert o["ratio_wall"] == 10.0 and o["ratio_call"] == 10.0
    assert o["wall_grid_s"] == 40.0 and o["ratio_wall_grid"] == 20.0  # 40 / 2
    assert o["ratio_wall_grid_median"] == 17.5  # median of 50/2, 40/4
    assert o["ratio_call_grid"] == 15.0 and o["ratio_call_grid_median"] == 14.5
    other["wall_grid"] = [50.0]
    with pytest.raises(ValueError, match="same rounds"):
        compare.rows_from_entries([base, other])


def test_matching_needs_every_error_and_a_floored_final_target():
    base = _fake("hydrodrive", [1.0], [1.0], err=1e-12, rms=1e-8)
    # hydrodrive's final position right by chance (1e-12 m): the target is its RMS x (1e-8)
    assert compare.targets(base)["err_final_m"] == 1e-8
    assert compare.matches(_fake("x", [1.0], [1.0], err=5e-9, rms=1e-8), base)
    worse = _fake("x", [1.0], [1.0], err=5e-9, rms=1e-8)
    worse["rms_p2_pa"] = 2e-8  # one measure worse is enough to fail
    assert not compare.matches(worse, base)
    rows = compare.rows_from_entries([base, worse])
    assert rows[1]["matches_hydrodrive"] is False


def test_summary_puts_common_and_matched_ratios_side_by_side():
    base = _fake("hydrodrive", [1e-3], [2e-3], err=1e-8)
    lsoda = _fake("scipy-LSODA", [2e-2], [3e-2], err=1e-6)  # misses at 1e-6
    lsoda_m = dict(_fake("scipy-LSODA", [3e-2], [4e-2], err=1e-9, setting="matched"),
                   rtol=1e-8)
    dop = dict(_fake("scipy-DOP853", [4e-2], [5e-2], err=1e-9), matched_too=True)
    lines = compare.summary_markdown(compare.rows_from_entries(
        [base, lsoda, lsoda_m, dop])).splitlines()
    assert lines[0] == ("| case, model | hydrodrive wall (call) ms | scipy-LSODA × "
                        "| scipy-DOP853 × |")
    assert lines[2] == "| c, generalised | 1 (2) | 20 / 30 @1e-08 | 40 / 40 @1e-06 |"


def test_rounds_must_align_with_the_baseline():
    base = _fake("hydrodrive", [1.0, 2.0], [1.0, 2.0], err=1e-7)
    with pytest.raises(ValueError, match="same rounds"):
        compare.rows_from_entries([base, _fake("scipy-LSODA", [1.0], [1.0], err=1e-7)])
    with pytest.raises(ValueError, match="no hydrodrive entry"):
        compare.rows_from_entries([_fake("scipy-LSODA", [1.0], [1.0], err=1e-7)])


def test_time_rounds_alternates_and_rotates():
    order = []

    class R:
        class stats:
            wall_time = 0.5

    entries = [{"name": n, "wall": [], "call": [], "wall_grid": [], "call_grid": []}
               for n in "ab"]
    compare.time_rounds(entries, lambda e, o: order.append(e["name"] + o[0]) or R, 3)
    # (entry, output) pairs a-steps, a-grid, b-steps, b-grid, rotated by one per round
    assert order == ["as", "ag", "bs", "bg", "ag", "bs", "bg", "as", "bs", "bg", "as", "ag"]
    for e in entries:
        for key in ("wall", "wall_grid"):
            assert e[key] == [0.5] * 3
        assert len(e["call"]) == len(e["call_grid"]) == 3
        assert all(c >= 0.0 for c in e["call"] + e["call_grid"])


# --- a real run on one short case ----------------------------------------------------------

def test_every_setting_is_timed_in_the_same_rounds(record):
    rec, seen = record
    rows = rec["rows"]
    assert rows[0]["contender"] == "hydrodrive" and rows[0]["setting"] == "common"
    assert {r["contender"] for r in rows} == {"hydrodrive", "scipy-LSODA", "scipy-DOP853"}
    for r in rows:
        assert r["repeats"] == 2 and 0.0 < r["wall_s"] <= r["call_s"]
        assert 0.0 < r["wall_grid_s"] <= r["call_grid_s"]
        assert r["n_rhs"] > 0 and r["n_steps"] > 0
        # the grid does not change the steps of hydrodrive or scipy: same final position
        assert r["x_final_steps_m"] == r["x_final_m"]
    assert seen[0].startswith("square, generalised: references")
    assert any("timing" in s for s in seen)
    assert len(rec["load_before"]) == 3 and len(rec["load_after"]) == 3
    json.dumps(rec)  # the record is JSON as it is
    (ref,) = rec["references"]
    assert ref["python_rhs_call"]["scipy_ns"] > 0 and ref["python_rhs_call"]["cvode_ns"] > 0
    assert ref["ref_uncertainty"]["err_final_m"] < 1e-9  # m: the reference is far tighter
    md = compare.markdown(rec["rows"]).splitlines()
    assert len(md) == 2 + len(rec["rows"])
    assert all(line.count("|") - line.count("\\|") == md[1].count("|") for line in md)
    assert len(compare.references_markdown(rec["references"]).splitlines()) == 3


def test_side_by_side_script_writes_its_record(tmp_path, capsys, monkeypatch):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parent.parent / "benchmarks" / "side_by_side.py"
    spec = importlib.util.spec_from_file_location("side_by_side", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    monkeypatch.setattr(compare, "_case_list", lambda cases: [short_square()])
    monkeypatch.setattr(cvode, "available", lambda: False)
    out = tmp_path / "r.json"
    assert mod.main(["--repeats", "1", "--model", "fundamental", "--output", str(out)]) == 0
    rec = json.loads(out.read_text())
    assert rec["git"]["commit"] and rec["machine"]["cpu_count"] >= 1
    assert {r["contender"] for r in rec["rows"]} == {"hydrodrive", "scipy-LSODA",
                                                     "scipy-DOP853"}
    printed = capsys.readouterr().out
    assert "| square | fundamental | hydrodrive | common |" in printed
    assert "note: cvode-BDF, cvode-Adams skipped" in printed


def test_accuracy_is_that_of_the_runs(record):
    rec, _ = record
    case = short_square()
    ref = simulate(case.drive, case.command, case.t_end, rtol=1e-11, solver="rk45",
                   output_dt=compare.GRID_DT)
    assert rec["references"][0]["x_ref_m"] == float(ref.x[-1])
    for r in rec["rows"]:
        kw = {} if r["contender"] == "hydrodrive" else {
            "solver": "scipy", "scipy_method": r["contender"].split("-")[1]}
        res = simulate(case.drive, case.command, case.t_end, rtol=r["rtol"],
                       output_dt=compare.GRID_DT, **kw)
        assert res.t.size == 601
        assert r["x_final_m"] == float(res.x[-1])
        assert r["err_final_m"] == abs(float(res.x[-1]) - float(ref.x[-1]))
        assert r["rms_v_m_s"] == pytest.approx(math.sqrt(np.mean((res.v - ref.v) ** 2)),
                                               rel=1e-12)


def test_matched_rows_match_and_are_the_first_tolerance_that_does(record):
    rec, _ = record
    entries = rec["entries"]
    base = entries[0]
    for e in entries[1:]:
        if e["setting"] == "matched":
            assert e["rtol"] < compare.RTOL and e["matched"] and compare.matches(e, base)
            # every looser tolerance tried before it missed
            assert len(e["tried"]) >= 1 and e["tried"][-1][0] == e["rtol"]
        else:
            assert compare.matches(e, base) == bool(e.get("matched_too"))


def test_match_tolerance_tightens_until_it_matches():
    case = short_square()
    ref = compare.run_one(case, "generalised", "rk45", 1e-11)
    tight = compare._entry(case, "generalised", "hydrodrive", 1e-9, "common", ref,
                           compare.GRID_DT)
    m = compare.match_tolerance(case, "generalised", "scipy-DOP853", tight, ref,
                                rtols=(1e-5, 1e-7, 1e-10, 1e-12))
    assert [t[0] for t in m["tried"]][0] == 1e-5
    assert m["matched"] and compare.matches(m, tight)
    assert m["rtol"] == m["tried"][-1][0] > 1e-12
    for rtol, err in m["tried"][:-1]:  # the looser ones did not match
        e = compare._entry(case, "generalised", "scipy-DOP853", rtol, "x", ref,
                           compare.GRID_DT)
        assert e["err_final_m"] == err and not compare.matches(e, tight)


def test_bad_input():
    with pytest.raises(ParameterError, match="repeats"):
        compare.measure(repeats=0)
    with pytest.raises(ParameterError, match="case"):
        compare.measure(cases=["bogus"])
    with pytest.raises(ParameterError, match="contenders"):
        compare.contenders(["hydrodrive", "matlab"])
    with pytest.raises(ParameterError, match="model"):
        compare.measure(models=["third"])
    with pytest.raises(ParameterError, match="grid_dt"):
        compare.measure(grid_dt=0.0)


def test_cvode_is_skipped_with_a_note_when_missing(monkeypatch):
    monkeypatch.setattr(cvode, "available", lambda: False)
    run, notes = compare.contenders()
    assert run == ["hydrodrive", "scipy-LSODA", "scipy-DOP853"]
    assert len(notes) == 1 and "scikit-sundae is not installed" in notes[0]
    assert "hydrodrive[bench]" in notes[0]
    assert compare.contenders(["scipy-LSODA"]) == (["hydrodrive", "scipy-LSODA"], [])


# --- the CVODE runner -----------------------------------------------------------------------

def test_cvode_agrees_with_the_compiled_reference():
    pytest.importorskip("sksundae")
    case = short_square()
    for model in ("generalised", "fundamental"):
        ref = simulate(case.drive, case.command, case.t_end, model=model, rtol=1e-11,
                       solver="rk45", output_dt=compare.GRID_DT)
        for method in cvode.METHODS:
            calls = [0]
            res = cvode.simulate_cvode(case.drive, case.command, case.t_end, model=model,
                                       rtol=1e-9, output_dt=compare.GRID_DT, method=method,
                                       calls=calls)
            np.testing.assert_array_equal(res.t, ref.t)
            assert abs(res.x[-1] - ref.x[-1]) < 1e-8  # m; 0.15 m of travel
            assert np.max(np.abs(res.p1 - ref.p1)) < 2e3  # Pa, of 70 bar supply
            assert res.stats.solver == f"cvode-{method}" and res.stats.n_restarts == 1
            # CVODE's own count leaves out the Jacobian's difference quotients
            assert calls[0] >= res.stats.n_rhs > 0


def test_cvode_stops_at_the_jumps_and_fills_a_coarse_grid():
    pytest.importorskip("sksundae")
    case = paper.square()
    steps = cvode.simulate_cvode(case.drive, case.command, case.t_end, rtol=1e-7)
    # every internal step kept: each segment ends exactly on its breakpoint
    for b in (0.5, 1.0, 1.5, 2.0):
        assert b in steps.t
    assert steps.stats.n_steps == steps.t.size - 1 > 100
    # a grid with no sample inside a segment (only its end): scikit-sundae's one-step mode
    coarse = cvode.simulate_cvode(case.drive, case.command, case.t_end, rtol=1e-7,
                                  output_dt=0.5)
    np.testing.assert_array_equal(coarse.t, [0.0, 0.5, 1.0, 1.5, 2.0])
    for t in (0.5, 1.0, 1.5, 2.0):
        i = int(np.flatnonzero(steps.t == t)[-1])
        assert coarse.x[int(t / 0.5)] == steps.x[i]


def test_cvode_bad_input():
    pytest.importorskip("sksundae")
    case = short_square()
    for kw, field in (({"method": "RK4"}, "method"), ({"rtol": 0.5}, "rtol"),
                      ({"atol": -1.0}, "atol"), ({"output_dt": 0.0}, "output_dt")):
        with pytest.raises(ParameterError, match=field):
            cvode.simulate_cvode(case.drive, case.command, case.t_end, **kw)
    with pytest.raises(ParameterError, match="t_end"):
        cvode.simulate_cvode(case.drive, case.command, -1.0)


def test_a_run_that_leaves_the_model_says_so():
    # a 10-V step drives the piston into the rod-end stop at t = 0.69 s
    import hydrodrive as hd
    from hydrodrive.errors import ModelValidityWarning

    case = dataclasses.replace(paper.square(), command=hd.commands.step(10.0), t_end=1.0)
    rec = compare.run(cases=[case], models=["fundamental"], names=["hydrodrive"], repeats=1)
    (row,) = rec["rows"]
    assert len(row["warnings"]) == 1 and row["warnings"][0].startswith("end stop hit")
    assert any("left the model's validity: end stop hit" in n for n in rec["notes"])
    if cvode.available():
        with pytest.warns(ModelValidityWarning, match="end stop hit"):
            cvode.simulate_cvode(case.drive, case.command, case.t_end, model="fundamental")


# --- the CLI ---------------------------------------------------------------------------------

def run_cli(capsys, *args):
    with pytest.raises(SystemExit) as info:
        main(list(args))
    out = capsys.readouterr()
    return info.value.code, out.out, out.err


def test_cli_json_without_cvode(capsys, monkeypatch):
    monkeypatch.setattr(cvode, "available", lambda: False)
    code, out, err = run_cli(capsys, "bench", "compare", "--case", "square", "--model",
                             "fundamental", "--repeats", "1", "--format", "json")
    assert code == 0
    rec = json.loads(out)
    assert {r["contender"] for r in rec["rows"]} == {"hydrodrive", "scipy-LSODA",
                                                     "scipy-DOP853"}
    assert {r["model"] for r in rec["rows"]} == {"fundamental"}
    assert rec["machine"]["cpu_count"] >= 1 and rec["repeats"] == 1
    skip = [line for line in err.splitlines() if "scikit-sundae is not installed" in line]
    assert len(skip) == 1 and skip[0].startswith("note: cvode-BDF, cvode-Adams skipped")


@pytest.mark.parametrize("args", [("--case", "bogus"), ("--repeats", "0"),
                                  ("--model", "third"), ("--format", "xml")])
def test_cli_bad_input_exit_2(capsys, args):
    code, _, err = run_cli(capsys, "bench", "compare", *args)
    assert code == 2
    assert "Traceback" not in err and args[0] in err
