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
import hashlib
import json
import os
import shutil
import socket
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

__all__ = [
    "OUTPUT_MARKER", "OutputClaim", "atomic_path", "atomic_write", "atomic_write_bytes",
    "atomic_write_text", "check_output_dir", "claim_output_dir", "clean_stale",
    "foreign_entries", "jsonable",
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
    suffix = dest.suffix if 0 < len(dest.suffix) <= 16 else ".tmp"
    # a short prefix: any name the file system allows must work as a destination
    fd, name = tempfile.mkstemp(prefix=f".{dest.name[:40]}.", suffix=suffix, dir=folder)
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


# ------------------------------------------------------------------------ output folders
#: Marker file in every output folder hydrodrive writes: JSON naming the files it wrote.
#: ``--force`` replaces a folder only when every entry in it is listed there.
OUTPUT_MARKER = ".hydrodrive-output"
_TMP_PREFIX = ".hydrodrive-tmp-"    # a run's temporary folder, beside the destination
_TMP_MARKER = ".hydrodrive-tmp"     # inside it: owner pid; locked while the owner lives
_LOCK_PREFIX = ".hydrodrive-lock-"  # beside the destination: one lock per destination name
#: index files of outputs written before the marker existed: name -> required "report" value
_LEGACY_INDEX = {"summary.json": None, "report.json": "hydrodrive reproduce"}

try:
    import fcntl as _fcntl
except ImportError:  # pragma: no cover - not POSIX: exclusive create, no liveness test
    _fcntl = None


def _try_lock(fd: int) -> bool:
    """Take an exclusive advisory lock on `fd` without waiting; False when it is held.

    The kernel drops the lock when its owner dies (SIGKILL included), which is how stale
    temporary folders and locks are told from live ones.
    """
    if _fcntl is None:  # pragma: no cover
        return True
    try:
        _fcntl.flock(fd, _fcntl.LOCK_EX | _fcntl.LOCK_NB)
    except OSError:
        return False
    return True


def _owner_info(kind: str, dest: Path) -> bytes:
    return (json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "kind": kind,
                        "destination": str(dest), "started": time.strftime(
                            "%Y-%m-%dT%H:%M:%S%z")}) + "\n").encode()


