"""A job stops, with a message naming it, when it runs longer or grows larger than its rule declares
(``resources: runtime`` in minutes, ``mem_mb``), instead of being killed without a word by a scheduler
or running on unnoticed (issue 14).

A watchdog thread reads the wall time and the process's resident memory (``/proc/self/statm``; the peak
from ``getrusage`` where that is missing) every ``poll`` seconds and, past a limit, signals the main
thread (SIGUSR1), which then raises :class:`ResourceLimitExceeded`.  The engine's kernels return to Python every
few steps, so the stop comes within a fraction of a second.
"""
from __future__ import annotations

import os
import resource
import signal
import sys
import threading
import time
from contextlib import contextmanager


class ResourceLimitExceeded(RuntimeError):
    pass


_DECLARED = {"what": None, "runtime_min": None}   # the limits of the block running now (declared_limits)


def declared_runtime():
    """(what, runtime in minutes) the running block declares (:func:`declared_limits`); (None, None) outside
    one: for a job to say, before it starts, that it cannot finish within its rule's runtime."""
    return _DECLARED["what"], _DECLARED["runtime_min"]


def resident_mb() -> float:
    """The process's resident memory now, MB (the peak so far where /proc is missing)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2 ** 20
    except (OSError, ValueError, IndexError):
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / 2 ** 20 if sys.platform == "darwin" else peak / 1024


@contextmanager
def declared_limits(what: str, runtime_min=None, mem_mb=None, poll=1.0):
    """Run the block under ``runtime_min`` minutes of wall time and ``mem_mb`` MB of resident memory
    (None: no limit); past one, raise :class:`ResourceLimitExceeded` naming ``what`` and the limit.

    The watchdog signals the main thread with SIGUSR1, whose handler (installed for the block, the old
    one restored after) raises the error; so a real Ctrl-C stays a KeyboardInterrupt, and whatever
    handler a library set for SIGINT does not matter.  Off the main thread (no signal handlers there) the
    block runs unwatched."""
    if (runtime_min is None and mem_mb is None) or threading.current_thread() is not threading.main_thread():
        yield
        return
    _DECLARED.update(what=what, runtime_min=runtime_min)
    start = time.monotonic()
    done = threading.Event()
    reason = []

    def on_signal(signum, frame):
        if reason and not done.is_set():
            raise ResourceLimitExceeded(reason[0] + "; raise it in the rule or the profile")

    def watch():
        while not done.wait(poll):
            if runtime_min is not None and time.monotonic() - start > 60.0 * runtime_min:
                reason.append(f"{what}: ran longer than the {runtime_min:g} min its rule declares "
                              "(resources: runtime)")
            elif mem_mb is not None and resident_mb() > mem_mb:
                reason.append(f"{what}: used more than the {mem_mb:g} MB of memory its rule declares "
                              f"(resources: mem_mb; {resident_mb():.0f} MB resident)")
            if reason:
                os.kill(os.getpid(), signal.SIGUSR1)
                return

    previous = signal.signal(signal.SIGUSR1, on_signal)
    t = threading.Thread(target=watch, name="declared-limits", daemon=True)
    t.start()
    try:
        yield
    finally:
        done.set()
        signal.signal(signal.SIGUSR1, previous)
        _DECLARED.update(what=None, runtime_min=None)
