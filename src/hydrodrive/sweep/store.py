"""The sweep's output folder: a Parquet dataset, one file per finished chunk, and a marker.

The folder rules are those of every hydrodrive output folder, applied by
:func:`hydrodrive._io.claim_output_dir` in its in-place mode (the dataset grows chunk by
chunk and survives its writer being killed, so it is never swapped in whole). ``OUT/``
holds only files hydrodrive wrote:

* ``.hydrodrive-output`` — the marker: it lists every file of the folder (each chunk is
  listed before it appears), says this is a sweep dataset and holds the hash of the sweep
  definition (base scenario text, overrides, the resolved cases, metrics, options,
  traces), the units and the sweep file. ``--resume`` runs only against the same hash.
* ``.hydrodrive-lock`` — held (``flock``) by the process writing the sweep; a second writer
  is refused (so is a ``hydrodrive run`` or a second sweep into the same folder, which also
  share the lock beside the folder). The operating system releases it when that process
  dies.
* ``cases-<first>-<last>.parquet`` — one per finished chunk, written atomically (a temporary
  ``.cases-...`` file renamed into place; a leftover of a killed write is removed when the
  folder is claimed again). ``pandas.read_parquet(OUT)`` and
  ``dask.dataframe.read_parquet(OUT)`` read the folder: files starting with ``_`` or ``.``
  are not part of the dataset.
* ``_plots/`` — figures of ``hydrodrive sweep plot``.

A folder holding anything else is refused (never deleted), ``--force`` included; ``--force``
deletes only the files the marker lists.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from hydrodrive._io import (
    DIR_LOCK,
    OUTPUT_MARKER,
    OutputClaim,
    check_output_dir,
    claim_output_dir,
    read_output_marker,
)
from hydrodrive.errors import ParameterError

__all__ = ["MARKER", "Store", "check_out", "read_dataset"]

MARKER = OUTPUT_MARKER
LOCK = DIR_LOCK
PLOTS = "_plots"
KIND = "sweep"
_CHUNK = re.compile(r"^cases-\d{7}-\d{7}\.parquet$")
#: temporary files of chunk writes (what ``hydrodrive._io.atomic_path`` names them)
TEMPORARY = (".cases-???????-???????.parquet.*",)


def read_marker(out: Path) -> dict[str, Any] | None:
    """The marker's content, or None when there is none (or it is not a sweep's)."""
    data = read_output_marker(out)
    return data if data.get("kind") == KIND and "hash" in data else None


def check_out(out: Path, digest: str, *, resume: bool, force: bool) -> str:
    """Decide what to do with `out`, touching nothing: ``"new"``, ``"resume"`` or
    ``"replace"``.

    The folder rules (a file in the way, anything hydrodrive did not write, the current
    folder, not writable) are :func:`hydrodrive._io.check_output_dir`'s.

    Raises
    ------
    ParameterError
        (field ``output``) `out` is a file; holds files hydrodrive did not write; holds a
        sweep and neither resume nor force is given; resume against a changed sweep.
    """
    if resume and force:
        raise ParameterError("--resume", "--force", "give one of --resume and --force")
    check_output_dir(out, force=True, kind=KIND)  # the sweep decides below what --force does
    if not out.exists():
        if resume:
            raise ParameterError("output", str(out), "does not exist: nothing to resume "
                                 "(run without --resume)")
        return "new"
    marker = read_marker(out)
    if marker is None:
        if resume:
            raise ParameterError("output", str(out), "holds no sweep to resume")
        if not os.listdir(out):
            return "new"
        if not force:
            raise ParameterError("output", str(out), "holds another hydrodrive output; use "
                                 "--force to replace it, or choose another -o")
        return "replace"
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


def claim(out: Path, mode: str, marker: dict[str, Any] | None = None) -> OutputClaim:
    """Take the sweep folder `out` in place (mode from :func:`check_out`, or ``"keep"`` to
    add a figure): locked until released, a fresh marker unless it is resumed or kept."""
    return claim_output_dir(out, force=mode == "replace", kind=KIND, in_place=True,
                            keep=mode in ("resume", "keep"),
                            meta=None if mode in ("resume", "keep") else marker,
                            temporary=TEMPORARY)


class Store:
    """An open, locked sweep folder: writes chunk files, lists the finished cases.

    Use :meth:`open` (after :func:`check_out`), then :meth:`write` per finished chunk and
    :meth:`close` (or the ``with`` statement).
    """

    def __init__(self, out: Path, schema: Any, marker: dict[str, Any]) -> None:
        self.out = Path(out)
        self.schema = schema
        self.marker = marker
        self._claim: OutputClaim | None = None

    @classmethod
    def open(cls, out: Path, mode: str, schema: Any, marker: dict[str, Any]) -> Store:
        """Create or reopen `out` (mode from :func:`check_out`) and take its lock."""
        store = cls(out, schema, marker)
        store._claim = claim(store.out, mode, marker)
        if mode == "resume" and (read_marker(store.out) or {}).get("hash") != marker["hash"]:
            store.close()  # replaced by another sweep between check_out and the lock
            raise ParameterError("--resume", str(store.out), "another sweep was written "
                                 "there meanwhile; use --force or another -o")
        return store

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
        """Write one finished chunk atomically (listed by the marker); returns its path."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        if self._claim is None:
            raise RuntimeError("the store is closed")
        ids = [r["case_id"] for r in rows]
        table = pa.Table.from_pylist(rows, schema=self.schema)
        return self._claim.write(f"cases-{min(ids):07d}-{max(ids):07d}.parquet",
                                 lambda tmp: pq.write_table(table, tmp))

    def close(self) -> None:
        if self._claim is not None:
            self._claim.release()
            self._claim = None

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
    """The sweep's fields of the marker (``hydrodrive._io`` adds the folder's: the kind,
    the files, the version, the times)."""
    return {"format": 2, "hash": digest, "n_cases": n_cases, "units": units,
            "sweep_file": source}
