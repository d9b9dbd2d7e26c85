"""The sweep's output folder: marker, lock, refusals; nothing foreign is ever deleted."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pyarrow as pa
import pytest

from hydrodrive.errors import ParameterError
from hydrodrive.sweep.store import LOCK, MARKER, Store, check_out, marker_for, read_dataset

SCHEMA = pa.schema([pa.field("case_id", pa.int64()), pa.field("status", pa.string()),
                    pa.field("validity", pa.string())])


def _open(out, digest="abc", mode="new"):
    return Store.open(out, mode, SCHEMA, marker_for(digest, 4, {}, None))


def test_new_write_read_resume(tmp_path):
    out = tmp_path / "out"
    assert check_out(out, "abc", resume=False, force=False) == "new"
    with _open(out) as st:
        st.write([{"case_id": 2, "status": "ok", "validity": ""},
                  {"case_id": 3, "status": "ok", "validity": ""}])
        st.write([{"case_id": 0, "status": "nan", "validity": ""}])
        assert st.done() == {0, 2, 3}
    assert json.loads((out / MARKER).read_text())["hash"] == "abc"
    df = read_dataset(out)
    assert df["case_id"].tolist() == [0, 2, 3]
    assert check_out(out, "abc", resume=True, force=False) == "resume"
    with pytest.raises(ParameterError, match="sweep definition changed"):
        check_out(out, "xyz", resume=True, force=False)
    with pytest.raises(ParameterError, match="already holds a sweep"):
        check_out(out, "abc", resume=False, force=False)


def test_force_removes_only_hydrodrive_files(tmp_path):
    out = tmp_path / "out"
    with _open(out) as st:
        st.write([{"case_id": 0, "status": "ok", "validity": ""}])
    (out / ".cases-0000001-0000001.parquet.x1y2.parquet").write_bytes(b"half")  # a killed write
    assert check_out(out, "new", resume=False, force=True) == "replace"
    with _open(out, "new", "replace") as st:
        assert st.done() == set()
    assert sorted(os.listdir(out)) == sorted([LOCK, MARKER])


@pytest.mark.parametrize("force, resume", [(False, False), (True, False), (False, True)])
def test_foreign_folder_refused_and_untouched(tmp_path, force, resume):
    out = tmp_path / "data"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(ParameterError, match="not a hydrodrive sweep's"):
        check_out(out, "abc", resume=resume, force=force)
    assert os.listdir(out) == ["notes.txt"]
    # a sweep folder with a foreign file in it is refused too
    out2 = tmp_path / "sweep"
    with _open(out2):
        pass
    (out2 / "other.parquet").write_bytes(b"x")
    with pytest.raises(ParameterError, match="other.parquet"):
        check_out(out2, "abc", resume=resume, force=force)
    assert (out2 / "other.parquet").exists() and (out2 / MARKER).exists()


def test_file_and_missing_resume(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(ParameterError, match="not a folder"):
        check_out(f, "abc", resume=False, force=True)
    with pytest.raises(ParameterError, match="nothing to resume"):
        check_out(tmp_path / "none", "abc", resume=True, force=False)


def test_second_writer_refused(tmp_path):
    out = tmp_path / "out"
    root = str(Path(__file__).resolve().parents[1])
    code = (f"import sys, time; from pathlib import Path; sys.path.insert(0, {root!r})\n"
            "import tests.test_sweep_store as t\n"
            f"st = t._open(Path({str(out)!r})); print('locked', flush=True); time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                            cwd=root)
    try:
        assert proc.stdout.readline().strip() == "locked"
        mode = check_out(out, "abc", resume=True, force=False)
        with pytest.raises(ParameterError, match="being written by another sweep"):
            Store.open(out, mode, SCHEMA, marker_for("abc", 4, {}, None))
    finally:
        proc.kill()
        proc.wait()
    # the lock dies with its process
    with Store.open(out, "resume", SCHEMA, marker_for("abc", 4, {}, None)):
        pass
