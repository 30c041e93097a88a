"""dem.cli_help on a hand-made parser (issue 38: its mutation run)."""
import argparse

from dem.cli_help import HelpWithDefaults, options_without_help


def _parser():
    p = argparse.ArgumentParser(prog="tool", formatter_class=HelpWithDefaults)
    p.add_argument("--rate", type=float, default=100.0, help="scan rate (Hz)")
    p.add_argument("--seed", type=int, default=3, help="the seed (default: the study's)")
    p.add_argument("--out", default=None, help="folder (none: print only)")
    p.add_argument("--quiet", action="store_true", help="no output")
    p.add_argument("--secret", default=argparse.SUPPRESS, help="not shown")
    p.add_argument("--bare", default=1)
    p.add_argument("path")
    p.add_argument("--version", action="version", version="1")
    sub = p.add_subparsers(dest="cmd")
    run = sub.add_parser("run", help="run it")
    run.add_argument("--steps", default=10, help="steps")
    run.add_argument("--undocumented", default=2)
    sub.add_parser("show", help="show it")
    return p


def test_help_says_each_default_once():
    text = _parser().format_help()
    assert "scan rate (Hz) (default: 100.0)" in text
    assert "the seed (default: the study's)" in text and "(default: 3)" not in text
    assert "folder (none: print only)" in text and "(default: None)" not in text
    assert "no output (default: False)" in text
    assert "not shown" in text and "==SUPPRESS==" not in text
    f = HelpWithDefaults("tool")
    bare = argparse.Action(["--bare"], "bare", default=1, help=None)
    assert f._get_help_string(bare) == " (default: %(default)s)"     # argparse's own, on an empty help
    assert f._get_help_string(argparse.Action(["--x"], "x", default=None, help=None)) == ""


def test_options_without_help():
    assert options_without_help(_parser()) == ["tool --bare", "tool path", "tool run --undocumented"]
    p = argparse.ArgumentParser(prog="p")
    p.add_argument("-n", "--number", help="a number")
    assert options_without_help(p) == []
    p.add_argument("-x", "--extra")
    assert options_without_help(p) == ["p -x/--extra"]
