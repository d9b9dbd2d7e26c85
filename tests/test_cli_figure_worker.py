"""``hydrodrive run`` draws its figure in a forked second process when that is safe
(hydrodrive.cli._figure_worker): the files are the same as when the command draws them
itself, and a worker that fails or is not there changes nothing but the time."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from hydrodrive.cli._figure_worker import MAX_SAMPLES, FigureWorker
from hydrodrive.cli.run import _write_all
from hydrodrive.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SQUARE = ROOT / "examples" / "square.toml"


@pytest.fixture(scope="module")
def square():
    sc = load_scenario(SQUARE)
    return sc, sc.run()


def test_worker_draws_the_same_files_as_the_command_itself(tmp_path):
    # in a fresh interpreter (one thread, so the worker is used), against the in-process path
    code = textwrap.dedent(f"""
        from pathlib import Path
        from hydrodrive.cli._figure_worker import FigureWorker
        from hydrodrive.cli.run import _write_all
        from hydrodrive.scenario import load_scenario
        worker = FigureWorker.start()
        assert worker is not None
        sc = load_scenario({str(SQUARE)!r})
        r = sc.run()
        for name, w in (("worker", worker), ("inline", None)):
            d = Path({str(tmp_path)!r}) / name
            d.mkdir()
            print(name, _write_all(d, r, sc, "csv", d, None, ("png", "pdf"), w))
        worker.close()
        assert not worker._proc.is_alive()
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    for f in ("figure.png", "timeseries.csv"):
        assert (tmp_path / "worker" / f).read_bytes() == (tmp_path / "inline" / f).read_bytes()
    assert (tmp_path / "worker" / "figure.pdf").stat().st_size > 1000


class _FailingWorker:
    """Takes the job, then reports a failure (as a child that crashed would)."""

    def submit(self, result, paths):
        self.paths = paths
        return True

    def wait(self):
        return "RuntimeError: the child failed"


def test_a_failing_worker_falls_back_to_drawing_in_process(tmp_path, square):
    sc, r = square
    files = _write_all(tmp_path, r, sc, "csv", tmp_path, None, ("png", "svg"), _FailingWorker())
    assert files == ["timeseries.csv", "figure.png", "figure.svg", "summary.json"]
    assert (tmp_path / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (tmp_path / "figure.svg").read_bytes()[:2000]


def test_worker_reports_a_drawing_error_and_stops(tmp_path, square):
    _, r = square
    worker = FigureWorker()  # direct, whatever the threads of this process
    try:
        assert worker.submit(r, [tmp_path / "missing-folder" / "figure.png"])
        reason = worker.wait()
    finally:
        worker.close()
    assert reason is not None and "missing-folder" in reason
    assert not worker._proc.is_alive()


def test_worker_is_not_used_for_a_long_result_or_with_other_threads(square, monkeypatch):
    _, r = square

    class Long:
        def __len__(self):
            return MAX_SAMPLES + 1

    worker = FigureWorker()
    try:
        assert not worker.submit(Long(), [Path("unused.png")])
        assert worker.wait() is not None  # nothing handed, nothing awaited
    finally:
        worker.close()
    monkeypatch.setattr("threading.active_count", lambda: 2)
    assert FigureWorker.start() is None
