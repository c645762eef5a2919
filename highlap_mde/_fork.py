"""Work done in a forked child process while the caller goes on (Linux), in a fresh process only.

:func:`in_child` starts ``fn(*args)`` in a child made by ``os.fork`` and returns a function
that waits for the child's result. The child gets a copy of the caller's memory (the
loaded model) and sends its result back pickled through a pipe; it shares nothing else.

A child is forked only while no native library with worker threads that the child will
use has started in this process: the CSG kernel (manifold3d) and HiGHS start a worker
thread on their first use, and a child forked after that would inherit their state
without the threads (a child that then meshes a solid could wait for them forever). Their
first use calls :func:`note_native_threads`; a caller names the libraries its child uses
(``uses``, by default both). Otherwise, where there is no ``os.fork``, while other Python
threads run, or when the child fails in any way (an exception, a result that does not
pickle, a crash), the work runs in the caller when its result is asked for: the same
result, the same exceptions, only not in parallel.

A child pays for itself only on a core that would otherwise idle: the pages both
processes then write are copied, and on a busy machine the two processes only slow each
other down (measured for the planner in ``docs/planning.md``). By default (``HIGHLAP_FORK`` unset
or ``auto``) a child is forked only while the one-minute load average leaves a core free
(at most the number of usable cores less one); ``HIGHLAP_FORK=always`` forks whenever it
is safe, ``never`` never.
"""

from __future__ import annotations

import os
import pickle
import sys
import threading
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["in_child", "note_native_threads", "can_fork", "spare_core", "LIBRARIES"]

_T = TypeVar("_T")

#: every library with worker threads, by the name :func:`note_native_threads` is given
LIBRARIES = ("manifold3d", "highs")

_started: set[str] = set()


def note_native_threads(library: str) -> None:
    """Record that ``library`` (one of :data:`LIBRARIES`) has run here and has its worker threads."""
    _started.add(library)


def can_fork(uses: tuple[str, ...] = LIBRARIES) -> bool:
    """Whether :func:`in_child` forks now for a child that uses the libraries ``uses``:
    Linux, only the main Python thread, none of those libraries started, and (unless
    ``HIGHLAP_FORK`` says otherwise) a core free."""
    policy = os.environ.get("HIGHLAP_FORK", "auto")
    if policy == "never" or not hasattr(os, "fork") or not sys.platform.startswith("linux"):
        return False  # elsewhere a forked child of a process with system frameworks loaded may hang
    if threading.active_count() != 1 or _started.intersection(uses):
        return False
    return policy == "always" or spare_core()


def spare_core() -> bool:
    """Whether the one-minute load average leaves one of the usable cores free."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    try:
        load = os.getloadavg()[0]
    except OSError:
        return False
    return cores >= 2 and load <= cores - 1


def in_child(fn: Callable[..., _T], *args: Any, uses: tuple[str, ...] = LIBRARIES) -> Callable[[], _T]:
    """``fn(*args)`` started in a forked child (see the module notes) that uses the native
    libraries ``uses``; the returned function waits for its result. Without a child, ``fn``
    runs when the result is asked for."""
    if not can_fork(uses):
        return lambda: fn(*args)
    read_end, write_end = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: compute, send, leave without running the caller's exit handlers
        code = 1
        try:
            os.close(read_end)
            try:
                payload = pickle.dumps((True, fn(*args)), protocol=pickle.HIGHEST_PROTOCOL)
            except BaseException:  # the caller runs fn itself and meets the exception there
                payload = pickle.dumps((False, None))
            with os.fdopen(write_end, "wb") as out:
                out.write(payload)
            code = 0
        finally:
            os._exit(code)
    os.close(write_end)

    def result() -> _T:
        with os.fdopen(read_end, "rb") as pipe:
            data = pipe.read()
        _, status = os.waitpid(pid, 0)
        reply: tuple[bool, Any] = (False, None)
        if status == 0:
            try:
                reply = pickle.loads(data)
            except Exception:  # a truncated or unreadable result: compute it here
                pass
        if not reply[0]:
            return fn(*args)
        out: _T = reply[1]
        return out

    return result
