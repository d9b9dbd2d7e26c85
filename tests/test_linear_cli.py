"""`hydrodrive linearize` and `hydrodrive bode` through the real CLI entry point."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hydrodrive.cli import main

SCENARIO = """\
[drive]
preset = "moog76-102"

[command]
type = "step"
level = "2 V"

[simulation]
t_end = "0.5 s"
model = "fundamental"
"""


@pytest.fixture
def scenario(tmp_path: Path) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO)
    return p


def _run(args, capsys):
    with pytest.raises(SystemExit) as e:
        main(args)
    out = capsys.readouterr()
    return e.value.code, out.out, out.err


def test_linearize_prints_coefficients_and_json(scenario, capsys):
    code, out, err = _run(["linearize", str(scenario), "--at", "v=50 mm/s", "--x", "100 mm"],
                          capsys)
    assert code in (0, None), err
    assert "Kq =" in out and "ω_h" in out and "poles:" in out and "x = 100.00 mm" in out
    code, out, _ = _run(["linearize", str(scenario), "--at", "xs=10 um", "--json"], capsys)
    data = json.loads(out)
    assert data["operating_point"]["xs"] == pytest.approx(1e-5)
    assert data["states"] == ["xs", "x", "v", "p1", "p2"]
    assert data["omega_h"] > 0 and len(data["poles"]) == 5


def test_bode_writes_png_and_measures(scenario, tmp_path, capsys):
    png = tmp_path / "b.png"
    code, out, err = _run(["bode", str(scenario), "--input", "u", "--output", "v", "--measure",
                           "--points", "3", "-o", str(png), "--json"], capsys)
    assert code in (0, None), err
    data = json.loads(out)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data["measured"]["frequency_hz"]) == 3
    assert min(data["measured"]["coherence"]) > 0.99


@pytest.mark.parametrize("args, field", [
    (["linearize", "{s}", "--at", "xs=1 mm"], "xs"),
    (["linearize", "{s}", "--at", "v=5 m/s"], "v"),
    (["linearize", "{s}", "--x", "300 mm"], "x"),
    (["linearize", "{s}", "--at", "speed=3"], "--at"),
    (["linearize", "{s}", "--at", "v=3 bar"], "--at v"),
    (["bode", "{s}", "--output", "speed"], "output"),
    (["bode", "{s}", "--input", "voltage"], "input"),
    (["bode", "{s}", "-o", "{d}/nowhere/b.png"], "--output-file"),
])
def test_bad_input_exit_2(scenario, tmp_path, capsys, args, field):
    args = [a.format(s=scenario, d=tmp_path) for a in args]
    code, out, err = _run(args, capsys)
    assert code == 2
    assert err.startswith(f"error: {field}") or f"error: {field} " in err, err
    assert "Traceback" not in err


def test_bode_fast_operating_point_needs_a_higher_fmin(scenario, tmp_path, capsys):
    png = tmp_path / "b.png"
    args = ["bode", str(scenario), "--at", "v=90 mm/s", "--measure", "--points", "2",
            "-o", str(png)]
    code, _, err = _run(args, capsys)
    assert code == 2 and "error: frequencies" in err and not png.exists()
    code, out, err = _run([*args, "--fmin", "4 Hz"], capsys)
    assert code in (0, None), err
    assert png.exists() and "sim/lin [dB]" in out
