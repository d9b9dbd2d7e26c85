"""Side by side: hydrodrive against scipy solve_ivp (LSODA, DOP853) and SUNDIALS CVODE (BDF,
Adams) on the same compiled RHS; one JSON record and a Markdown table.

    python benchmarks/side_by_side.py                  # 3 cases x 2 models, best of 5 (~1 min)
    python benchmarks/side_by_side.py --repeats 9 --case underlap-sine
    python benchmarks/side_by_side.py --output /tmp/sbs.json

The logic is :mod:`hydrodrive.bench.compare` (what is run and how it is timed is in its
docstring); CVODE needs scikit-sundae (``pip install 'hydrodrive[bench]'``), without it those
columns are skipped with a note. The record goes to
``benchmarks/results/<YYYY-MM-DD>-<host>-side-by-side.json``, written atomically; the table
goes to stdout, progress to stderr.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import platform
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _git() -> dict:
    def git(*a):
        try:
            return subprocess.run(["git", *a], capture_output=True, text=True, cwd=HERE,
                                  timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    return {"commit": git("rev-parse", "HEAD") or None,
            "dirty_files": len([x for x in git("status", "--porcelain").splitlines() if x])}


def default_output() -> Path:
    """``benchmarks/results/<date>-<host>-side-by-side.json``."""
    host = "".join(c if c.isalnum() or c in "-_." else "_" for c in platform.node()) or "host"
    return HERE / "results" / f"{_dt.date.today().isoformat()}-{host}-side-by-side.json"


def main(argv: list[str] | None = None) -> int:
    from hydrodrive._io import atomic_write_text
    from hydrodrive.bench import compare
    from hydrodrive.timing import machine

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="timed rounds (5)")
    ap.add_argument("--case", action="append", default=None,
                    help="square, sawtooth or underlap-sine (repeatable; default all)")
    ap.add_argument("--model", action="append", default=None, choices=compare.MODELS,
                    help="generalised or fundamental (repeatable; default both)")
    ap.add_argument("--output", type=Path, default=None, help="JSON file to write")
    a = ap.parse_args(argv)
    started = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    m = machine()
    record = compare.run(cases=a.case, models=a.model or compare.MODELS, repeats=a.repeats,
                         progress=lambda what: print(what, file=sys.stderr, flush=True))
    record = {"date": started, "host": platform.node(), "machine": m, "git": _git(),
              "command": " ".join(["python", "benchmarks/side_by_side.py", *(argv or [])]),
              **record}
    out = a.output or default_output()
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(record, indent=1) + "\n")
    load = record["load_before"], record["load_after"]
    print(f"Side by side, best of {a.repeats} alternating rounds, {record['grid_dt'] * 1e3:g}-ms "
          f"grid; load average {load[0]} before, {load[1]} after; {m['cpu_model']}, "
          f"{m['cpu_count']} CPUs\n")
    print(compare.summary_markdown(record["rows"]))
    print()
    print(compare.markdown(record["rows"]))
    print()
    print(compare.references_markdown(record["references"]))
    for note in record["notes"]:
        print(f"\nnote: {note}")
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
