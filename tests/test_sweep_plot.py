"""``hydrodrive sweep plot``: lines per hue and a heat map, units on the axes; bad columns."""

from __future__ import annotations

import pyarrow as pa
import pytest

from hydrodrive.errors import ParameterError
from hydrodrive.sweep.plot import heatmap, line, plot_dataset
from hydrodrive.sweep.store import Store, marker_for, read_dataset

UNITS = {"supply.ps": "Pa", "command.kp": "V/m", "overshoot": "-", "settling_time": "s"}


@pytest.fixture()
def out(tmp_path):
    schema = pa.schema([("case_id", pa.int64()), ("supply.ps", pa.float64()),
                        ("command.kp", pa.float64()), ("overshoot", pa.float64()),
                        ("settling_time", pa.float64()), ("status", pa.string()),
                        ("validity", pa.string())])
    rows = [{"case_id": 3 * i + j, "supply.ps": ps, "command.kp": kp,
             "overshoot": kp / ps, "settling_time": 1e-3 * kp,
             "status": "ok" if (i, j) != (0, 0) else "simulation_error", "validity": ""}
            for i, ps in enumerate([5e6, 1e7]) for j, kp in enumerate([100.0, 200.0, 400.0])]
    d = tmp_path / "out"
    with Store.open(d, "new", schema, marker_for("h", 6, UNITS, None)) as st:
        st.write(rows)
    return d


def test_lines_with_units(out):
    import matplotlib

    matplotlib.use("Agg")
    df = read_dataset(out)
    fig = line(df, "supply.ps", "overshoot", UNITS, hue="command.kp")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "supply.ps [bar]" and ax.get_ylabel() == "overshoot [-]"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["command.kp = 100 V/m", "command.kp = 200 V/m", "command.kp = 400 V/m"]
    # the failed case is not drawn: the kp = 100 line has one point
    assert len(ax.lines[0].get_xdata()) == 1


def test_heatmap_blank_for_failed(out):
    df = read_dataset(out)
    fig = heatmap(df, "supply.ps", "command.kp", "settling_time", UNITS)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "supply.ps [bar]" and ax.get_ylabel() == "command.kp [V/m]"
    grid = ax.collections[0].get_array()
    assert grid.shape == (3, 2) and grid.mask[0, 0] and grid.mask.sum() == 1
    assert fig.axes[1].get_ylabel() == "settling_time [s]"  # 0.1-0.4 s: kept in s


def test_cli_plot_writes_figures(out):
    from typer.testing import CliRunner

    from hydrodrive.cli import app

    r = CliRunner().invoke(app, ["sweep", "plot", str(out), "--x", "supply.ps", "--y",
                                 "overshoot", "--hue", "command.kp"])
    assert r.exit_code == 0, r.output
    png = out / "_plots" / "overshoot_vs_supply.ps.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = CliRunner().invoke(app, ["sweep", "plot", str(out), "--x", "supply.ps", "--y",
                                 "command.kp", "--z", "settling_time", "-o",
                                 str(out.parent / "map.svg")])
    assert r.exit_code == 0 and (out.parent / "map.svg").read_text().lstrip().startswith("<?xml")
    assert len(read_dataset(out)) == 6  # the figures are not part of the dataset


def test_unknown_column_and_not_a_sweep(out, tmp_path):
    with pytest.raises(ParameterError, match="did you mean 'overshoot'"):
        plot_dataset(out, "supply.ps", "overshot")
    with pytest.raises(ParameterError, match="not a sweep folder"):
        plot_dataset(tmp_path, "a", "b")
