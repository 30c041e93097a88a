"""potcal/report_check.py without a browser (issue 38): a stand-in for Selenium's Chrome driver returns the
page measurements a browser would, and the check must open the report as a file URI in headless Chromium on
an A4-wide window with its own profile (removed after), measure it on screen and with the print stylesheet,
and list each kind of problem; the command's exit status follows.  The real browser run is test_workflow.py's."""
import argparse
import json
import tempfile
from pathlib import Path

import pytest

from potcal import report_check

FINE = {"page_width": 794, "figures": 3, "figures_not_loaded": 0, "figures_without_alt": 0, "broken_links": [],
        "tables": 2, "tables_past_the_page": []}


class FakeChrome:
    """What the check asks of webdriver.Chrome, answering with the given measurements and log."""
    made = []

    def __init__(self, options=None, service=None, screen=FINE, printed=FINE, log=()):
        self.options, self.service = options, service
        self.screen, self.printed, self.log = screen, printed, list(log)
        self.calls = []
        FakeChrome.made.append(self)

    def get(self, url):
        self.calls.append(("get", url))

    def execute_script(self, script):
        assert script == report_check._MEASURE
        media = [c for c in self.calls if c[0] == "cdp"]
        self.calls.append(("script", "print" if media else "screen"))
        return dict(self.printed if media else self.screen)

    def execute_cdp_cmd(self, cmd, args):
        self.calls.append(("cdp", cmd, args))

    def get_log(self, kind):
        self.calls.append(("log", kind))
        return self.log

    def quit(self):
        self.calls.append(("quit",))


@pytest.fixture
def chrome(monkeypatch):
    from selenium import webdriver
    FakeChrome.made = []
    answers = {}

    def make(options=None, service=None):
        return FakeChrome(options, service, **answers)

    monkeypatch.setattr(webdriver, "Chrome", make)
    return answers


def _report(tmp_path):
    html = tmp_path / "report.html"
    html.write_text("<html></html>")
    return html


def test_a_report_that_reads_and_prints_well_has_no_problems(tmp_path, chrome):
    html = _report(tmp_path)
    res = report_check.check(html, chromium="/opt/chromium")
    assert res == {"report": str(html.resolve()), "screen": FINE, "print": FINE, "console_errors": [], "problems": []}
    driver = FakeChrome.made[-1]
    assert driver.calls == [("get", html.resolve().as_uri()), ("script", "screen"),
                            ("cdp", "Emulation.setEmulatedMedia", {"media": "print"}), ("script", "print"),
                            ("log", "browser"), ("quit",)]
    args = driver.options.arguments
    # headless, and quiet: no first-run dialogue, no background network traffic (QUIC, component updates,
    # sync), nothing but the report's own file loaded
    assert args[:-1] == ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                         "--disable-background-networking", "--disable-component-update", "--disable-sync",
                         "--window-size=794,1123"]
    assert (report_check.A4_WIDTH_PX, report_check.A4_HEIGHT_PX) == (794, 1123)   # 210 x 297 mm at 96 px/inch
    assert round(210 / 25.4 * 96) == 794 and round(297 / 25.4 * 96) == 1123
    profile = [a.split("=", 1)[1] for a in args if a.startswith("--user-data-dir=")]
    assert len(profile) == 1 and not Path(profile[0]).exists()              # its own profile, removed after
    assert Path(profile[0]).parent == Path(tempfile.gettempdir()) and Path(profile[0]).name.startswith("report-check-")
    assert driver.options.binary_location == "/opt/chromium"
    assert driver.options.to_capabilities()["goog:loggingPrefs"] == {"browser": "ALL"}


