"""Child processes that end with their parent, and leave signals to it.

pmwm starts other processes: the workspace sweep's pool workers, LinuxCNC's ``rs274``, the
design search's Dask workers. Two rules keep a user's machine clean:

- a child dies with its parent: :func:`die_with_parent` asks Linux to kill it when the
  parent goes (``prctl(PR_SET_PDEATHSIG, SIGKILL)``), so a ``kill -9`` of ``pmwm`` leaves
  nothing behind; elsewhere a watch thread polls the parent;
- a child ignores Ctrl-C (:func:`worker_init`, or its own session for rs274): the terminal
  sends SIGINT to the whole process group, and the parent alone reacts (one line, exit
  130) and ends its children.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

_PR_SET_PDEATHSIG = 1


def die_with_parent(parent: int | None = None) -> None:
    """End this process when its parent ``parent`` (default: the current one) is gone.

    Call it in the child, first thing (a ``preexec_fn`` or a pool initializer).
    """
    parent = os.getppid() if parent is None else parent
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except OSError:
            _watch(parent)
            return
        if os.getppid() != parent:  # the parent died before prctl took effect
            os._exit(1)
        return
    _watch(parent)


def _watch(parent: int) -> None:
    """A daemon thread that ends the process once ``parent`` is no longer its parent."""
    def run() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=run, name="pmwm-parent-watch", daemon=True).start()


def worker_init(parent: int) -> None:
    """Initializer of a pool worker: ignore Ctrl-C, end quietly on SIGTERM, die with ``parent``.

    A forked worker inherits the CLI's SIGTERM handler (raise, unwind, print one line): the
    pool ends its workers with SIGTERM, which must end them silently instead.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(parent)


@contextlib.contextmanager
def signals_deferred():
    """Hold Ctrl-C and SIGTERM until the block ends, then act on the first that came.

    For work that must not be cut in the middle: closing a cluster (cut, it leaves Dask's
    exit hook waiting forever), a fork (Python's at-fork callbacks print a signal's
    exception instead of raising it), xacro (it turns one into an error of its own). In a
    thread other than the main one, it does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def hold(signum, frame) -> None:
        pending.append(signum)

    previous = {sig: signal.signal(sig, hold) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if pending:
        handler = previous[pending[0]]
        if callable(handler):
            handler(pending[0], None)
        elif handler == signal.SIG_DFL:
            signal.raise_signal(pending[0])
