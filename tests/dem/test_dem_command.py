"""The engine's command line in-process (python -m dem, issue 38) and its numba-cache guard (dem/__init__.py):
a run prints its summary's figures and writes its outputs, the pot experiment's commands are sent to potcal,
bad input exits 2; the cache files of the package's kernels are dropped when any of its sources changed, and
only then."""
import hashlib
import json

import pytest
from dem_helpers import base_scenario

import dem
from dem import __main__ as dem_main


def test_run_prints_the_summary_and_writes_the_outputs(tmp_path, capsys):
    import yaml
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(base_scenario(duration=2e-6, output_interval=1e-6)))
    assert dem_main.main(["run", str(scenario), "-o", str(tmp_path / "out"), "--threads", "1"]) == 0
    printed = json.loads(capsys.readouterr().out)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert list(printed) == ["steps", "time_step", "wall_seconds", "particle_steps_per_second", "bonds_formed",
                             "bonds_broken"]
    assert printed == {k: summary[k] for k in printed} and printed["steps"] == 20
    assert not (tmp_path / "out" / "vtk").exists()


def test_bad_input_exits_2_with_one_line(tmp_path, capsys):
    scenario = tmp_path / "s.yaml"
    scenario.write_text("time_step: 1e-7\n")
    assert dem_main.main(["run", str(scenario), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err == f"error: {scenario} line 1: duration: missing required key\n"


@pytest.mark.parametrize("command", ["pot", "bonds", "drop", "sensor", "synthesize"])
def test_the_pot_experiments_commands_are_potcals(command, capsys):
    assert dem_main.main([command, "--help"]) == 2
    assert capsys.readouterr().err == (f"error: '{command}' is the pot experiment's command: run `potcal {command}` "
                                       f"(or `python -m potcal {command}`)\n")


def test_the_parser():
    from dem.cli_help import options_without_help
    p = dem_main.build_parser()
    assert p.prog == "python -m dem" and options_without_help(p) == []
    args = p.parse_args(["run", "s.yaml", "-o", "out"])
    assert (args.command, args.scenario, args.outdir, args.threads, args.vtk) == ("run", "s.yaml", "out", None, False)
    with pytest.raises(SystemExit):
        p.parse_args(["run", "s.yaml"])                   # -o is required
    with pytest.raises(SystemExit) as exc:
        p.parse_args(["--version"])
    assert exc.value.code == 0


def _sources_digest():
    from pathlib import Path
    here = Path(dem.__file__).resolve().parent
    digest = hashlib.sha1()
    for src in sorted(here.glob("*.py")):
        digest.update(src.name.encode())
        digest.update(src.read_bytes())
    return digest.hexdigest()


def test_a_stale_kernel_cache_is_dropped_and_a_current_one_kept(tmp_path, monkeypatch):
    import numba
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    sub = tmp_path / "sub"
    sub.mkdir()
    ours = [tmp_path / "contacts.pair_chunk-12.py311.nbi", sub / "bonds.bond_chunk-40.py311.1.nbc"]
    theirs = [tmp_path / "other_pkg.kernel-1.py311.nbi", tmp_path / "contacts.txt"]
    for f in ours + theirs:
        f.write_text("x")
    dem._drop_stale_numba_cache()                  # no stamp yet: stale
    assert [f.exists() for f in ours] == [False, False] and all(f.exists() for f in theirs)
    stamp = tmp_path / "dem_sources.sha1"
    assert stamp.read_text() == _sources_digest()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["contacts.txt", "dem_sources.sha1",
                                                                 "other_pkg.kernel-1.py311.nbi", "sub"])
    for f in ours:
        f.write_text("x")
    dem._drop_stale_numba_cache()                  # the sources as stamped: the cache is kept
    assert all(f.exists() for f in ours)
    stamp.write_text("an older digest")
    dem._drop_stale_numba_cache()
    assert not any(f.exists() for f in ours) and stamp.read_text() == _sources_digest()


def test_a_cache_folder_that_cannot_be_written_is_left_to_numba(tmp_path, monkeypatch):
    import numba
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(blocker / "cache"))    # under a file: cannot be made
    dem._drop_stale_numba_cache()
    assert blocker.read_text() == "x"


