"""One case in one process (what a worker runs): every failure is a row with its status."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import hydrodrive.simulation as simulation
from hydrodrive.errors import ModelValidityWarning
from hydrodrive.scenario import load_scenario
from hydrodrive.sweep.api import plan
from hydrodrive.sweep.runner import run_case

POS = Path(__file__).resolve().parents[1] / "examples" / "position_control.toml"


def _job():
    sc = load_scenario(POS, ["simulation.t_end=0.05 s"])
    return plan(sc, {"grid": {"supply.ps": ["70 bar"]}}, metrics=["final.x"]).job


def test_ok_row():
    row = run_case(_job(), 3, {"supply.ps": 7e6})
    assert row["status"] == "ok" and row["message"] == "" and row["case_id"] == 3
    assert np.isfinite(row["final.x"]) and row["wall_time"] > 0


def test_nan_state_and_validity_are_recorded(monkeypatch):
    real = simulation.simulate

    def nan_run(*args, **kwargs):
        import warnings

        res = real(*args, **kwargs)
        res.x[-1] = np.nan
        warnings.warn("left its validity", ModelValidityWarning, stacklevel=1)
        return res

    monkeypatch.setattr(simulation, "simulate", nan_run)
    row = run_case(_job(), 0, {"supply.ps": 7e6})
    assert row["status"] == "nan" and "non-finite" in row["message"]
    assert row["validity"] == "left its validity"


def test_unexpected_error_is_a_row(monkeypatch):
    def boom(*args, **kwargs):
        raise ZeroDivisionError("x")

    monkeypatch.setattr(simulation, "simulate", boom)
    row = run_case(_job(), 0, {"supply.ps": 7e6})
    assert row["status"] == "error" and row["message"] == "ZeroDivisionError: x"


def test_metric_error_is_a_row():
    job = _job()
    from dataclasses import replace

    bad = replace(job, custom=lambda r: {"final.x": 1.0})  # a name already taken
    row = run_case(bad, 0, {"supply.ps": 7e6})
    assert row["status"] == "metric_error" and "not a new name" in row["message"]
