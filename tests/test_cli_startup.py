"""Start-up hygiene of the CLI and the run's figure (docs/benchmarks.md, "Start-up").

What each command imports is checked in a fresh interpreter (the test process has
everything loaded already); the wall times themselves are measured by
``hydrodrive bench startup``, never here.
"""

from __future__ import annotations

import gc
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from _cli import cli
from hydrodrive import presets
from hydrodrive.result import VARIABLES, Result, SolverStats

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SRC = Path(__file__).resolve().parent.parent / "src"
SHORT = ["--set", "simulation.t_end=0.2s"]
HEAVY = ("rich", "numba", "matplotlib", "pandas", "scipy")



def imported_by(args: list[str]) -> list[str]:
    """The heavy modules a fresh interpreter has loaded after ``hydrodrive ARGS``."""
    code = (
        "import sys\n"
        "from hydrodrive.cli import main\n"
        "try:\n"
        f"    main({args!r})\n"
        "except SystemExit as e:\n"
        "    assert not e.code, e.code\n"
        f"print(sorted(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)\n"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(SRC), *filter(None, [os.environ.get("PYTHONPATH")])]))
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=False, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stderr.strip().splitlines()[-1].replace("'", '"'))


def fresh_modules(code: str, modules: tuple[str, ...]) -> list[str]:
    """Which of `modules` a fresh interpreter has loaded after running `code`."""
    script = f"{code}\nimport sys\nprint([m for m in {modules!r} if m in sys.modules])\n"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(SRC), *filter(None, [os.environ.get("PYTHONPATH")])]))
    proc = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                          text=True, check=False, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1].replace("'", '"'))


#: every heavy dependency: none is imported by ``import hydrodrive`` (its names are lazy)
ALL_HEAVY = ("numpy", "numba", "scipy", "pandas", "pyarrow", "xarray", "h5netcdf", "pint",
             "pydantic", "control", "dask", "distributed", "matplotlib", "rich", "typer",
             "sympy", "mpmath")


def test_import_hydrodrive_imports_nothing_heavy() -> None:
    """``import hydrodrive`` (and the version, and the names listed) costs no dependency."""
    assert fresh_modules("import hydrodrive as hd\nhd.__version__\ndir(hd)", ALL_HEAVY) == []


def test_public_names_import_only_what_they_need() -> None:
    """Presets and commands need numpy only; the simulator adds numba (which imports the
    scipy package) and nothing of the file, table, plot or unit layers."""
    assert fresh_modules("import hydrodrive as hd\nhd.presets.moog76_102()\nhd.commands.square"
                         "(5.0, 1.0)\nhd.Drive", ALL_HEAVY) == ["numpy"]
    loaded = fresh_modules("import hydrodrive as hd\nhd.simulate", ALL_HEAVY)
    assert "numba" in loaded and set(loaded) <= {"numba", "numpy", "scipy"}


def test_cli_defers_full_collections_while_a_command_runs(monkeypatch) -> None:
    """main() runs a command with rarer full garbage collections (the start-up heap of
    numba, pydantic and matplotlib lives as long as the process) and restores the
    interpreter's thresholds afterwards."""
    import hydrodrive.cli as cli_module

    seen: list[tuple[int, int, int]] = []
    monkeypatch.setattr(cli_module, "app", lambda **kw: seen.append(gc.get_threshold()))
    before = gc.get_threshold()
    cli_module.main(["--help"])
    assert seen and seen[0][:2] == before[:2]
    assert seen[0][2] == max(before[2], cli_module.GC_FULL_EVERY) > 10
    assert gc.get_threshold() == before


def test_help_imports_nothing_heavy() -> None:
    """--help is click's plain formatter: typer's rich one imports rich (~0.2 s)."""
    assert imported_by(["--help"]) == []
    assert imported_by(["run", "--help"]) == []


def test_check_imports_nothing_heavy() -> None:
    """check validates and prints (rich's table); no numba, matplotlib, pandas, scipy."""
    assert imported_by(["check", str(EXAMPLES / "square.toml")]) in ([], ["rich"])


