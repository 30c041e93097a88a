"""The command lines: --version, and help text with the default of every option (issue 16)."""
import argparse
import subprocess
import sys

import pytest

from dem.cli_help import HelpWithDefaults, options_without_help


def parsers():
    from dem.__main__ import build_parser as dem_parser
    from potcal.cli import build_parser as potcal_parser
    return {"potcal": potcal_parser(), "dem": dem_parser()}


def every_parser(p, prefix=""):
    yield f"{prefix}{p.prog}", p
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            for sub in a.choices.values():
                yield from every_parser(sub)


@pytest.mark.parametrize("name", ["potcal", "dem"])
def test_every_option_has_help_and_says_its_default(name):
    parser = parsers()[name]
    assert options_without_help(parser) == []
    for prog, p in every_parser(parser):
        fmt = HelpWithDefaults(prog)
        for a in p._actions:
            if not a.option_strings or isinstance(a, (argparse._HelpAction, argparse._VersionAction)):
                continue
            if a.required:
                continue
            assert "default" in fmt._get_help_string(a), f"{prog} {a.option_strings[0]}: the default is not said"
        p.format_help()       # renders (a stray % in a help text would raise here)


def test_help_with_defaults_leaves_none_and_stated_defaults_alone():
    p = argparse.ArgumentParser(formatter_class=HelpWithDefaults)
    p.add_argument("--a", type=float, default=2.5, help="a length, mm")
    p.add_argument("--b", default=None, help="a file (default: none)")
    p.add_argument("--c", default=None, help="a plot")
    text = " ".join(p.format_help().split())
    assert "a length, mm (default: 2.5)" in text and "a file (default: none)" in text
    assert "(default: None)" not in text


@pytest.mark.parametrize("module, prog", [("potcal", "potcal"), ("dem", "dem")])
def test_version(module, prog):
    out = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.startswith(f"{prog} ")


@pytest.mark.parametrize("argv", [
    ["potcal", "pot", "-o", "{f}"],
    ["potcal", "drop", "--pot", "nowhere", "--params", "nowhere.yaml", "--drop-height-mm", "350", "-o", "{f}"],
    ["dem", "run", "examples/sphere_on_plate.yaml", "-o", "{f}"],
])
def test_an_output_folder_that_is_a_file_is_refused_first(tmp_path, argv):
    """`-o` naming an existing file: refused with a message before any work (it used to fail after the
    whole run with FileExistsError)."""
    from support import ROOT
    f = tmp_path / "afile"
    f.write_text("keep me\n")
    cmd = [sys.executable, "-m", argv[0], *[a.format(f=f) for a in argv[1:]]]
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode != 0
    assert f"{f} is a file; expected a folder" in out.stderr and "Traceback" not in out.stderr
    assert f.read_text() == "keep me\n"
