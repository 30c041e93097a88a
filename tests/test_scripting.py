"""potcal.scripting: the Snakemake scripts' wrapper, on a stub ``snakemake`` object (issue 38: its mutation run)."""
import contextlib
import logging
import re
from types import SimpleNamespace

import pytest
from snakemake.iocontainers import Namedlist

from potcal import scripting
from potcal.errors import InputError
from potcal.limits import ResourceLimitExceeded


@pytest.fixture(autouse=True)
def restore_logging():
    yield
    logging.basicConfig(handlers=[logging.NullHandler()], force=True)


@pytest.fixture
def limits(monkeypatch):
    """declared_limits replaced by a recorder of what the wrapper declares."""
    seen = []

    @contextlib.contextmanager
    def record(what, runtime_min=None, mem_mb=None, poll=1.0):
        seen.append((what, runtime_min, mem_mb))
        yield
    monkeypatch.setattr(scripting, "declared_limits", record)
    return seen


def test_number():
    assert scripting._number(5) == 5.0 and type(scripting._number(5)) is float and scripting._number(0.5) == 0.5
    for v in (0, -1, True, "5", None):
        assert scripting._number(v) is None


def test_the_rule_its_wildcards_and_resources_are_declared(tmp_path, limits):
    sm = SimpleNamespace(log=Namedlist(fromdict={"other": str(tmp_path / "o.log"), "log": str(tmp_path / "l.log")}),
                         resources=Namedlist(fromdict={"runtime": 30, "mem_mb": 2000, "tmpdir": "/tmp"}),
                         wildcards=Namedlist(fromdict={"run_id": "pb01-x-s1", "seed": "1"}), rule="simulate_point")
    done = []
    scripting.run(lambda s: done.append(s), sm)
    assert done == [sm]
    assert limits == [("rule simulate_point (run_id=pb01-x-s1, seed=1)", 30.0, 2000.0)]
    text = (tmp_path / "l.log").read_text()          # the entry named log, not the first
    assert re.fullmatch(r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} INFO done\n", text), text
    assert not (tmp_path / "o.log").exists()


def test_without_log_resources_or_wildcards(tmp_path, limits, capsys):
    sm = SimpleNamespace(log=[])
    scripting.run(lambda s: None, sm)
    assert limits == [("rule ?", None, None)]
    assert capsys.readouterr().err.endswith("INFO done\n")
    sm = SimpleNamespace(log=Namedlist(toclone=[str(tmp_path / "first.log")]), resources={"runtime": "x", "mem_mb": 0}, rule="r")
    scripting.run(lambda s: None, sm)
    assert limits[-1] == ("rule r", None, None) and (tmp_path / "first.log").read_text().endswith("INFO done\n")


def test_bad_input_and_a_limit_exit_1_with_one_line(tmp_path, limits):
    log = tmp_path / "sub" / "x.log"
    log.parent.mkdir()
    log.write_text("an earlier run's log\n")
    sm = SimpleNamespace(log=Namedlist(toclone=[str(log)]), rule="r")

    def bad(_):
        raise InputError("f.csv", "a number", got="x")
    with pytest.raises(SystemExit) as exc:
        scripting.run(bad, sm)
    assert exc.value.code == 1
    text = log.read_text()
    assert "an earlier run" not in text                                 # the log is written afresh
    assert text.endswith(" ERROR bad input: f.csv: expected a number, got 'x'\n"), text

    def late(_):
        raise ResourceLimitExceeded("rule r: ran longer than the 1 min its rule declares")
    with pytest.raises(SystemExit) as exc:
        scripting.run(late, sm)
    assert exc.value.code == 1
    assert log.read_text().endswith(" ERROR rule r: ran longer than the 1 min its rule declares\n")


def test_any_other_failure_is_logged_with_its_traceback_and_raised(tmp_path, limits):
    log = tmp_path / "x.log"

    def broken(_):
        raise KeyError("no such column")
    with pytest.raises(KeyError):
        scripting.run(broken, SimpleNamespace(log=Namedlist(toclone=[str(log)]), rule="r"))
    text = log.read_text()
    assert " ERROR step failed:\nTraceback (most recent call last):" in text and "KeyError: 'no such column'" in text
    assert "INFO done" not in text