def _read_json(path: Path) -> dict:
    try:
        with open(path, "rb") as fh:
            data = json.loads(fh.read(1 << 20) or b"{}")
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _pid_alive(info: dict) -> bool:
    """True unless `info` names a process of this host that no longer exists."""
    pid = info.get("pid")
    if not isinstance(pid, int) or info.get("host") != socket.gethostname():
        return True
    if os.name != "posix":  # pragma: no cover - os.kill would kill there
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def _marker_stale(marker: Path) -> bool:
    """True when the temporary folder holding `marker` belongs to a dead hydrodrive run."""
    try:
        fd = os.open(marker, os.O_RDWR | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return False  # no marker: not hydrodrive's, or being created right now
    try:
        if _fcntl is not None:
            return _try_lock(fd)  # the owner holds it for as long as it lives
        return not _pid_alive(_read_json(marker))  # pragma: no cover
    finally:
        os.close(fd)


def clean_stale(parent: str | os.PathLike[str]) -> list[Path]:
    """Remove what killed hydrodrive runs left in `parent`; return what was removed.

    Only hydrodrive's own leftovers are touched: hidden temporary folders named
    ``.hydrodrive-tmp-*`` that hold a ``.hydrodrive-tmp`` marker whose owner process is dead
    (its advisory lock is free), and unlocked ``.hydrodrive-lock-*`` files. A folder of a
    run still in progress, anything without the marker and anything else are left alone.
    """
    parent = Path(parent)
    removed: list[Path] = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    for entry in entries:
        path = Path(entry.path)
        if entry.name.startswith(_TMP_PREFIX) and entry.is_dir(follow_symlinks=False):
            if _marker_stale(path / _TMP_MARKER):
                shutil.rmtree(path, ignore_errors=True)
                removed.append(path)
        elif (entry.name.startswith(_LOCK_PREFIX) and _fcntl is not None
              and entry.is_file(follow_symlinks=False)):
            try:
                fd = os.open(path, os.O_RDWR | getattr(os, "O_NOFOLLOW", 0))
            except OSError:
                continue
            try:
                if _try_lock(fd):
                    with contextlib.suppress(OSError):
                        os.unlink(path)
                    removed.append(path)
            finally:
                os.close(fd)
    return removed


def _own_names(out: Path) -> set[str] | None:
    """Names hydrodrive wrote into `out` (from its marker or a legacy index), or None."""
    marker = _read_json(out / OUTPUT_MARKER) if (out / OUTPUT_MARKER).is_file() else None
    if marker is not None:
        files = marker.get("files")
        if isinstance(files, list) and all(isinstance(f, str) for f in files):
            return {*files, OUTPUT_MARKER, _TMP_MARKER}
        return None
    for index, report in _LEGACY_INDEX.items():
        data = _read_json(out / index) if (out / index).is_file() else {}
        files = data.get("files")
        if report is not None and data.get("report") != report:
            continue
        if report is None and not (isinstance(files, list) and index in files):
            continue
        names = {f for f in files if isinstance(f, str)} if isinstance(files, list) else set()
        return names | {index}
    return None


def foreign_entries(out: str | os.PathLike[str]) -> list[str]:
    """Entries under folder `out` that hydrodrive did not write (relative paths; folders end
    in ``/``), in sorted order.

    An entry is hydrodrive's own when the folder's ``.hydrodrive-output`` marker (or, for
    outputs of earlier versions, the ``files`` list of their ``summary.json`` or
    ``report.json``) names it: a file or symbolic link by its relative path
    (``"runs/0001.parquet"``), a sub-folder by its path with a trailing ``/`` or by holding
    only own entries. A symbolic link is never followed.
    """
    out = Path(out)
    own = _own_names(out) or set()
    foreign: list[str] = []

    def walk(folder: Path, prefix: str) -> bool:  # True when everything under it is own
        clean = True
        for entry in sorted(os.scandir(folder), key=lambda e: e.name):
            rel = prefix + entry.name
            if entry.is_dir(follow_symlinks=False):
                inside = walk(Path(entry.path), rel + "/") if rel + "/" in own or any(
                    n.startswith(rel + "/") for n in own) else None
                if inside is None:
                    foreign.append(rel + "/")
                clean = clean and bool(inside)
            elif rel not in own:
                foreign.append(rel)
                clean = False
        return clean

    walk(out, "")
    return foreign


def _delete_own(folder: Path, own: set[str]) -> None:
    """Delete from `folder` the files and (then empty) sub-folders `own` lists."""
    for rel in sorted(own, key=lambda n: -n.count("/")):
        path = folder / rel.rstrip("/")
        if rel.endswith("/") or (path.is_dir() and not path.is_symlink()):
            continue
        with contextlib.suppress(OSError):
            os.unlink(path)
    dirs = {str(parent) for r in own for parent in Path(r.rstrip("/")).parents}
    dirs |= {r.rstrip("/") for r in own if r.endswith("/")}
    dirs.discard(".")
    for rel in sorted(dirs, key=lambda n: -n.count("/")):
        with contextlib.suppress(OSError):
            os.rmdir(folder / rel)  # only when empty: anything else stays


def _names(items: list[str], limit: int = 6) -> str:
    shown = ", ".join(_clip(n, 60) for n in items[:limit])
    return shown + (f" and {len(items) - limit} more" if len(items) > limit else "")


def _clip(text: str, limit: int = 200) -> str:
    return text if len(text) <= limit else text[: limit - 20] + "..." + text[-17:]


def _refuse(out: Path, why: str) -> Exception:
    from hydrodrive.errors import ParameterError

    return ParameterError("output", _clip(str(out)), why)


def check_output_dir(path: str | os.PathLike[str], force: bool, kind: str = "run") -> Path:
    """Check that `path` may be written as an output folder; return it as an absolute path.

    Parameters
    ----------
    path : str or os.PathLike
        The output folder.
    force : bool
        Allow replacing an existing folder of hydrodrive's own outputs.
    kind : str, optional
        What is written, for messages: ``"run"``, ``"report"``, ``"sweep"``.

    Returns
    -------
    pathlib.Path
        The absolute destination.

    Raises
    ------
    hydrodrive.errors.ParameterError
        When it exists and is not a folder (never replaced); when it is not empty and
        `force` is false; when it holds anything hydrodrive did not write (never replaced,
        the message names what is there); when it is the current folder or contains it;
        when it cannot be created (a file in the way, not writable, a NUL byte in the name).
    """
    text = os.fspath(path)
    if "\0" in str(text):
        raise _refuse(Path(str(text).replace("\0", "\\0")), "a path cannot hold a NUL byte")
    if not str(text).strip():
        raise _refuse(Path(text), "is empty; give a folder name")
    out = Path(os.path.abspath(text))
    try:
        real, cwd = out.resolve(), Path.cwd().resolve()
    except (OSError, RuntimeError) as exc:
        raise _refuse(out, f"cannot be resolved ({exc})") from None
    if real == cwd or real in cwd.parents:
        raise _refuse(out, "is the current folder or contains it; choose another -o")
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise _refuse(out, "exists and is not a folder; choose another -o (it is never "
                      "replaced, not even with --force)")
    if out.exists():
        try:
            present = sorted(os.listdir(out))
        except OSError as exc:
            raise _refuse(out, f"cannot be read ({exc.strerror or exc})") from None
        if present:
            foreign = foreign_entries(out)
            if foreign:
                raise _refuse(out, "exists and holds files hydrodrive did not write "
                              f"({_names(foreign)})"
                              f"; it is not a hydrodrive {kind} folder and is never replaced, "
                              "not even with --force: choose another -o, or move them out")
            if not force:
                raise _refuse(out, f"exists (a previous hydrodrive {kind} output); use --force "
                              "to replace it, or choose another -o")
    for ancestor in out.parents:
        if ancestor.exists() or ancestor.is_symlink():
            if not ancestor.is_dir():
                raise _refuse(out, f"cannot be created: {_clip(str(ancestor))} is a file, not "
                              "a folder (Not a directory)")
            if not os.access(ancestor, os.W_OK | os.X_OK):
                raise _refuse(out, f"cannot be created: {_clip(str(ancestor))} is not "
                              "writable (Permission denied)")
            break
    return out


class OutputClaim:
    """An output folder taken by one process; returned by :func:`claim_output_dir`.

    Write the files into :attr:`tmp`, then call :meth:`commit` with their names; leaving
    the ``with`` block without a commit (an error, Ctrl-C) removes :attr:`tmp` and leaves
    the destination as it was. Attributes: ``dest`` (absolute destination), ``tmp`` (the
    temporary folder beside it), ``kind``, ``force``.
    """

    def __init__(self, dest: Path, force: bool, kind: str) -> None:
        self.dest, self.force, self.kind = dest, force, kind
        self.tmp: Path = dest
        self.committed = False
        self._lock_fd: int | None = None
        self._lock_path = dest.parent / (
            _LOCK_PREFIX + hashlib.sha256(dest.name.encode("utf-8", "surrogateescape"))
            .hexdigest()[:16])
        self._tmp_fd: int | None = None

    # -- taking the destination
    def _acquire(self) -> None:
        info = _owner_info(self.kind, self.dest)
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
        while True:
            if _fcntl is None:  # pragma: no cover
                try:
                    fd = os.open(self._lock_path, flags | os.O_EXCL, 0o644)
                except FileExistsError:
                    raise self._busy(_read_json(self._lock_path)) from None
            else:
                fd = os.open(self._lock_path, flags, 0o644)
                if not _try_lock(fd):
                    os.close(fd)
                    raise self._busy(_read_json(self._lock_path))
                try:  # the previous owner may have removed the file before we locked it
                    same = os.fstat(fd).st_ino == os.stat(self._lock_path).st_ino
                except FileNotFoundError:
                    same = False
                if not same:
                    os.close(fd)
                    continue
            os.ftruncate(fd, 0)
            os.write(fd, info)
            self._lock_fd = fd
            return

    def _busy(self, holder: dict) -> Exception:
        who = f"pid {holder['pid']}" if "pid" in holder else "another process"
        since = f", started {holder['started']}" if "started" in holder else ""
        return _refuse(self.dest, f"is being written by another hydrodrive run ({who}{since});"
                       " wait until it has finished, or choose another -o")

    def _make_tmp(self) -> None:
        tmp = Path(tempfile.mkdtemp(prefix=f"{_TMP_PREFIX}{os.getpid()}-",
                                    dir=self.dest.parent))
        os.chmod(tmp, 0o777 & ~_umask())
        self.tmp = tmp
        self._tmp_fd = self._locked_marker(tmp)

    def _locked_marker(self, folder: Path) -> int:
        """Create ``folder/.hydrodrive-tmp``, locked before it gets its name (a scan by
        :func:`clean_stale` never sees it unlocked)."""
        new = folder / (_TMP_MARKER + f".{os.getpid()}")
        fd = os.open(new, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
        _try_lock(fd)
        os.write(fd, _owner_info(self.kind, self.dest))
        os.replace(new, folder / _TMP_MARKER)
        return fd

    # -- finishing
    def commit(self, files: list[str]) -> Path:
        """Move the finished temporary folder to the destination; return the destination.

        Writes the ``.hydrodrive-output`` marker (listing `files`) first, checks the
        destination again (a file put there meanwhile makes the commit fail and is never
        deleted), then swaps by renames only: at every moment the destination is the
        complete old folder or the complete new one. Of the old folder only the files its
        marker lists are deleted; anything else that appeared in it is moved back into the
        new folder.
        """
        from hydrodrive import __version__

        names = [str(f) for f in files]
        atomic_write_text(self.tmp / OUTPUT_MARKER, json.dumps({
            "written_by": "hydrodrive", "hydrodrive_version": __version__, "kind": self.kind,
            "files": names, "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }, indent=1) + "\n")
        check_output_dir(self.dest, self.force, self.kind)
        dest = self.dest
        if not (dest.exists() or dest.is_symlink()):
            try:
                os.rename(self.tmp, dest)
            except OSError as exc:
                raise _refuse(dest, "appeared while the run was writing and is not empty; "
                              f"nothing was replaced ({exc.strerror})") from None
        else:
            self._swap(dest)
        self.committed = True
        with contextlib.suppress(OSError):
            os.unlink(dest / _TMP_MARKER)
        self._close_tmp()
        _fsync_dir(dest.parent)
        return dest

    def _swap(self, dest: Path) -> None:
        own = _own_names(dest) or set()
        fd = self._locked_marker(dest)  # the old folder, renamed aside, is ours to clean
        old = Path(tempfile.mkdtemp(prefix=f"{_TMP_PREFIX}{os.getpid()}-old-",
                                    dir=dest.parent))
        try:
            os.rename(dest, old)  # onto the empty folder just made (atomic replace)
        except BaseException:
            with contextlib.suppress(OSError):
                os.rmdir(old)
                os.unlink(dest / _TMP_MARKER)
            os.close(fd)
            raise
        try:
            os.rename(self.tmp, dest)
        except BaseException:
            os.rename(old, dest)
            with contextlib.suppress(OSError):
                os.unlink(dest / _TMP_MARKER)
            os.close(fd)
            raise
        _delete_own(old, own)
        for entry in sorted(os.listdir(old)):
            if not (dest / entry).exists():
                os.rename(old / entry, dest / entry)  # someone put it there just now: keep it
        os.close(fd)
        with contextlib.suppress(OSError):
            os.rmdir(old)

    def _close_tmp(self) -> None:
        if self._tmp_fd is not None:
            os.close(self._tmp_fd)
            self._tmp_fd = None

    def release(self) -> None:
        """Remove the temporary folder unless committed, and give the destination up."""
        if not self.committed and self.tmp != self.dest:
            shutil.rmtree(self.tmp, ignore_errors=True)
        self._close_tmp()
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                os.unlink(self._lock_path)
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> OutputClaim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def claim_output_dir(path: str | os.PathLike[str], force: bool = False,
                     kind: str = "run") -> OutputClaim:
    """Take an output folder for this process: the one entry point of every command that
    writes a folder (``run``, ``reproduce``, ``sweep``).

    Parameters
    ----------
    path : str or os.PathLike
        The output folder (its parents are created).
    force : bool, optional
        Allow replacing an existing folder, which must then hold hydrodrive's own outputs
        only (every entry listed by its ``.hydrodrive-output`` marker).
    kind : str, optional
        What is written, for messages and the marker: ``"run"``, ``"report"``, ``"sweep"``.

    Returns
    -------
    OutputClaim
        Use it as a context manager; write into ``claim.tmp``, then ``claim.commit(files)``.

    Raises
    ------
    hydrodrive.errors.ParameterError
        See :func:`check_output_dir`; also when another hydrodrive process holds the same
        destination (an exclusive lock beside it, released by the kernel if that process
        dies), so that a second concurrent run fails at once.

    Notes
    -----
    Leftovers of killed runs in the same parent folder are removed first
    (:func:`clean_stale`). The temporary and lock names have a fixed length, so any
    destination name the file system allows works.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> base = pathlib.Path(tempfile.mkdtemp())
    >>> with claim_output_dir(base / "out", kind="run") as claim:
    ...     _ = atomic_write_text(claim.tmp / "a.txt", "hello")
    ...     _ = claim.commit(["a.txt"])
    >>> sorted(p.name for p in (base / "out").iterdir())
    ['.hydrodrive-output', 'a.txt']
    >>> shutil.rmtree(base)
    """
    out = check_output_dir(path, force, kind)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _refuse(out, f"cannot be created ({exc.strerror or exc})") from None
    claim = OutputClaim(out, force, kind)
    try:
        claim._acquire()
        clean_stale(out.parent)
        check_output_dir(out, force, kind)  # again, now that no other run can change it
        claim._make_tmp()
    except BaseException:
        claim.release()
        raise
    return claim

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
