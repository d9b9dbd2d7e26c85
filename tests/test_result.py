"""Tests of hydrodrive.result and hydrodrive._io: conversions, files, atomicity, plots."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import xarray as xr

import hydrodrive
from hydrodrive import _io
from hydrodrive.errors import ParameterError
from hydrodrive.params import Drive
from hydrodrive.result import VARIABLES, Result, SolverStats

SERIES = [n for n in VARIABLES if n != "t"]


def _stats(**kw) -> SolverStats:
    base = dict(solver="rk45", n_steps=123, n_rhs=800, n_rejected=4, n_jac=0,
                wall_time=1.5e-3, rtol=1e-6, atol=1e-9, success=True, message="ok",
                n_restarts=2)
    base.update(kw)
    return SolverStats(**base)


def analytic(model: str = "generalised", n: int = 401, drive: Drive | None = None) -> Result:
    """A smooth analytic trajectory: sinusoidal piston motion with consistent pressures."""
    drive = drive or Drive()
    c = drive.cylinder
    t = np.linspace(0.0, 2.0, n)
    w = 2 * np.pi * 1.5
    x = 0.125 + 0.05 * np.sin(w * t)  # [m]
    v = 0.05 * w * np.cos(w * t)  # [m/s]
    u = 10.0 * np.sin(w * t + 0.3)  # [V]
    xs = np.clip(drive.valve.gain * u, -drive.valve.stroke, drive.valve.stroke)
    und = drive.ports.underlap
    av1 = drive.ports.w * np.maximum(xs + und, 0.0)
    av2 = drive.ports.w * np.maximum(und - xs, 0.0)
    p1 = 20e5 + 10e5 * np.sin(w * t)
    p2 = 40e5 - 5e5 * np.cos(w * t)
    ae = 0.5 * (c.a1 + c.a2)
    ple = (p1 * c.a1 - p2 * c.a2) / ae
    X = np.full_like(t, np.nan) if model == "fundamental" else 1.0 + 0.5 * (1 + np.tanh(xs))
    q1 = c.a1 * v
    q2 = c.a2 * v
    return Result(t=t, u=u, xs=xs, av1=av1, av2=av2, X=X, x=x, v=v, p1=p1, p2=p2, ple=ple,
                  q1=q1, q2=q2, stats=_stats(), model=model, drive=drive,
                  meta={"command": "sine 1.5 Hz", "x0": 0.125})


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


# ------------------------------------------------------------------------- construction
def test_arrays_are_float64_and_len():
    r = analytic(n=17)
    assert len(r) == 17
    for name in VARIABLES:
        arr = getattr(r, name)
        assert arr.dtype == np.float64 and arr.shape == (17,)
    r2 = Result(**{**{n: list(range(3)) for n in VARIABLES}, "stats": _stats(),
                   "model": "fundamental", "drive": Drive()})
    assert r2.x.dtype == np.float64 and len(r2) == 3 and r2.meta == {}


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"p1": np.zeros(5)}, "result.p1"),
        ({"x": np.zeros((401, 1))}, "result.x"),
        ({"t": np.linspace(2.0, 0.0, 401)}, "result.t"),
        ({"model": "linear"}, "result.model"),
        ({"stats": {"solver": "rk45"}}, "result.stats"),
        ({"drive": {"supply": {}}}, "result.drive"),
    ],
)
def test_invalid_result_rejected(change, field):
    r = analytic()
    kw = {n: getattr(r, n) for n in VARIABLES}
    kw.update(stats=r.stats, model=r.model, drive=r.drive, meta=r.meta)
    kw.update(change)
    with pytest.raises(ParameterError) as info:
        Result(**kw)
    assert info.value.field == field


def test_empty_result_rejected():
    with pytest.raises(ParameterError, match="at least one sample"):
        Result(**{n: [] for n in VARIABLES}, stats=_stats(), model="generalised",
               drive=Drive())


def test_solver_stats_validation_and_dict():
    s = _stats(n_steps=np.int64(5))
    assert type(s.n_steps) is int and s.to_dict()["n_steps"] == 5
    assert json.loads(json.dumps(s.to_dict())) == s.to_dict()
    assert SolverStats("x", 1, 2, 0, 0, 0.1, 1e-6, 1e-8, True, "ok").n_restarts == 0
    for bad in ({"n_steps": -1}, {"n_rhs": 1.5}, {"n_jac": True}, {"wall_time": "1s"}):
        with pytest.raises(ParameterError):
            _stats(**bad)


def test_repr_is_a_short_summary():
    r = analytic()
    text = repr(r)
    assert text.startswith("Result(generalised model, 401 samples")
    assert f"{r.x[-1] * 1e3:.4g} mm" in text
    assert "rk45" in text and "123 steps" in text and "1.5 ms" in text
    assert "\n" not in text
    assert "FAILED (max steps)" in repr(
        Result(**{n: getattr(r, n) for n in VARIABLES}, stats=_stats(success=False,
               message="max steps"), model="generalised", drive=r.drive))


# ---------------------------------------------------------------------------- conversions
def test_to_pandas():
    r = analytic()
    df = r.to_pandas()
    assert df.index.name == "t"
    np.testing.assert_array_equal(df.index.to_numpy(), r.t)
    assert list(df.columns) == SERIES
    for name in SERIES:
        np.testing.assert_array_equal(df[name].to_numpy(), getattr(r, name))
    assert df.attrs["units"]["p1"] == "Pa" and df.attrs["units"]["t"] == "s"
    assert df.attrs["units"]["q1"] == "m^3/s" and df.attrs["units"]["X"] == "-"
    assert df.attrs["model"] == "generalised"


def test_to_xarray_attributes():
    r = analytic()
    ds = r.to_xarray()
    assert ds.sizes == {"time": 401}
    np.testing.assert_array_equal(ds["time"].to_numpy(), r.t)
    assert ds["time"].attrs["units"] == "s"
    for name in SERIES:
        assert ds[name].dims == ("time",)
        assert ds[name].attrs["units"] == VARIABLES[name][0]
        assert ds[name].attrs["long_name"] == VARIABLES[name][1]
    assert ds.attrs["model"] == "generalised"
    assert ds.attrs["hydrodrive_version"] == hydrodrive.__version__
    assert ds.attrs["solver_n_steps"] == 123 and ds.attrs["solver_success"] == 1
    assert json.loads(ds.attrs["solver_stats"]) == r.stats.to_dict()
    assert Drive.from_dict(json.loads(ds.attrs["parameters"])) == r.drive
    assert json.loads(ds.attrs["meta"]) == r.meta


# ---------------------------------------------------------------------------------- files
@pytest.mark.parametrize("model", ["generalised", "fundamental"])
def test_parquet_round_trip_with_units(tmp_path, model):
    r = analytic(model)
    for name in ("run.parquet", "run.pq"):
        path = r.save(tmp_path / name)
        assert path == tmp_path / name
        df = pd.read_parquet(path)
        assert list(df.columns) == list(VARIABLES)
        for var in VARIABLES:
            np.testing.assert_array_equal(df[var].to_numpy(), getattr(r, var))
        schema = pq.read_schema(path)
        for var, (unit, long) in VARIABLES.items():
            assert schema.field(var).metadata[b"unit"].decode() == unit
            assert schema.field(var).metadata[b"long_name"].decode() == long
        meta = json.loads(schema.metadata[b"hydrodrive"])
        assert meta["units"] == {k: u for k, (u, _) in VARIABLES.items()}
        assert meta["model"] == model
        assert Drive.from_dict(json.loads(meta["parameters"])) == r.drive
    assert _leftovers(tmp_path) == []


def test_csv_round_trip_same_names_as_parquet(tmp_path):
    r = analytic("fundamental")
    path = r.save(tmp_path / "run.csv")
    df = pd.read_csv(path)
    names = ["t", *r.to_pandas().columns]  # t, u, xs, ... as in Parquet and NetCDF
    assert list(df.columns) == names
    for name in names:
        np.testing.assert_array_equal(df[name].to_numpy(), getattr(r, name))
    assert df["X"].isna().all()  # the fundamental model has no X factor
    assert _leftovers(tmp_path) == []


def test_netcdf_round_trip(tmp_path):
    r = analytic()
    path = r.save(tmp_path / "run.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        ds.load()
    np.testing.assert_array_equal(ds["t"].to_numpy(), r.t)  # the name of every format
    for name in SERIES:
        np.testing.assert_array_equal(ds[name].to_numpy(), getattr(r, name))
        assert ds[name].attrs["units"] == VARIABLES[name][0]
        assert ds[name].dims == ("t",)
    assert ds["t"].attrs["units"] == "s"
    assert ds.attrs["model"] == "generalised"
    assert Drive.from_dict(json.loads(ds.attrs["parameters"])) == r.drive
    assert json.loads(ds.attrs["solver_stats"])["n_restarts"] == 2
    assert _leftovers(tmp_path) == []


def test_explicit_format_overrides_extension(tmp_path):
    r = analytic(n=5)
    path = r.save(tmp_path / "run.dat", format="csv")
    assert pd.read_csv(path).shape == (5, 13)
    with pytest.raises(ParameterError, match="format"):
        r.save(tmp_path / "run.csv", format="excel")


def test_unknown_extension_names_path_and_allowed(tmp_path):
    r = analytic(n=5)
    target = tmp_path / "run.xlsx"
    with pytest.raises(ParameterError) as info:
        r.save(target)
    msg = str(info.value)
    assert "run.xlsx" in msg
    for ext in (".parquet", ".pq", ".csv", ".nc"):
        assert ext in msg
    assert not target.exists() and _leftovers(tmp_path) == []


@pytest.mark.parametrize("name", ["run.csv", "run.parquet", "run.nc"])
def test_failing_writer_leaves_existing_file_untouched(tmp_path, monkeypatch, name):
    r = analytic()
    path = tmp_path / name
    r.save(path)
    good = path.read_bytes()

    def broken(self, *args, **kwargs):
        tmp = Path(args[0])
        assert tmp.parent == path.parent and tmp.suffix == path.suffix and tmp != path
        tmp.write_bytes(b"half a file")
        raise RuntimeError("disk on fire")

    if name.endswith(".csv"):
        monkeypatch.setattr(Result, "_write_csv", broken)
    elif name.endswith(".parquet"):
        monkeypatch.setattr(Result, "_write_parquet", broken)
    else:
        monkeypatch.setattr(Result, "_write_netcdf", broken)
    with pytest.raises(RuntimeError, match="disk on fire"):
        r.save(path)
    assert path.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


# ------------------------------------------------------------------------------------ _io
def test_atomic_path_keyboard_interrupt_cleans_up(tmp_path):
    path = tmp_path / "data.bin"
    _io.atomic_write_bytes(path, b"good")
    with pytest.raises(KeyboardInterrupt):
        with _io.atomic_path(path) as tmp:
            assert tmp.suffix == ".bin" and tmp.parent == tmp_path and tmp.exists()
            tmp.write_bytes(b"partial")
            raise KeyboardInterrupt
    assert path.read_bytes() == b"good"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.bin"]


def test_atomic_writes_and_permissions(tmp_path):
    p = _io.atomic_write_text(tmp_path / "a.txt", "héllo\nworld\n")
    assert p.read_bytes() == "héllo\nworld\n".encode()
    mask = os.umask(0o022)
    os.umask(mask)
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o666 & ~mask
    os.chmod(p, 0o640)
    _io.atomic_write_text(p, "again")
    assert p.read_text() == "again"
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o640  # an existing file keeps its mode
    seen = []
    out = _io.atomic_write(tmp_path / "b.json", lambda tmp: seen.append(tmp) or
                           tmp.write_text("{}"))
    assert out.read_text() == "{}" and seen[0].suffix == ".json" and not seen[0].exists()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.txt", "b.json"]


def test_atomic_path_missing_folder_raises(tmp_path):
    with pytest.raises(FileNotFoundError):
        _io.atomic_write_bytes(tmp_path / "no" / "such.bin", b"x")


# ----------------------------------------------------------------------------------- plot
@pytest.mark.parametrize(("ext", "magic"), [("png", b"\x89PNG"), ("svg", b"<svg"),
                                             ("pdf", b"%PDF")])
def test_plot_writes_a_non_empty_file(tmp_path, ext, magic):
    r = analytic()
    path = tmp_path / f"fig.{ext}"
    fig = r.plot(path)
    data = path.read_bytes()
    assert len(data) > 1000
    assert magic in data[:400]
    assert _leftovers(tmp_path) == []
    assert "generalised" in fig._suptitle.get_text() and "rk45" in fig._suptitle.get_text()


def test_plot_panels():
    r = analytic()
    fig = r.plot()
    axes = fig.get_axes()
    assert len(axes) == 5  # four panels + the X-factor twin axis
    labels = [ax.get_ylabel() for ax in axes]
    assert labels[:4] == ["spool xs [µm]", "pressure [bar]", "velocity [mm/s]",
                          "position [mm]"]
    assert labels[4] == "X factor [-]"
    # panels share the time axis
    ax_s, ax_p, ax_v, ax_x = axes[:4]
    assert ax_s.get_shared_x_axes().joined(ax_s, ax_x)
    # values are drawn in the plot units
    np.testing.assert_allclose(ax_p.get_lines()[0].get_ydata(), r.p1 / 1e5)
    np.testing.assert_allclose(ax_v.get_lines()[0].get_ydata(), r.v * 1e3)
    np.testing.assert_allclose(ax_x.get_lines()[0].get_ydata(), r.x * 1e3)
    np.testing.assert_allclose(ax_s.get_lines()[0].get_ydata(), r.xs * 1e6)
    assert len(r.plot(show_x=False).get_axes()) == 4
    assert len(analytic("fundamental").plot().get_axes()) == 4  # no X factor to show


def test_plot_bad_extension(tmp_path):
    with pytest.raises(ParameterError, match=".png"):
        analytic(n=5).plot(tmp_path / "fig.bmp")
    assert list(tmp_path.iterdir()) == []


# -------------------------------------------------------------------------------- summary
def test_summary_values_and_json():
    r = analytic()
    s = r.summary()
    json.dumps(s, allow_nan=False)
    assert s["model"] == "generalised" and s["hydrodrive_version"] == hydrodrive.__version__
    assert s["n_samples"] == 401 and s["duration"] == pytest.approx(2.0)
    w = 2 * np.pi * 1.5
    assert s["final"]["x"] == pytest.approx(0.125 + 0.05 * np.sin(2 * w))
    assert s["final"]["v"] == pytest.approx(0.05 * w * np.cos(2 * w))
    assert s["peaks"]["max_abs_v"] == pytest.approx(0.05 * w, rel=1e-3)
    assert s["peaks"]["max_p1"] == pytest.approx(30e5, rel=1e-3)
    assert s["peaks"]["min_p1"] == pytest.approx(10e5, rel=1e-3)
    assert s["peaks"]["max_p2"] == pytest.approx(45e5, rel=1e-3)
    assert s["peaks"]["min_p2"] == pytest.approx(35e5, rel=1e-3)
    assert s["peaks"]["min_pressure"] == s["peaks"]["min_p1"]
    assert s["stats"] == r.stats.to_dict()
    assert s["units"]["max_p1"] == "Pa" and s["units"]["max_abs_v"] == "m/s"


def test_summary_of_a_failed_run_stays_strict_json():
    r = analytic(n=5)
    r.v[-1] = np.nan
    s = r.summary()
    json.dumps(s, allow_nan=False)
    assert s["final"]["v"] is None
    assert s["peaks"]["max_abs_v"] is not None