def test_run_hands_the_threads_and_the_frames_over(monkeypatch, capsys):
    import dem.runner as runner
    from types import SimpleNamespace
    seen = {}

    def run_scenario(scenario, outdir, threads=None, vtk=False):
        seen.update(scenario=scenario, outdir=outdir, threads=threads, vtk=vtk)
        return SimpleNamespace(summary={k: 1 for k in ("steps", "time_step", "wall_seconds",
                                                       "particle_steps_per_second", "bonds_formed", "bonds_broken")})

    monkeypatch.setattr(runner, "run_scenario", run_scenario)
    assert dem_main.main(["run", "s.yaml", "-o", "out", "--threads", "3", "--vtk"]) == 0
    assert seen == {"scenario": "s.yaml", "outdir": "out", "threads": 3, "vtk": True}
    assert dem_main.main(["run", "s.yaml", "-o", "out"]) == 0
    assert seen["threads"] is None and seen["vtk"] is False


def test_the_command_line_is_read_from_sys_argv(monkeypatch, capsys):
    import sys
    monkeypatch.setattr(sys, "argv", ["python -m dem", "pot"])
    assert dem_main.main() == 2
    assert "'pot' is the pot experiment's command" in capsys.readouterr().err


def test_a_command_is_required(capsys):
    with pytest.raises(SystemExit) as exc:
        dem_main.main([])
    assert exc.value.code == 2 and "required: command" in capsys.readouterr().err


def test_the_parsers_say_what_they_do_with_their_defaults():
    import argparse
    from dem.cli_help import HelpWithDefaults
    p = dem_main.build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    run = sub.choices["run"]
    assert p.formatter_class is HelpWithDefaults and run.formatter_class is HelpWithDefaults
    assert p.description and run.description and [c.help for c in sub._choices_actions if c.dest == "run"][0]
    assert "(default: off)" in " ".join(run.format_help().split())
    assert run.parse_args(["s.yaml", "-o", "out", "--threads", "2"]).threads == 2


def _fake_package(tmp_path, monkeypatch):
    """A package folder of two sources standing in for dem's (dem.__file__ pointed at it)."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    for name in ("contacts.py", "bonds.py"):
        (pkg / name).write_text(f"# {name}\n")
    monkeypatch.setattr(dem, "__file__", str(pkg / "__init__.py"))
    digest = hashlib.sha1()
    for name in ("bonds.py", "contacts.py"):
        digest.update(name.encode())
        digest.update((pkg / name).read_bytes())
    return pkg, digest.hexdigest()


def test_without_a_cache_dir_the_packages_own_pycache_is_guarded(tmp_path, monkeypatch):
    import numba
    pkg, digest = _fake_package(tmp_path, monkeypatch)
    monkeypatch.setattr(numba.config, "CACHE_DIR", "")
    monkeypatch.chdir(tmp_path)
    (pkg / "__pycache__").mkdir()
    stale = pkg / "__pycache__" / "contacts.pair_chunk-3.py311.nbi"
    stale.write_text("x")
    dem._drop_stale_numba_cache()
    assert (pkg / "__pycache__" / "dem_sources.sha1").read_text() == digest and not stale.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pkg"] and sorted(p.name for p in pkg.iterdir()) == [
        "__pycache__", "bonds.py", "contacts.py"]


def test_a_cache_dir_not_made_yet_is_made_with_its_parents(tmp_path, monkeypatch):
    import numba
    _, digest = _fake_package(tmp_path, monkeypatch)
    cache = tmp_path / "a" / "b" / "cache"
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(cache))
    dem._drop_stale_numba_cache()
    assert (cache / "dem_sources.sha1").read_text() == digest


def test_a_cache_file_gone_before_it_is_dropped_is_no_error(tmp_path, monkeypatch):
    import pathlib
    import numba
    _, digest = _fake_package(tmp_path, monkeypatch)
    cache = tmp_path / "cache"
    cache.mkdir()
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(cache))
    listed = pathlib.Path.rglob

    def rglob(self, pattern):      # another process removed this one between the listing and the unlink
        return list(listed(self, pattern)) + [self / f"bonds.bond_chunk-1.py311{pattern[1:]}"]

    monkeypatch.setattr(pathlib.Path, "rglob", rglob)
    dem._drop_stale_numba_cache()
    assert (cache / "dem_sources.sha1").read_text() == digest