def test_each_kind_of_problem_is_listed(tmp_path, chrome):
    chrome.update(screen=dict(FINE, figures_not_loaded=2, figures_without_alt=1, broken_links=["results", "fig-3"]),
                  printed=dict(FINE, page_width=700, tables_past_the_page=[[1, 812]]),
                  log=[{"level": "SEVERE", "message": "x.js 404"}, {"level": "WARNING", "message": "slow"},
                       {"message": "no level"}])
    res = report_check.check(_report(tmp_path))
    assert res["console_errors"] == ["x.js 404"]
    assert res["problems"] == [
        "2 figure(s) did not load", "1 figure(s) without alt text", "links to missing sections: ['results', 'fig-3']",
        "1 table(s) run past the printed page (index, right edge px; page 700 px): [[1, 812]]",
        "console errors: ['x.js 404']"]
    # the table past the page counts in print only; figures and links on screen only
    chrome.update(screen=dict(FINE, tables_past_the_page=[[0, 900]]),
                  printed=dict(FINE, figures_not_loaded=1, broken_links=["x"]), log=[])
    assert report_check.check(_report(tmp_path))["problems"] == []


def test_the_browser_is_closed_when_a_measurement_fails(tmp_path, chrome, monkeypatch):
    def boom(self, script):
        raise RuntimeError("page crashed")

    monkeypatch.setattr(FakeChrome, "execute_script", boom)
    with pytest.raises(RuntimeError, match="page crashed"):
        report_check.check(_report(tmp_path))
    driver = FakeChrome.made[-1]
    assert driver.calls[-1] == ("quit",)
    profile = [a.split("=", 1)[1] for a in driver.options.arguments if a.startswith("--user-data-dir=")][0]
    assert not Path(profile).exists()


def test_the_default_browser_is_chromium_on_the_path(tmp_path, chrome, monkeypatch):
    import shutil
    monkeypatch.setattr(shutil, "which", lambda name: {"chromium": "/here/chromium",
                                                       "chromedriver": "/here/chromedriver"}.get(name))
    report_check.check(_report(tmp_path))
    driver = FakeChrome.made[-1]
    assert driver.options.binary_location == "/here/chromium"
    assert driver.service.path == "/here/chromedriver"
    monkeypatch.setattr(shutil, "which", lambda name: None)
    report_check.check(_report(tmp_path))
    driver = FakeChrome.made[-1]
    assert driver.options.binary_location == "/usr/bin/chromium"
    assert driver.service.path == "/usr/bin/chromedriver"


def test_a_missing_report_is_refused(tmp_path, chrome, capsys):
    with pytest.raises(FileNotFoundError, match="no such report"):
        report_check.check(tmp_path / "missing.html")
    assert FakeChrome.made == []
    assert report_check.main([str(tmp_path / "missing.html")]) == 2
    err = capsys.readouterr().err
    assert err == (f"error: report: {tmp_path / 'missing.html'}: no such file (the report's HTML, "
                   "results/<responses>/report.html)\n")


def test_the_command_prints_the_findings_and_fails_on_a_problem(tmp_path, chrome, capsys):
    html = _report(tmp_path)
    assert report_check.main([str(html), "--chromium", "/opt/c"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["problems"] == [] and out["report"] == str(html.resolve())
    assert FakeChrome.made[-1].options.binary_location == "/opt/c"
    chrome.update(log=[{"level": "SEVERE", "message": "boom"}])
    assert report_check.main([str(html)]) == 1
    assert json.loads(capsys.readouterr().out)["problems"] == ["console errors: ['boom']"]


def test_a_profile_the_browser_removed_itself_is_no_error(tmp_path, chrome, monkeypatch):
    import shutil

    def quit_and_clean(self):
        self.calls.append(("quit",))
        for a in self.options.arguments:
            if a.startswith("--user-data-dir="):
                shutil.rmtree(a.split("=", 1)[1])

    monkeypatch.setattr(FakeChrome, "quit", quit_and_clean)
    assert report_check.check(_report(tmp_path))["problems"] == []


def test_the_commands_parser(monkeypatch, tmp_path, chrome, capsys):
    from dem.cli_help import options_without_help
    seen = []
    parse = argparse.ArgumentParser.parse_args

    def record(self, *a, **kw):
        seen.append(self)
        return parse(self, *a, **kw)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", record)
    report_check.main([str(_report(tmp_path))])
    parser = seen[-1]
    assert parser.prog == "python -m potcal.report_check"          # the command as docs/testing.md gives it
    assert parser.description == report_check.__doc__.split("\n\n")[0]
    assert options_without_help(parser) == []
    assert parser.parse_args(["r.html"]).chromium is None
