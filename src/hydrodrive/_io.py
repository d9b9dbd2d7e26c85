"""Atomic file output: every writer in hydrodrive goes through this module.

A file is written to a temporary file in the destination folder and moved over the
destination with :func:`os.replace` only when the write has finished. A reader never sees a
half-written file, and a failing (or interrupted, ``KeyboardInterrupt`` included) writer leaves
an existing file untouched and no temporary file behind.

The temporary file keeps the destination's suffix (``.nc``, ``.parquet``, ``.png`` ...) so that
libraries that infer the format from the file name still work when given the temporary path.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

__all__ = [
    "atomic_path", "atomic_write", "atomic_write_bytes", "atomic_write_text", "jsonable",
    "make_temp_dir", "replace_dir",
]


def _umask() -> int:
    """Return the process umask without changing it (read and restore)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fsync_file(path: Path) -> None:
    """Flush a finished file to disk (best effort: some file systems refuse)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    """Make the rename durable (best effort; not available on every platform)."""
    if os.name != "posix":
        return
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to `path`; move it over `path` on success.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file. Its folder must exist.

    Yields
    ------
    pathlib.Path
        A fresh (empty, already created) temporary file in the same folder with the same
        suffix as `path`. Write the complete file there, by any means.

    Notes
    -----
    On normal exit of the ``with`` block the temporary file is renamed over `path`
    (``os.replace``, atomic on POSIX and Windows within one file system); its permissions are
    those of a newly created file (``0o666`` minus the umask), or the old file's when `path`
    already existed. On any exception, ``KeyboardInterrupt`` and ``SystemExit`` included, the
    temporary file is removed, `path` is left as it was, and the exception propagates.

    Examples
    --------
    >>> with atomic_path("out.nc") as tmp:            # doctest: +SKIP
    ...     dataset.to_netcdf(tmp, engine="h5netcdf")
    """
    dest = Path(path)
    folder = dest.parent if str(dest.parent) else Path(".")
    fd, name = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=dest.suffix or ".tmp",
                                dir=folder)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        try:
            mode = os.stat(dest).st_mode & 0o7777
        except FileNotFoundError:
            mode = 0o666 & ~_umask()
        os.chmod(tmp, mode)
        _fsync_file(tmp)
        os.replace(tmp, dest)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    _fsync_dir(folder)


def atomic_write(path: str | os.PathLike[str], write_fn: Callable[[Path], object]) -> Path:
    """Call ``write_fn(tmp_path)`` and move the result over `path` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file.
    write_fn : callable
        Writes the complete file to the temporary path it is given (same folder and suffix
        as `path`). Its return value is ignored.

    Returns
    -------
    pathlib.Path
        The destination path.
    """
    with atomic_path(path) as tmp:
        write_fn(tmp)
    return Path(path)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write `data` to `path` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file.
    data : bytes
        The complete file content.

    Returns
    -------
    pathlib.Path
        The destination path.
    """
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(bytes(data))
    return Path(path)


def atomic_write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> Path:
    """Write `text` to `path` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file.
    text : str
        The complete file content.
    encoding : str, optional
        Text encoding, UTF-8 by default. Newlines are written as given (no translation).

    Returns
    -------
    pathlib.Path
        The destination path.
    """
    return atomic_write_bytes(path, text.encode(encoding))


def make_temp_dir(dest: Path) -> Path:
    """A new empty folder beside ``dest`` (same parent, so a rename can swap it in), with
    the permissions of a normally created folder (not mkdtemp's private 0o700)."""
    dest = Path(dest)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.tmp-", dir=dest.parent))
    os.chmod(tmp, 0o777 & ~_umask())
    return tmp


def replace_dir(tmp: Path, dest: Path) -> None:
    """Move the finished folder ``tmp`` to ``dest`` by renames only.

    An existing ``dest`` is first renamed aside, then ``tmp`` takes its name, and only then is
    the old folder removed; if the second rename fails the old folder is put back. At every
    moment ``dest`` is either the complete old folder or the complete new one.
    """
    import shutil
    import uuid

    tmp, dest = Path(tmp), Path(dest)
    if not (dest.exists() or dest.is_symlink()):
        os.rename(tmp, dest)
        return
    old = dest.parent / f".{dest.name}.old-{uuid.uuid4().hex[:8]}"
    os.rename(dest, old)
    try:
        os.rename(tmp, dest)
    except BaseException:
        os.rename(old, dest)
        raise
    shutil.rmtree(old, ignore_errors=True)


def jsonable(obj):
    """``obj`` made strict-JSON-safe: numpy scalars as Python numbers, tuples as lists,
    NaN/inf as None, anything else that is not a number as its ``str``."""
    import math

    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if type(obj).__module__ == "numpy" and "int" in type(obj).__name__:
        return int(obj)
    try:
        x = float(obj)
    except (TypeError, ValueError):
        return str(obj)
    return x if math.isfinite(x) else None
