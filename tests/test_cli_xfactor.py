"""CLI: hydrodrive xfactor table/roots/plot and bench xfactor."""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import subprocess
import sys

import pytest

from hydrodrive.cli import main
from hydrodrive.xfactor import paper


def run(capsys, *args):
    with pytest.raises(SystemExit) as info:
        main(list(args))
    out = capsys.readouterr()
    return info.value.code, out.out, out.err


def test_table_json_has_the_papers_values(capsys):
    code, out, _ = run(capsys, "xfactor", "table", "--format", "json")
    assert code in (0, None)
    rows = json.loads(out)
    assert len(rows) == 15
    for row, (_, x_pub, root) in zip(rows, paper.TABLE1, strict=True):
        assert row["X_exact"] == pytest.approx(x_pub, rel=paper.TABLE1_RTOL)  # Table 1
        assert row["paper_root"] == root


def test_table_csv_points_and_options(capsys):
    code, out, _ = run(
        capsys,
        "xfactor",
        "table",
        "--gamma",
        "3",
        "--underlap",
        "10",
        "--points",
        "7",
        "--format",
        "csv",
    )
    assert code in (0, None)
    rows = list(csv.DictReader(io.StringIO(out)))
    assert len(rows) == 7
    assert float(rows[0]["xs_mm"]) == pytest.approx(-0.01)
    assert float(rows[0]["X_exact"]) == pytest.approx(9.0, rel=1e-15)
    assert float(rows[-1]["X_numerical"]) == 1.0


def test_table_rich(capsys):
    code, out, _ = run(capsys, "xfactor", "table")
    assert code in (0, None)
    assert "Table 1" in out and "2.637188916" in out and "X4" in out


def test_roots_json(capsys):
    code, out, _ = run(capsys, "xfactor", "roots", "--format", "json")
    assert code in (0, None)
    rows = json.loads(out)
    assert [r["gamma"] for r in rows] == [1.5, 1.9707, 2.5, 3.0, 4.0]
    assert rows[-1]["exact_share_x4"] == pytest.approx(1 / 3, rel=1e-15)
    assert rows[0]["paper_share_x4"] == 0.46  # Table 2


def test_plot_writes_png_atomically(capsys, tmp_path):
    target = tmp_path / "fig11.png"
    code, out, _ = run(capsys, "xfactor", "plot", "-o", str(target), "--points", "51")
    assert code in (0, None)
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig11.png"]  # no temp left


@pytest.mark.parametrize(
    "args, option",
    [
        (["xfactor", "table", "--gamma", "-1"], "--gamma"),
        (["xfactor", "table", "--gamma", "nan"], "--gamma"),
        (["xfactor", "table", "--underlap", "0"], "--underlap"),
        (["xfactor", "table", "--points", "1"], "--points"),
        (["xfactor", "table", "--format", "xml"], "--format"),
        (["xfactor", "roots", "--format", "yaml"], "--format"),
        (["xfactor", "plot", "-o", "/nonexistent-dir/x.png"], "--output"),
        (["bench", "xfactor", "--repeat", "0"], "--repeat"),
    ],
)
def test_bad_input_exit_2_with_message(capsys, args, option):
    code, out, err = run(capsys, *args)
    assert code == 2
    assert option in err and "Traceback" not in err
    assert "must" in err


def test_bench_small_json(capsys):
    code, out, _ = run(
        capsys,
        "bench",
        "xfactor",
        "--n",
        "20000",
        "--n-fsolve",
        "20",
        "--repeat",
        "1",
        "--format",
        "json",
    )
    assert code in (0, None)
    rows = json.loads(out)
    names = [r["name"] for r in rows]
    assert any("fsolve" in n for n in names) and any("numerical" in n for n in names)
    assert all(r["ns_per_eval"] > 0 for r in rows)


@pytest.mark.skipif(shutil.which("hydrodrive") is None, reason="console script not installed")
def test_console_script_bad_gamma_exit_2():
    env = dict(os.environ)
    proc = subprocess.run(
        ["hydrodrive", "xfactor", "table", "--gamma", "-1"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "--gamma = -1.0" in proc.stderr and "must be finite and > 0" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_cli_module_imports_only_typer():
    code = (
        "import sys, hydrodrive.cli.xfactor, hydrodrive.cli.bench; "
        "print(any(m in sys.modules for m in ('numba', 'numpy', 'matplotlib', 'scipy')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr
