"""dem.progress.RunProgress on a stub simulation and clock (issue 38: its mutation run)."""
import logging
from types import SimpleNamespace

import pytest

from dem import progress as pg


class FakeBar:
    made = []

    def __init__(self, **kw):
        self.kw, self.n, self.disable, self.updates, self.postfix, self.closed = kw, 0, False, [], [], False
        FakeBar.made.append(self)

    def update(self, k):
        self.updates.append(k)
        self.n += k

    def set_postfix_str(self, s, refresh):
        self.postfix.append((s, refresh))

    def close(self):
        self.closed = True


@pytest.fixture
def clock(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(pg.time, "perf_counter", lambda: now[0])
    return now


def test_the_bar_follows_the_steps(monkeypatch, clock):
    import tqdm
    FakeBar.made.clear()
    monkeypatch.setattr(tqdm, "tqdm", FakeBar)
    p = pg.RunProgress("drop pb03-x-s1", total_steps=1000, log_every_s=30)
    bar = FakeBar.made[0]
    assert bar.kw == {"total": 1000, "desc": "drop pb03-x-s1", "unit": "step", "disable": None, "leave": False,
                      "mininterval": 0.5, "dynamic_ncols": True}
    p(SimpleNamespace(step=200, time=0.0125))
    p(SimpleNamespace(step=450, time=0.03))
    assert bar.updates == [200, 250] and bar.postfix == [("t = 12.500 ms", False), ("t = 30.000 ms", False)]
    assert (p.step, p.time) == (450, 0.03) and type(p.step) is int
    p.close()
    assert bar.closed and p.bar is None
    p.close()                                    # twice: no bar left to close
    bar.disable = True
    q = pg.RunProgress("x")
    FakeBar.made[-1].disable = True
    q(SimpleNamespace(step=5, time=1.0))
    assert FakeBar.made[-1].updates == []        # a disabled bar is not updated


def test_a_log_line_every_so_often_and_at_the_end(clock, caplog):
    with caplog.at_level(logging.INFO, logger="dem.progress"):
        p = pg.RunProgress("drop a", total_steps=1000, log_every_s=30, bar=False)
        assert p.bar is None and p.log_every_s == 30.0
        clock[0] = 129.9
        p(SimpleNamespace(step=100, time=0.001))         # 29.9 s: not yet
        clock[0] = 130.0
        p(SimpleNamespace(step=200, time=0.002))         # 30 s: a line
        clock[0] = 159.0
        p(SimpleNamespace(step=300, time=0.003))         # 29 s after that line: none
        clock[0] = 160.5
        p(SimpleNamespace(step=400, time=0.004))
        q = pg.RunProgress("stop rule", total_steps=None, log_every_s=0.0, bar=False)
        q(SimpleNamespace(step=7, time=0.5))
        clock[0] = 170.25
        p.close("peak force 1.5 N")
        q.close()
    lines = [r.getMessage() for r in caplog.records if r.name == "dem.progress"]
    assert lines == ["drop a: step 200/1000, simulated 0.002 s, 30 s wall",
                     "drop a: step 400/1000, simulated 0.004 s, 60 s wall",
                     "stop rule: step 7, simulated 0.5 s, 0 s wall",
                     "drop a: 400 steps, simulated 0.004 s, 70.2 s wall; peak force 1.5 N",
                     "stop rule: 7 steps, simulated 0.5 s, 9.8 s wall"]


def test_a_run_closed_before_any_observation(clock, caplog):
    with caplog.at_level(logging.INFO, logger="dem.progress"):
        p = pg.RunProgress("early", bar=False)
        assert (p.step, p.time, p.total_steps) == (0, 0.0, None)
        p.close()
    assert [r.getMessage() for r in caplog.records if r.name == "dem.progress"] == [
        "early: 0 steps, simulated 0 s, 0.0 s wall"]
