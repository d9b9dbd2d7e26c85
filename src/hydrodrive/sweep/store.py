"""The sweep's output folder: a Parquet dataset, one file per finished chunk, and a marker.

``OUT/`` holds only files hydrodrive wrote:

* ``_hydrodrive_sweep.json`` — the marker: this folder is a sweep dataset, with the hash of
  the sweep definition (base scenario text, overrides, the resolved cases, metrics, options,
  traces). ``--resume`` runs only against the same hash.
* ``_hydrodrive_sweep.lock`` — held (``flock``) by the process writing the sweep; a second
  writer is refused. The operating system releases it when that process dies.
* ``cases-<first>-<last>.parquet`` — one per finished chunk, written atomically (a temporary
  ``.cases-...`` file renamed into place). ``pandas.read_parquet(OUT)`` and
  ``dask.dataframe.read_parquet(OUT)`` read the folder: files starting with ``_`` or ``.``
  are not part of the dataset.
* ``_plots/`` — figures of ``hydrodrive sweep plot``.

A folder holding anything else is refused (never deleted), ``--force`` included.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import time
from pathlib import Path
from typing import Any

from hydrodrive.errors import ParameterError

__all__ = ["MARKER", "Store", "check_out", "read_dataset"]

MARKER = "_hydrodrive_sweep.json"
LOCK = "_hydrodrive_sweep.lock"
PLOTS = "_plots"
_CHUNK = re.compile(r"^cases-\d{7}-\d{7}\.parquet$")
_TEMP = re.compile(r"^\.cases-\d{7}-\d{7}\.parquet\..*$|^\._hydrodrive_sweep\.json\..*$")
KIND = "hydrodrive-sweep"


def _ours(name: str) -> bool:
    return bool(name in (MARKER, LOCK, PLOTS) or _CHUNK.match(name) or _TEMP.match(name))


def read_marker(out: Path) -> dict[str, Any] | None:
    """The marker's content, or None when there is none (or it is not a sweep's)."""
    try:
        data = json.loads((out / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("kind") == KIND else None


def check_out(out: Path, digest: str, *, resume: bool, force: bool) -> str:
    """Decide what to do with `out`, touching nothing: ``"new"``, ``"resume"`` or
    ``"replace"``.

    Raises
    ------
    ParameterError
        (field ``output``) `out` is a file; holds files hydrodrive did not write; holds a
        sweep and neither resume nor force is given; resume against a changed sweep.
    """
    if resume and force:
        raise ParameterError("--resume", "--force", "give one of --resume and --force")
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise ParameterError("output", str(out), "exists and is not a folder; choose "
                             "another -o (it is never replaced, not even with --force)")
    if not out.exists():
        if resume:
            raise ParameterError("output", str(out), "does not exist: nothing to resume "
                                 "(run without --resume)")
        return "new"
    names = sorted(os.listdir(out))
    foreign = [n for n in names if not _ours(n)]
    marker = read_marker(out)
    if foreign or (names and marker is None and any(_CHUNK.match(n) for n in names)):
        shown = ", ".join(foreign[:5]) + (" ..." if len(foreign) > 5 else "")
        raise ParameterError("output", str(out), "holds files that are not a hydrodrive "
                             f"sweep's ({shown or 'no marker ' + MARKER}); choose another "
                             "-o (nothing there is deleted, not even with --force)")
    if marker is None:
        if resume:
            raise ParameterError("output", str(out), "holds no sweep to resume")
        return "new"
    if resume:
        if marker.get("hash") != digest:
            raise ParameterError(
                "--resume", str(out), "the sweep definition changed since this dataset was "
                f"started (hash {str(marker.get('hash'))[:12]} there, {digest[:12]} now: the "
                "base scenario, the space, the metrics or the traces differ); restore the "
                "sweep file, or start again with --force or another -o")
        return "resume"
    if not force:
        raise ParameterError("output", str(out), "already holds a sweep; use --resume to "
                             "finish it, --force to replace it, or choose another -o")
    return "replace"


class Store:
    """An open, locked sweep folder: writes chunk files, lists the finished cases.

    Use :meth:`open` (after :func:`check_out`), then :meth:`write` per finished chunk and
    :meth:`close` (or the ``with`` statement).
    """

    def __init__(self, out: Path, schema: Any, marker: dict[str, Any]) -> None:
        self.out = Path(out)
        self.schema = schema
        self.marker = marker
        self._lock_fd: int | None = None

    @classmethod
    def open(cls, out: Path, mode: str, schema: Any, marker: dict[str, Any]) -> Store:
        """Create or reopen `out` (mode from :func:`check_out`) and take its lock."""
        out = Path(out)
        created = not out.exists()
        out.mkdir(parents=True, exist_ok=True)
        store = cls(out, schema, marker)
        try:
            store._lock()
            if mode == "new" and read_marker(out) is not None:
                raise ParameterError("output", str(out), "another sweep was written there "
                                     "meanwhile; use --resume, --force or another -o")
            if mode == "replace":
                store._clear()
            if mode in ("new", "replace"):
                from hydrodrive._io import atomic_write_text

                atomic_write_text(out / MARKER, json.dumps(marker, indent=2) + "\n")
            store._remove_temps()
        except BaseException:
            store.close()
            if created:
                with contextlib.suppress(OSError):
                    os.remove(out / LOCK)
                    out.rmdir()
            raise
        return store

    def _lock(self) -> None:
        import fcntl

        fd = os.open(self.out / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.read(fd, 64).decode(errors="replace").strip() or "?"
            finally:
                os.close(fd)
            raise ParameterError("output", str(self.out), "is being written by another "
                                 f"sweep (process {holder}); wait for it, or choose another "
                                 "-o") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._lock_fd = fd

    def _clear(self) -> None:
        """Remove this folder's previous sweep (only files matching hydrodrive's names)."""
        import shutil

        for name in os.listdir(self.out):
            if name == LOCK or not _ours(name):
                continue
            p = self.out / name
            if name == PLOTS:
                shutil.rmtree(p, ignore_errors=True)
            else:
                p.unlink()

    def _remove_temps(self) -> None:
        for name in os.listdir(self.out):
            if _TEMP.match(name):
                with contextlib.suppress(FileNotFoundError):
                    (self.out / name).unlink()

    def done(self) -> set[int]:
        """Case ids already in the dataset (from the chunk files)."""
        import pyarrow.parquet as pq

        ids: set[int] = set()
        for name in sorted(os.listdir(self.out)):
            if _CHUNK.match(name):
                col = pq.read_table(self.out / name, columns=["case_id"]).column(0)
                ids.update(int(i) for i in col.to_pylist())
        return ids

    def write(self, rows: list[dict[str, Any]]) -> Path:
        """Write one finished chunk atomically; returns its path."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        from hydrodrive._io import atomic_path

        ids = [r["case_id"] for r in rows]
        path = self.out / f"cases-{min(ids):07d}-{max(ids):07d}.parquet"
        table = pa.Table.from_pylist(rows, schema=self.schema)
        with atomic_path(path) as tmp:
            pq.write_table(table, tmp)
        return path

    def close(self) -> None:
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_dataset(out: str | os.PathLike[str]) -> Any:
    """The sweep dataset in `out` as a pandas DataFrame, sorted by case id.

    Raises
    ------
    ParameterError
        `out` is not a sweep folder.
    """
    import pandas as pd

    out = Path(out)
    if read_marker(out) is None:
        raise ParameterError("sweep", str(out), f"is not a sweep folder (no {MARKER})")
    if not any(_CHUNK.match(n) for n in os.listdir(out)):
        raise ParameterError("sweep", str(out), "holds no finished case yet")
    df = pd.read_parquet(out)
    return df.sort_values("case_id", kind="stable").reset_index(drop=True)


def marker_for(digest: str, n_cases: int, units: dict[str, str], source: str | None
               ) -> dict[str, Any]:
    from hydrodrive import __version__

    return {"kind": KIND, "format": 1, "hash": digest, "n_cases": n_cases, "units": units,
            "sweep_file": source, "hydrodrive_version": __version__,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
