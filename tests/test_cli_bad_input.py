"""Bad input catalogue: every case runs through the real CLI entry point.

Each case ends with exit code 2, a message on stderr naming what is wrong and what is
allowed, no traceback, and a pre-existing output folder left byte-identical (every case runs
``hydrodrive run ... -o OUT --force`` against an OUT holding an earlier result, a folder that
``--force`` may replace, unless it tests the output folder itself). Most cases call
:func:`hydrodrive.cli.main` in-process (fast); a handful go through ``python -m hydrodrive``
in a subprocess.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from hydrodrive import limits
from hydrodrive.cli import main

BASE = """\
[drive]
preset = "moog76-102"

[command]
type = "square"
amplitude = "5 V"
frequency = "0.5 Hz"

[simulation]
t_end = "0.05 s"
output_dt = "1 ms"
"""

GOOD = b"a good result from an earlier run\n"
#: the marker of an earlier run's folder: --force may replace the files it lists
MARKER = b'{"written_by": "hydrodrive", "kind": "run", "files": ["keep.txt"]}\n'


def edit(old: str, new: str) -> str:
    """BASE with one exact substring replaced (the substring must be there)."""
    assert old in BASE, old
    return BASE.replace(old, new, 1)


def add(section: str) -> str:
    """BASE with a TOML fragment appended."""
    return BASE + "\n" + section + "\n"


TABLE = """\
[command]
type = "table"
csv = "cmd.csv"
[simulation]
t_end = "0.05 s"
"""


@dataclass
class Case:
    id: str
    toml: str | None = BASE
    args: list[str] = field(default_factory=list)
    expect: tuple[str, ...] = ()
    files: dict[str, str] = field(default_factory=dict)
    cmd: str = "run"  # "run" (with -o OUT --force) or "check"
    scenario: str = "scenario.toml"


CASES = [
    Case("missing-file", toml=None, expect=("scenario", "nope.toml", "file not found"),
         scenario="nope.toml"),
    Case("scenario-is-a-folder", toml=None, scenario=".", expect=("is a folder",)),
    Case("malformed-toml", toml="[drive\npreset = 1\n", expect=("is not valid TOML",)),
    Case("unknown-key", toml=add('[drive.supply]\npss = "70 bar"'),
         expect=("drive.supply.pss", "did you mean 'ps'?", "allowed: ps, pt")),
    Case("unknown-top-level-table", toml=BASE.replace("[simulation]", "[simulaton]"),
         expect=("simulaton", "did you mean 'simulation'?", "simulation: missing")),
    Case("unknown-command-key", toml=edit('amplitude = "5 V"', 'amplitud = "5 V"'),
         expect=("command.amplitud", "did you mean 'amplitude'?", "command.amplitude: missing")),
    Case("wrong-dimension", toml=add('[drive.supply]\nps = "70 kg"'),
         expect=('drive.supply.ps = "70 kg": expected a pressure (e.g. "70 bar", Pa), got mass',)),
    Case("unknown-unit", toml=add('[drive.supply]\nps = "70 barr"'),
         expect=("drive.supply.ps", "unknown unit 'barr'", "expected a pressure")),
    Case("no-number", toml=add('[drive.supply]\nps = "bar"'),
         expect=("drive.supply.ps", "must start with a number")),
    Case("decimal-comma", toml=add('[drive.supply]\nps = "1,5 bar"'),
         expect=("drive.supply.ps", "decimal point")),
    Case("nan-quantity", toml=add('[drive.supply]\nps = "nan bar"'),
         expect=("drive.supply.ps", "must start with a number")),
    Case("negative-area", toml=add('[drive.cylinder]\na1 = "-11.43 cm^2"'),
         expect=('drive.cylinder.a1 = "-11.43 cm^2"', "must be > 0")),
    Case("zero-area", toml=add("[drive.cylinder]\na2 = 0"),
         expect=("drive.cylinder.a2 = 0", "must be > 0")),
    Case("stroke-zero", toml=add('[drive.cylinder]\nstroke = "0 mm"'),
         expect=("drive.cylinder.stroke", "must be > 0")),
    Case("dead-volume-negative", toml=add('[drive.cylinder]\nv01 = "-1 cm^3"'),
         expect=("drive.cylinder.v01", "must be >= 0")),
    Case("supply-below-tank", toml=add('[drive.supply]\nps = "5 bar"\npt = "10 bar"'),
         expect=("drive.supply.ps", "must be > supply.pt")),
    Case("t_end-zero", toml=edit('t_end = "0.05 s"', 't_end = "0 s"'),
         expect=("simulation.t_end", "must be >= 1e-06 s")),
    Case("unknown-model", toml=edit("[simulation]", '[simulation]\nmodel = "generalsed"'),
         expect=("simulation.model", "did you mean 'generalised'?", "fundamental")),
    Case("unknown-x-factor", args=["--x-factor", "quartik"],
         expect=("simulation.x_factor", "did you mean 'quartic'?", "numerical", "(from --set)")),
    Case("unknown-preset", toml=edit('preset = "moog76-102"', 'preset = "moog76"'),
         expect=("drive.preset", "did you mean 'moog76-102'?")),
    Case("unknown-command-type", toml=edit('type = "square"', 'type = "squar"'),
         expect=("command.type", "did you mean 'square'?", "position_control")),
    Case("missing-command-type", toml=edit('type = "square"\n', ""),
         expect=("command.type", "missing", "sawtooth")),
    Case("frequency-zero", toml=edit('frequency = "0.5 Hz"', 'frequency = "0 Hz"'),
         expect=("command.frequency", "must be > 0 Hz")),
    Case("frequency-negative", toml=edit('frequency = "0.5 Hz"', 'frequency = "-2 Hz"'),
         expect=('command.frequency = "-2 Hz"', "must be > 0 Hz")),
    Case("csv-nan", toml=TABLE, files={"cmd.csv": "t,u\n0,0\n0.01,nan\n0.02,1\n"},
         expect=("command.csv", "finite", "line 3")),
    Case("csv-unsorted", toml=TABLE, files={"cmd.csv": "t,u\n0,0\n0.02,1\n0.01,1\n"},
         expect=("command.csv", "strictly increasing", "line 4")),
    Case("csv-missing-column", toml=TABLE.replace('csv = "cmd.csv"',
                                                  'csv = "cmd.csv"\ntime_column = "time"'),
         files={"cmd.csv": "t,u\n0,0\n0.02,1\n"}, expect=("command.csv", "'time'", "columns")),
    Case("csv-missing-file", toml=TABLE, expect=("command.csv", "file not found")),
    Case("csv-bad-time-unit", toml=TABLE.replace('csv = "cmd.csv"',
                                                 'csv = "cmd.csv"\ntime_unit = "mm"'),
         files={"cmd.csv": "t,u\n0,0\n0.02,1\n"},
         expect=("command.time_unit", "expected a time", "got length")),
    Case("table-csv-and-inline",
         toml=TABLE.replace('csv = "cmd.csv"',
                            'csv = "cmd.csv"\nt = [0, "1 s"]\nvalues = [0, "1 V"]'),
         expect=("command.csv", "not both")),
    Case("table-length-mismatch", toml=TABLE.replace('csv = "cmd.csv"',
                                                     't = [0, "1 s", "2 s"]\nvalues = [0, "1 V"]'),
         expect=("command.values", "must match")),
    Case("set-no-equals", args=["--set", "supply.ps"],
         expect=("--set", "expected path=value", 'supply.ps="100 bar"')),
    Case("set-empty-value", args=["--set", "supply.ps="], expect=("--set", "path=value")),
    Case("set-unknown-field", args=["--set", "supply.pss=100 bar"],
         expect=("drive.supply.pss", "did you mean 'ps'?", "(from --set)")),
    Case("set-unknown-root", args=["--set", "suply.ps=100 bar"],
         expect=("--set", "did you mean 'supply'?")),
    Case("set-into-a-value", args=["--set", "command.amplitude.x=1"],
         expect=("--set", "command.amplitude is a string, not a table")),
    Case("set-wrong-dimension", args=["--set", "supply.ps=3 s"],
         expect=('drive.supply.ps = "3 s"', "expected a pressure", "got time", "(from --set)")),
    Case("table-for-number", toml=add("[drive.supply]\nps = { value = 1 }"),
         expect=("drive.supply.ps = {value = 1}", "got a table")),
    Case("number-for-table", toml="command = 5\n[simulation]\nt_end = 1\n",
         expect=("command = 5", "expected a table")),
    Case("boolean-for-number", toml=add("[drive.load]\nmass = true"),
         expect=("drive.load.mass = true", "expected a mass", "got a boolean")),
    Case("rtol-zero", toml=edit('output_dt = "1 ms"', "rtol = 0"),
         expect=("simulation.rtol = 0", "must be >= 1e-13")),
    Case("rtol-too-large", toml=edit('output_dt = "1 ms"', "rtol = 0.5"),
         expect=("simulation.rtol = 0.5", f"must be <= {limits.RTOL_MAX:g}")),
    Case("output_dt-longer-than-t_end", toml=edit('output_dt = "1 ms"', 'output_dt = "1 s"'),
         expect=('simulation.output_dt = "1 s"', "must be <= t_end")),
    Case("missing-t_end", toml=edit('t_end = "0.05 s"\n', ""),
         expect=("simulation.t_end", "missing")),
    Case("missing-command", toml='[simulation]\nt_end = "1 s"\n',
         expect=("command", "missing", "required")),
    Case("controller-negative-gain",
         toml='[command]\ntype = "position_control"\nkp = "-5 V/m"\nreference = "0.1 m"\n'
              '[simulation]\nt_end = "0.05 s"\n',
         expect=("command.kp", "must be >= 0")),
    Case("controller-reference-wrong-unit",
         toml='[command]\ntype = "position_control"\nkp = "500 V/m"\nreference = "5 V"\n'
              '[simulation]\nt_end = "0.05 s"\n',
         expect=("command.reference", "expected a length", "got voltage")),
    Case("max-steps-exceeded", toml=edit('output_dt = "1 ms"', "max_steps = 5"),
         expect=("max_steps",)),
    Case("wall-time-exceeded", toml=edit('output_dt = "1 ms"', 'max_wall_time = "1 ns"'),
         expect=("wall-time limit",)),
    Case("bad-format", args=["--format", "xls"], expect=("xls", "parquet", "netcdf")),
    Case("check-bad-input", cmd="check", toml=add('[drive.supply]\nps = "70 kg"'),
         expect=("drive.supply.ps", "got mass")),
    # a quantity is one number and a unit (each of these was misread)
    *[Case(f"malformed-quantity-{i}", args=["--set", f"supply.ps={text}"],
           expect=("drive.supply.ps", text, "one number and a unit", "(from --set)"))
      for i, text in enumerate(["70 bar 2", "70 bar + 30 bar", "70 bar!", "70 bar # typo",
                                "1 🔥 bar"])],
    Case("malformed-volume", toml=add('[drive.cylinder]\nv01 = "50 cm^3 0"'),
         expect=('drive.cylinder.v01 = "50 cm^3 0"', "unexpected '0'")),
    Case("inf-in-unit", toml=add('[drive.load]\nviscous = "1 N*s/inf"'),
         expect=("drive.load.viscous", "'inf' is not a unit")),
    Case("check-malformed-quantity", cmd="check", args=["--set", "supply.ps=70 bar 2"],
         expect=("drive.supply.ps", "unexpected '2'")),
    # check runs the same validation as run, output size included
    *[Case(f"{cmd}-{name}", cmd=cmd, args=["--set", setting], expect=expect)
      for cmd in ("check", "run")
      for name, setting, expect in [
          ("x0-outside-stroke", "simulation.x0=1 km",
           ("simulation.x0", "within the stroke", "250 mm")),
          ("max_steps-1e300", "simulation.max_steps=1e300",
           ("simulation.max_steps", "expected an integer")),
          ("max_steps-inf", 'simulation.max_steps="inf"', ("simulation.max_steps", '"inf"')),
          ("output_dt-denormal", "simulation.output_dt=5e-324 s",
           ("simulation.output_dt", "samples", f"at most {limits.MAX_OUTPUT_SAMPLES:,}")),
          ("output_dt-1e-300", "simulation.output_dt=1e-300 s",
           ("simulation.output_dt", "bytes")),
          ("t_end-denormal", "simulation.t_end=5e-324 s", ("simulation.t_end", ">= 1e-06 s")),
          ("t_end-1e9", "simulation.t_end=1e9 s",
           ("simulation.output_dt", "1,000,000,000,001 samples", "TiB")),
          ("frequency-1GHz", "command.frequency=1 GHz",
           ("command.frequency", "solver steps", "max_steps = 2,000,000")),
          ("frequency-1e300", "command.frequency=1e300 Hz", ("command.frequency", "1e+299")),
          ("rtol-1e-300", "simulation.rtol=1e-300", ("simulation.rtol", ">= 1e-13")),
          ("atol-1e300", "simulation.atol=1e300",
           ("simulation.atol", f"<= {limits.ATOL_MAX:g}")),
      ]],
    # no traceback ever, whatever the size or nesting of the input
    Case("deep-arrays", toml=add("[drive.supply]\nps = " + "[" * 1000 + "]" * 1000),
         expect=("scenario", "nested deeper than 32 levels")),
    Case("deep-inline-tables", toml=add("[drive.supply]\nps = " + "{a = " * 1000 + "1"
                                        + "}" * 1000),
         expect=("scenario", "nested deeper than 32 levels")),
    Case("deep-dotted-keys", toml=add("[drive.supply]\n" + ".".join(["a"] * 1000) + " = 1"),
         expect=("scenario", "nested deeper than 32 levels")),
    Case("deep-set-path", args=["--set", ".".join(["supply"] + ["a"] * 1000) + "=1"],
         expect=("--set", "deeper than 32 levels")),
    Case("deep-set-value", args=["--set", "supply.ps=" + "[" * 1000 + "]" * 1000],
         expect=("--set", "nested deeper than 32 levels")),
    Case("huge-integer", toml=add("[drive.supply]\nps = " + "9" * 5000),
         expect=("scenario", "more than 4300 digits")),
    Case("huge-integer-set", args=["--set", "supply.ps=" + "9" * 5000],
         expect=("--set", "longer than 4096 characters")),
    Case("nul-in-table-name", toml=add('[drive."sup\\u0000ply"]\nps = "70 bar"'),
         expect=("drive.sup\\x00ply", "unknown drive key")),
    Case("nul-in-csv-path", toml=TABLE.replace('"cmd.csv"', '"cmd\\u0000.csv"'),
         expect=("command.csv", "NUL byte")),
    Case("csv-dev-zero", toml=TABLE.replace('"cmd.csv"', '"/dev/zero"'),
         expect=("command.csv", "not a regular file")),
    Case("scenario-too-large", toml=BASE + "#" * (1 << 20) + "\n",
         expect=("scenario", "more than the limit of 1,048,576 bytes")),
    Case("long-string", toml=add('[drive.supply]\nps = "1 ' + "b" * 16000 + '"'),
         expect=("scenario", "a string longer than 4096 characters")),
    Case("sum-of-many-terms", toml=BASE.replace(
        'type = "square"\namplitude = "5 V"\nfrequency = "0.5 Hz"\n',
        'type = "sum"\n' + '[[command.terms]]\ntype = "constant"\nlevel = "1 mV"\n' * 300),
         expect=("command.terms", "at most 256 terms")),
    Case("many-unknown-keys", toml=add("[drive.supply]\n" + "".join(
        f"k{i} = 1\n" for i in range(2000))), expect=("2000 problems", "... and 1975 more")),
    # a bare number for a dimensional key is refused, naming the unit
    Case("bare-number-set", args=["--set", "supply.ps=210"],
         expect=("drive.supply.ps = 210", "a bare number needs a unit", '"70 bar"',
                 '"210 Pa"', "(from --set)")),
    Case("bare-number-string", toml=add('[drive.supply]\nps = "7e6"'),
         expect=('drive.supply.ps = "7e6"', "a bare number needs a unit", '"7e6 Pa"')),
    Case("bare-number-array", toml=add('[drive.ports]\nlaps = ["1 um", 2e-6, "3 um", "4 um"]'),
         expect=("drive.ports.laps", "element [1] = 2e-06", "a bare number needs a unit")),
    Case("bare-number-t_end", args=["--set", "simulation.t_end=2"],
         expect=("simulation.t_end = 2", '"5 ms"', '"2 s"')),
    Case("check-bare-number", cmd="check", args=["--set", "supply.ps=210"],
         expect=("drive.supply.ps = 210", "a bare number needs a unit")),
    # messages say what is wrong, with the key path as written
    Case("nested-sum", toml=BASE.replace(
        'type = "square"\namplitude = "5 V"\nfrequency = "0.5 Hz"\n',
        'type = "sum"\n[[command.terms]]\ntype = "sum"\n[[command.terms.terms]]\n'
        'type = "constant"\nlevel = "1 V"\n'),
         expect=('command.terms[0].type = "sum": a sum cannot hold another sum',)),
    Case("no-value-segment", toml=add("[drive.load]\nforce = true"),
         expect=("drive.load.force = true: expected a force", )),
    Case("no-value-segment-reference",
         toml='[command]\ntype = "position_control"\nkp = "500 V/m"\nreference = [1]\n'
              '[simulation]\nt_end = "0.05 s"\n',
         expect=("command.reference = [1]: expected a length", )),
    Case("deep-unit-parentheses", args=["--set", "supply.ps=1 " + "(" * 330 + "bar" + ")" * 330],
         expect=("drive.supply.ps", "longer than 100 characters")),
]


def _setup(tmp_path: Path, case: Case) -> tuple[Path, list[str]]:
    if case.toml is not None:
        (tmp_path / case.scenario).write_text(case.toml, encoding="utf-8")
    for name, text in case.files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    out = _earlier_result(tmp_path)
    scen = str(tmp_path / case.scenario)
    if case.cmd == "check":
        return out, ["check", scen, *case.args]
    return out, ["run", scen, "-o", str(out), "--force", "-q", *case.args]


def _earlier_result(tmp_path: Path) -> Path:
    out = tmp_path / "OUT"
    out.mkdir()
    (out / "keep.txt").write_bytes(GOOD)
    (out / ".hydrodrive-output").write_bytes(MARKER)
    return out


def _run_main(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as info:
        main(args)
    captured = capsys.readouterr()
    code = info.value.code
    return (0 if code is None else int(code)), captured.out, captured.err


def _assert_untouched(out: Path) -> None:
    assert sorted(os.listdir(out)) == [".hydrodrive-output", "keep.txt"]
    assert (out / "keep.txt").read_bytes() == GOOD
    assert (out / ".hydrodrive-output").read_bytes() == MARKER
    leftovers = [p for p in os.listdir(out.parent) if p.startswith(".")]
    assert leftovers == [], leftovers


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_in_process(case: Case, tmp_path: Path, capsys) -> None:
    out, args = _setup(tmp_path, case)
    code, stdout, stderr = _run_main(args, capsys)
    assert code == 2, (stdout, stderr)
    assert "Traceback" not in stderr
    for fragment in case.expect:
        assert fragment in stderr, f"{fragment!r} not in:\n{stderr}"
    _assert_untouched(out)


def test_catalogue_ids_are_unique() -> None:
    # a repeated id would make pytest run one case under another's name
    assert len({c.id for c in CASES}) == len(CASES)


# ------------------------------------------------------------------ output folder cases
def test_existing_output_without_force(tmp_path: Path, capsys) -> None:
    (tmp_path / "s.toml").write_text(BASE)
    out = _earlier_result(tmp_path)
    code, _, err = _run_main(["run", str(tmp_path / "s.toml"), "-o", str(out), "-q"], capsys)
    assert code == 2
    assert "exists" in err and "--force" in err
    _assert_untouched(out)


def test_output_is_a_file_even_with_force(tmp_path: Path, capsys) -> None:
    (tmp_path / "s.toml").write_text(BASE)
    out = tmp_path / "OUT"
    out.write_bytes(GOOD)
    code, _, err = _run_main(
        ["run", str(tmp_path / "s.toml"), "-o", str(out), "--force", "-q"], capsys)
    assert code == 2
    assert "not a folder" in err
    assert out.read_bytes() == GOOD


def test_unwritable_output_folder(tmp_path: Path, capsys) -> None:
    # a regular file as the parent: refused even for root (chmod would not stop root)
    (tmp_path / "s.toml").write_text(BASE)
    blocker = tmp_path / "blocker"
    blocker.write_bytes(GOOD)
    code, _, err = _run_main(
        ["run", str(tmp_path / "s.toml"), "-o", str(blocker / "OUT"), "-q"], capsys)
    assert code == 2
    assert "error: output" in err and "Not a directory" in err
    assert "Traceback" not in err
    assert blocker.read_bytes() == GOOD


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="permission bits do not stop root")
def test_read_only_parent(tmp_path: Path, capsys) -> None:
    (tmp_path / "s.toml").write_text(BASE)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        code, _, err = _run_main(
            ["run", str(tmp_path / "s.toml"), "-o", str(ro / "OUT"), "-q"], capsys)
    finally:
        ro.chmod(0o700)
    assert code == 2 and "Permission denied" in err


def test_failed_simulation_leaves_no_new_folder(tmp_path: Path, capsys) -> None:
    (tmp_path / "s.toml").write_text(edit('output_dt = "1 ms"', "max_steps = 5"))
    out = tmp_path / "NEW"
    code, _, err = _run_main(["run", str(tmp_path / "s.toml"), "-o", str(out), "-q"], capsys)
    assert code == 2 and "max_steps" in err
    assert not out.exists()
    assert os.listdir(tmp_path) == ["s.toml"]


# -------------------------------------------------------------------------- subprocesses
SUBPROCESS = ["missing-file", "wrong-dimension", "max-steps-exceeded", "bad-format",
              "set-unknown-field"]


@pytest.mark.parametrize("case", [c for c in CASES if c.id in SUBPROCESS], ids=SUBPROCESS)
def test_bad_input_subprocess(case: Case, tmp_path: Path) -> None:
    out, args = _setup(tmp_path, case)
    proc = subprocess.run([sys.executable, "-m", "hydrodrive", *args], capture_output=True,
                          text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    for fragment in case.expect:
        assert fragment in proc.stderr, f"{fragment!r} not in:\n{proc.stderr}"
    _assert_untouched(out)