def test_run_does_not_import_pandas_or_rich(tmp_path: Path) -> None:
    """The Parquet file is written without pandas (pa.array would import it, ~0.5 s); a
    run this short shows no progress bar, so rich is not imported either; the PNG is drawn
    by the forked figure process (hydrodrive.cli._figure_worker), so matplotlib is not
    imported by the command's own process."""
    loaded = imported_by(["run", str(EXAMPLES / "square.toml"), "-o", str(tmp_path / "o"),
                          *SHORT])
    assert "pandas" not in loaded and "rich" not in loaded
    assert "matplotlib" not in loaded
    assert (tmp_path / "o" / "figure.png").read_bytes()[:4] == b"\x89PNG"


def test_help_lists_whole_first_sentences(capsys, monkeypatch) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    code, out, _ = cli(["--help"], capsys)
    assert code == 0
    commands = out.split("Commands:")[1]
    assert "..." not in commands
    assert "summary.json." in " ".join(out.split())  # run's help, wrapped, not cut


def test_figure_png_by_default_svg_pdf_on_request(tmp_path: Path, capsys) -> None:
    scen = EXAMPLES / "square.toml"
    code, _, err = cli(["run", scen, "-o", tmp_path / "a", "-q", *SHORT], capsys)
    assert code == 0, err
    assert not (tmp_path / "a" / "figure.svg").exists()
    code, _, err = cli(["run", scen, "-o", tmp_path / "b", "-q", *SHORT,
                        "--figure", "png,svg,pdf"], capsys)
    assert code == 0, err
    b = tmp_path / "b"
    assert (b / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<svg" in (b / "figure.svg").read_text(encoding="utf-8")
    assert (b / "figure.pdf").read_bytes()[:5] == b"%PDF-"
    files = json.loads((b / "summary.json").read_text())["files"]
    assert files == ["timeseries.parquet", "figure.png", "figure.svg", "figure.pdf",
                     "summary.json"]
    code, _, err = cli(["run", scen, "-o", tmp_path / "c", "-q", *SHORT, "--figure", "none"],
                       capsys)
    assert code == 0, err
    assert sorted(os.listdir(tmp_path / "c")) == [".hydrodrive-output", "summary.json",
                                                  "timeseries.parquet"]


@pytest.mark.parametrize("bad", ["gif", "png,jpg", ""])
def test_figure_option_refuses_unknown_formats(bad: str, tmp_path: Path, capsys) -> None:
    code, _, err = cli(["run", EXAMPLES / "square.toml", "-o", tmp_path / "o", *SHORT,
                        "--figure", bad], capsys)
    assert code == 2 and "--figure" in err and "png, svg, pdf" in err
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()  # refused before anything is written


def _long_result(n: int) -> Result:
    rng = np.random.default_rng(3)
    arrays = {name: rng.normal(size=n) for name in VARIABLES}
    arrays["t"] = np.linspace(0.0, 10.0, n)
    arrays["p1"][n // 8 + 7] = 1e9  # a one-sample spike
    arrays["v"][n // 3 + 5] = -1e3
    stats = SolverStats("rk45", 1, 1, 0, 0, 0.1, 1e-6, 1e-6)
    return Result(**arrays, stats=stats, model="generalised", drive=presets.get("moog76-102"))


def test_figure_is_drawn_at_its_pixel_width_keeping_peaks() -> None:
    """A million samples are drawn from a few thousand points per line, peaks kept."""
    from hydrodrive.figure import POINTS_PER_PIXEL

    res = _long_result(1_000_001)
    fig = res.plot()
    limit = POINTS_PER_PIXEL * fig.get_figwidth() * fig.dpi + 10
    p1 = fig.axes[2].get_lines()[0]
    assert p1.get_label().startswith("P1")
    for line in fig.axes[2].get_lines()[:3] + fig.axes[3].get_lines()[:1]:
        assert len(line.get_xdata()) <= limit
    assert np.max(p1.get_ydata()) == pytest.approx(1e9 / 1e5)
    v = fig.axes[3].get_lines()[0]
    assert np.min(v.get_ydata()) == pytest.approx(-1e3 * 1e3)
    assert p1.get_rasterized()  # long lines are rasterised in SVG and PDF


def test_legends_fit_inside_the_figure() -> None:
    """The fixed layout leaves room right of the panels for the widest legend."""
    res = _long_result(2001)
    fig = res.plot(label="a very long label of the first run")
    fig = res.plot(ax=fig, label="and an even longer label of the second run")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    width = fig.get_figwidth() * fig.dpi
    legends = [a.get_legend() for a in fig.axes if a.get_legend() is not None]
    assert legends
    for leg in legends:
        assert leg.get_window_extent(renderer).x1 <= width + 0.5


def test_bench_startup_times_fresh_processes(capsys) -> None:
    """One round of `hydrodrive bench startup` on --help, against the same tree as a
    baseline: every row carries its times, its target and the before/after ratio."""
    code, out, err = cli(["bench", "startup", "--repeats", "1", "--only", "help",
                          "--baseline", SRC, "--format", "json"], capsys)
    assert code == 0, err
    (row,) = json.loads(out)
    assert row["name"] == "help" and row["target_s"] == 0.5
    assert 0.0 < row["best_s"] <= row["worst_s"] and row["baseline_best_s"] > 0.0
    assert row["speedup"] == pytest.approx(row["baseline_best_s"] / row["best_s"])


@pytest.mark.parametrize("args", [["--only", "import"], ["--repeats", "0"],
                                  ["--baseline", "/nonexistent/src"]])
def test_bench_startup_refuses_bad_options(args: list[str], capsys) -> None:
    code, _, err = cli(["bench", "startup", *args], capsys)
    assert code == 2 and args[0] in err and "Traceback" not in err


def test_wide_tick_labels_get_room_left_of_the_panels() -> None:
    """Tick labels such as "−0.0025" push the panels right (the fixed layout measures them)."""
    narrow = _long_result(2001).plot()
    res = _long_result(2001)
    res.u[:] = np.linspace(-0.0025, 0.0025, len(res))  # command panel: 7-character labels
    wide = res.plot()
    assert wide.axes[0].get_position().x0 > narrow.axes[0].get_position().x0
    wide.canvas.draw()
    renderer = wide.canvas.get_renderer()
    assert all(t.get_window_extent(renderer).x0 >= 0 for t in wide.axes[0].get_yticklabels())
    assert wide.axes[0].yaxis.label.get_window_extent(renderer).x0 >= 0


def test_bench_startup_cold_run_uses_an_empty_numba_cache(monkeypatch) -> None:
    """The cold row times `run` with NUMBA_CACHE_DIR set to a new, empty folder (checked by
    the timed command itself here, standing in for the 30-s run) and gives its CPU time."""
    import hydrodrive.bench.startup as startup

    probe = ("import os, sys; d = os.environ.get('NUMBA_CACHE_DIR', ''); "
             "sys.exit(0 if d and os.path.isdir(d) and not os.listdir(d) else 3)")
    cheap = {"help": [sys.executable, "-c", "pass"], "run": [sys.executable, "-c", probe]}
    monkeypatch.setattr(startup, "commands", lambda out, scenario=None: cheap)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    rows = startup.run(repeats=1, names=["help"], cold=True, baseline=SRC)
    assert [r["name"] for r in rows] == ["help", "cold-run"]
    cold = rows[-1]
    assert cold["target_s"] == startup.COLD_TARGET == 30.0
    assert cold["best_s"] > 0.0 and cold["cpu_s"] >= 0.0 and cold["baseline_cpu_s"] >= 0.0
    assert cold["met"] == (cold["best_s"] <= 30.0)
    assert "NUMBA_CACHE_DIR" not in os.environ
    assert startup.run(repeats=1, names=["help"])[-1]["name"] == "help"  # no cold by default
