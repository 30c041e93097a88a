"""A job stops, with a message naming it, when it runs longer or grows larger than its rule declares
(``resources: runtime`` in minutes, ``mem_mb``), instead of being killed without a word by a scheduler
or running on unnoticed (issue 14).

A watchdog thread reads the wall time and the process's resident memory (``/proc/self/statm``; the peak
from ``getrusage`` where that is missing) every ``poll`` seconds and, past a limit, interrupts the main
thread, which then raises :class:`ResourceLimitExceeded`.  The engine's kernels return to Python every
few steps, so the stop comes within a fraction of a second.
"""
from __future__ import annotations

import _thread
import os
import resource
import sys
import threading
import time
from contextlib import contextmanager


class ResourceLimitExceeded(RuntimeError):
    pass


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
def declared_limits(what: str, runtime_min=None, mem_mb=None, poll=0.25):
    """Run the block under ``runtime_min`` minutes of wall time and ``mem_mb`` MB of resident memory
    (None: no limit); past one, raise :class:`ResourceLimitExceeded` naming ``what`` and the limit."""
    if runtime_min is None and mem_mb is None:
        yield
        return
    start = time.monotonic()
    done = threading.Event()
    reason = []

    def watch():
        while not done.wait(poll):
            if runtime_min is not None and time.monotonic() - start > 60.0 * runtime_min:
                reason.append(f"{what}: ran longer than the {runtime_min:g} min its rule declares (resources: runtime)")
            elif mem_mb is not None and resident_mb() > mem_mb:
                reason.append(f"{what}: used more than the {mem_mb:g} MB of memory its rule declares "
                              f"(resources: mem_mb; {resident_mb():.0f} MB resident)")
            if reason:
                _thread.interrupt_main()
                return

    t = threading.Thread(target=watch, name="declared-limits", daemon=True)
    t.start()
    try:
        yield
    except KeyboardInterrupt:
        if reason:
            raise ResourceLimitExceeded(reason[0] + "; raise it in the rule or the profile") from None
        raise
    finally:
        done.set()
