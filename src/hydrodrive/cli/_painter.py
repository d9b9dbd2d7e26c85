"""Draw ``run``'s figure in a forked helper process, beside the simulation.

Importing matplotlib takes about as long as loading the numba cache and simulating
(0.3-0.6 s each on the project's machine, docs/benchmarks.md "Start-up"), and a thread
cannot overlap them (both hold the GIL). ``run`` therefore forks a helper as soon as the
scenario is valid; the helper imports matplotlib while the main process imports numba and
simulates, then draws the figure files from the result's min/max envelope (a few thousand
points, :func:`hydrodrive.figure.envelope`: what the figure would draw anyway) sent through
a pipe, while the main process writes the time series.

The helper writes only the paths it is given (temporary files inside the run's temporary
folder, atomically), sends back "ok" or the exception it raised (re-raised in the main
process: an ``OSError`` such as a full disk is reported as usual), and is killed if the main
process stops first. Where ``os.fork`` is missing, or other threads run (forking them is not
safe), the figure is drawn in the main process as before.
"""

from __future__ import annotations

import os
import pickle
import struct
import threading
from pathlib import Path
from typing import Any

__all__ = ["Painter"]

_HEADER = struct.Struct("!Q")


def _send(fd: int, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view):]


def _recv(fd: int) -> Any:
    def exactly(n: int) -> bytes:
        chunks = []
        while n:
            chunk = os.read(fd, min(n, 1 << 20))
            if not chunk:
                raise EOFError("figure helper: pipe closed")
            chunks.append(chunk)
            n -= len(chunk)
        return b"".join(chunks)

    (size,) = _HEADER.unpack(exactly(_HEADER.size))
    return pickle.loads(exactly(size))


def _child(inbox: int, outbox: int) -> None:
    """The helper: import matplotlib, wait for (result, paths), draw, answer."""
    try:
        import matplotlib.backends.backend_agg  # noqa: F401  (the slow part, done early)
        import matplotlib.figure  # noqa: F401

        from hydrodrive import figure  # noqa: F401
    except BaseException:  # noqa: BLE001 - reported below when the job arrives
        pass
    job = _recv(inbox)
    if job is None:
        return
    result, paths = job
    try:
        from hydrodrive.figure import save

        fig = result.plot(paths[0])
        for p in paths[1:]:
            save(fig, p)
        answer: Any = ("ok", None)
    except BaseException as exc:  # noqa: BLE001 - sent back and re-raised by the parent
        answer = ("error", exc)
    try:
        _send(outbox, answer)
    except Exception:  # an exception that does not pickle: its text
        _send(outbox, ("error", RuntimeError(f"{type(answer[1]).__name__}: {answer[1]}")))


class Painter:
    """A forked figure helper (or None from :meth:`start` where forking is not safe)."""

    def __init__(self, pid: int, to_child: int, from_child: int) -> None:
        self.pid, self.to_child, self.from_child = pid, to_child, from_child
        self.sent = False

    @classmethod
    def start(cls) -> Painter | None:
        """Fork the helper; None where ``os.fork`` is missing or other threads run."""
        if not hasattr(os, "fork") or threading.active_count() > 1:
            return None
        down_r, down_w = os.pipe()
        up_r, up_w = os.pipe()
        pid = os.fork()
        if pid == 0:  # the helper
            code = 0
            try:
                os.close(down_w)
                os.close(up_r)
                _child(down_r, up_w)
            except BaseException:  # noqa: BLE001 - the parent sees EOF and draws itself
                code = 1
            finally:
                os._exit(code)
        os.close(down_r)
        os.close(up_w)
        return cls(pid, down_w, up_r)

    def draw(self, result: Any, paths: list[Path]) -> bool:
        """Send the job: `result` (reduced to its envelope) and the figure files to write.
        False if the helper has died (the caller draws the figure itself)."""
        from hydrodrive.figure import PIXELS, POINTS_PER_PIXEL, envelope

        try:
            _send(self.to_child, (envelope(result, POINTS_PER_PIXEL * PIXELS),
                                  [str(p) for p in paths]))
        except BrokenPipeError:
            self.close()
            return False
        self.sent = True
        return True

    def wait(self) -> None:
        """The helper's answer: return when the files are written, else raise its error."""
        try:
            status, exc = _recv(self.from_child)
        finally:
            self.close()
        if status != "ok":
            raise exc

    def close(self) -> None:
        """Stop the helper (if still running) and reap it; idempotent."""
        if self.pid is None:
            return
        for fd in (self.to_child, self.from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        try:
            pid, _ = os.waitpid(self.pid, os.WNOHANG)
            if pid == 0:
                import signal

                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
        except (ChildProcessError, ProcessLookupError):
            pass
        self.pid = None
