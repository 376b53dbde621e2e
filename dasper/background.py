"""Work beside a command's main line, in a forked child process: `dasper design` draws its
pictures in one and runs its mesh checks in another while the parent builds, checks and writes
the parts and plates (on two cores the wall time is nearer the longest line than their sum).

The child is forked, not spawned: it starts at once with the parent's modules and data, and
imports matplotlib only there (the parent never does). It runs `job(inbox)`, where `inbox()`
returns the next object the parent `send`s (what the parent computes after the fork); its
return value or its exception comes back pickled through a pipe, and `result()` returns the
one or raises the other in the parent, so an error in the child is reported exactly as the
same error in the parent would be (one line, same exit code). The child ignores Ctrl-C: the
parent handles it and `cancel()`s the child (killed and reaped), before the parent's clean-up
removes the partial output, so an interrupted run still leaves nothing. SIGTERM and SIGHUP end
the child at once; the parent handles them as Ctrl-C.

Where fork is missing or only one CPU is usable, or DASPER_SERIAL=1 is set, the same job runs
in the parent when `result()` is called, with the objects sent so far: same files, same
report, no parallel gain.

The child must not call manifold3d: its thread pool (TBB) does not survive a fork. It gets
meshes as arrays.
"""

from __future__ import annotations

import gc
import os
import pickle
import signal
import struct
import sys
import threading
import warnings
from collections.abc import Callable
from typing import Any

Inbox = Callable[[], Any]
_HEADER = struct.Struct("<Q")


def parallel_possible() -> bool:
    """Fork exists, two CPUs are usable and DASPER_SERIAL is not set."""
    if os.environ.get("DASPER_SERIAL") or not hasattr(os, "fork"):
        return False
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cpus = os.cpu_count() or 1
    return cpus > 1


def _message(obj: Any) -> bytes:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    return _HEADER.pack(len(data)) + data


def _write_all(fd: int, message: bytes) -> None:
    view = memoryview(message)
    while view:
        view = view[os.write(fd, view):]


def _write_message(fd: int, obj: Any) -> None:
    _write_all(fd, _message(obj))


def _write_quietly(fd: int, message: bytes, after: threading.Thread | None = None) -> None:
    """`send`'s writer thread: it waits for the writer of the message before (`after`: the
    messages go through the pipe whole and in order); a child that ended early closes the
    pipe (its error comes with `result()`), and a closed descriptor means the parent
    cancelled it."""
    if after is not None:
        after.join()
    try:
        _write_all(fd, message)
    except OSError:
        pass


def _read_exactly(fd: int, n: int) -> bytes:
    chunks, got = [], 0
    while got < n:
        chunk = os.read(fd, min(n - got, 1 << 20))
        if not chunk:
            raise EOFError("the background process ended without an answer")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _read_message(fd: int) -> Any:
    (n,) = _HEADER.unpack(_read_exactly(fd, _HEADER.size))
    return pickle.loads(_read_exactly(fd, n))


def _picklable(exc: BaseException) -> BaseException:
    """The exception itself if it survives pickling, else a RuntimeError that names it."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:
        return RuntimeError(f"{type(exc).__name__}: {exc}")


def _child_signals() -> None:
    """The parent handles Ctrl-C (it cancels the child). SIGTERM and SIGHUP end the child at
    once, as any process: the handlers it inherited would stop the parent's command, and the
    parent, which gets the same signal from a process group or a service manager, removes the
    partial output."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        signum = getattr(signal, name, None)
        if signum is not None and callable(signal.getsignal(signum)):
            signal.signal(signum, signal.SIG_DFL)


class Background:
    """`job(inbox)` in a forked child (or, without one, in the parent at `result()`)."""

    def __init__(self, job: Callable[[Inbox], Any], parallel: bool | None = None) -> None:
        self._job = job
        self._sent: list[Any] = []
        self._writers: list[threading.Thread] = []
        self.pid: int | None = None
        if not (parallel_possible() if parallel is None else parallel):
            return
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        # the objects made so far move to the collector's permanent generation for the child:
        # a collection there would otherwise write to every one of them and copy the pages it
        # shares with the parent (copy-on-write); the parent takes them back after the fork
        gc.freeze()
        try:
            with warnings.catch_warnings():
                # Python 3.12+ warns on fork in a process with threads (numpy's BLAS pool); the
                # child touches no lock those threads hold (no manifold3d, see above)
                warnings.simplefilter("ignore", DeprecationWarning)
                pid = os.fork()
        except BaseException:  # no child: the parent's objects go back to its collector
            gc.unfreeze()
            raise
        if pid == 0:  # the child
            os.close(self._to_child)
            os.close(self._from_child)
            self._child(to_child_r, from_child_w)
        self.pid = pid
        gc.unfreeze()  # the parent collects its own garbage as before
        os.close(to_child_r)
        os.close(from_child_w)

    def _child(self, inbox_fd: int, out_fd: int) -> None:
        code = 0
        try:
            _child_signals()
            try:
                answer: tuple[str, Any] = ("ok", self._job(lambda: _read_message(inbox_fd)))
            except BaseException as exc:  # every failure goes to the parent
                answer = ("error", _picklable(exc))
            try:
                _write_message(out_fd, answer)
            except Exception as exc:  # the result itself does not pickle: a bug, say so
                _write_message(out_fd, ("error", RuntimeError(
                    f"background result not transferable: {type(exc).__name__}: {exc}")))
        except BaseException:  # the parent is gone: nothing to tell
            code = 1
        finally:
            os._exit(code)  # no atexit, no pytest teardown, no buffered output of the parent

    def send(self, obj: Any) -> None:
        """Hand the child the next object its `inbox()` returns. The parent goes on at once:
        a thread writes it, since the child reads it only when it is ready for it (the meshes
        are megabytes; a pipe holds 64 kB, so a plain write would wait for the child)."""
        if self.pid is None:
            self._sent.append(obj)
            return
        before = self._writers[-1] if self._writers else None
        writer = threading.Thread(target=_write_quietly,
                                  args=(self._to_child, _message(obj), before), daemon=True)
        writer.start()
        self._writers.append(writer)

    def result(self) -> Any:
        """The job's return value; its exception is raised here."""
        if self.pid is None:
            queued = iter(self._sent)
            return self._job(lambda: next(queued))
        try:
            kind, value = _read_message(self._from_child)
        except EOFError:
            kind, value = "error", RuntimeError(
                "the background process (pictures and plates) ended without an answer")
        except BaseException:  # Ctrl-C while waiting: do not wait for the child to finish
            self.cancel()
            raise
        self._reap()
        if kind == "error":
            raise value
        return value

    def cancel(self) -> None:
        """Stop the child now (after an error or Ctrl-C in the parent) and reap it."""
        if self.pid is None:
            return
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self._reap()

    def _reap(self) -> None:
        if self.pid is None:
            return
        pid, self.pid = self.pid, None
        while True:
            try:
                os.waitpid(pid, 0)
                break
            except InterruptedError:
                continue
            except ChildProcessError:
                break
        # the child is gone, so a writer still blocked gets EPIPE and ends; only then are the
        # descriptors closed (closed under a writer, the number could be another file's)
        for writer in self._writers:
            writer.join()
        for fd in (self._to_child, self._from_child):
            try:
                os.close(fd)
            except OSError:
                pass
