"""A job past the runtime or memory its rule declares stops with a message naming it (issue 14)."""
import time
from types import SimpleNamespace

import numpy as np
import pytest

from potcal.limits import ResourceLimitExceeded, declared_limits, resident_mb
from potcal.scripting import run


def test_runtime_past_the_declared_limit_stops_with_the_name():
    t0 = time.monotonic()
    with pytest.raises(ResourceLimitExceeded, match=r"run_id=pb01-x-s1\): ran longer than the 0.01 min"):
        with declared_limits("rule simulate_point (run_id=pb01-x-s1)", runtime_min=0.01, poll=0.05):
            while time.monotonic() - t0 < 30:
                sum(range(1000))
    assert time.monotonic() - t0 < 5          # stopped soon after 0.6 s, not at the loop's end


def test_memory_past_the_declared_limit_stops_with_the_name():
    held = []
    limit = resident_mb() + 200
    with pytest.raises(ResourceLimitExceeded, match=r"used more than the .* MB of memory"):
        with declared_limits("rule pack_pot (seed=2)", mem_mb=limit, poll=0.02):
            for _ in range(100):                       # up to 1.6 GB, 16 MB at a time
                held.append(np.ones(2 * 2 ** 20))
                time.sleep(0.01)
    assert len(held) < 100
    del held


def test_within_the_limits_nothing_happens():
    with declared_limits("rule x", runtime_min=1.0, mem_mb=resident_mb() + 500, poll=0.01):
        time.sleep(0.1)
    with declared_limits("rule x"):                   # nothing declared: no watchdog
        time.sleep(0.01)


def test_a_real_ctrl_c_is_not_reported_as_a_limit():
    import _thread
    import signal
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)    # as in a plain Python process
    try:
        with pytest.raises(KeyboardInterrupt):
            with declared_limits("rule x", runtime_min=1.0):
                _thread.interrupt_main()
                time.sleep(1)
    finally:
        signal.signal(signal.SIGINT, previous)


def test_the_limit_holds_whatever_a_library_did_to_sigint():
    """The watchdog signals with its own SIGUSR1: a SIGINT handler set elsewhere (ignored here) does not
    stop it (the first version interrupted through SIGINT and was silent in the full test run)."""
    import signal
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    usr1 = signal.getsignal(signal.SIGUSR1)
    try:
        t0 = time.monotonic()
        with pytest.raises(ResourceLimitExceeded, match="ran longer than the 0.005 min"):
            with declared_limits("rule x", runtime_min=0.005, poll=0.02):
                while time.monotonic() - t0 < 30:
                    sum(range(1000))
        assert signal.getsignal(signal.SIGUSR1) == usr1          # the handler is put back
    finally:
        signal.signal(signal.SIGINT, previous)


def test_the_script_wrapper_applies_the_rules_resources(capfd):
    from snakemake.iocontainers import Namedlist
    sm = SimpleNamespace(log=[], resources=Namedlist(fromdict={"runtime": 0.005, "mem_mb": 10 ** 6, "tmpdir": "/tmp"}),
                         wildcards=Namedlist(fromdict={"run_id": "edem03-abcd1234-s1"}), rule="simulate_point")

    def slow(_):
        t0 = time.monotonic()
        while time.monotonic() - t0 < 30:
            sum(range(1000))
    with pytest.raises(SystemExit):
        run(slow, sm)
    assert "rule simulate_point (run_id=edem03-abcd1234-s1): ran longer than the 0.005 min" in capfd.readouterr().err


# --- issue 38: the mutation run's survivors ------------------------------------------------------------------

def _status_kb(field):
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith(field + ":"))


def test_resident_mb_is_the_resident_set_now_not_the_peak():
    big = np.ones(40 * 2 ** 20)          # 320 MB touched, then freed: the peak stays, the resident set falls
    del big
    now_mb, peak_mb = _status_kb("VmRSS") / 1024, _status_kb("VmHWM") / 1024
    assert peak_mb > now_mb + 250
    assert resident_mb() == pytest.approx(now_mb, abs=20)


def test_resident_mb_without_proc_is_the_peak(monkeypatch):
    import builtins
    import resource
    import sys
    real_open = builtins.open

    def no_proc(path, *a, **k):
        if str(path).startswith("/proc/self/statm"):
            raise FileNotFoundError(path)
        return real_open(path, *a, **k)
    monkeypatch.setattr(builtins, "open", no_proc)
    def between(unit):
        """resident_mb() against the peak read just before and just after it (the peak never falls)."""
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        got = resident_mb()
        after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return before / unit <= got <= after / unit
    assert between(1024)                     # Linux: ru_maxrss in kB
    monkeypatch.setattr(sys, "platform", "darwin")
    assert between(2 ** 20)                  # macOS: in bytes
    monkeypatch.setattr(sys, "platform", "linux")
    assert between(1024)


def test_declared_runtime_inside_and_outside_a_block():
    from potcal.limits import declared_runtime
    assert declared_runtime() == (None, None)
    with declared_limits("rule y", runtime_min=2.5, poll=0.05):
        assert declared_runtime() == ("rule y", 2.5)
    assert declared_runtime() == (None, None)
    with declared_limits("rule z", mem_mb=10 ** 6, poll=0.05):
        assert declared_runtime() == ("rule z", None)
