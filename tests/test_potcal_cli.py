"""potcal/cli.py in-process (issue 38): each option check's message, the bond radii's range and its bound,
the files the bond table may not overwrite, the parameter file's bounds, and what each command hands the
model (units converted from the command line's mm, g, kPa, MPa and ms), with the model's functions replaced by
stand-ins that record their arguments (the model itself is tests/dem's)."""
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from dem.errors import ScenarioError
from potcal import cli


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, -math.inf])
def test_a_positive_option_refuses_what_is_not(value):
    with pytest.raises(ScenarioError) as exc:
        cli._require_positive("--mass-g", value)
    assert str(exc.value) == f"--mass-g: must be a positive number, got {value:g}"


def test_a_positive_option_takes_a_positive_number_and_none_where_allowed():
    cli._require_positive("--mass-g", 1e-300)
    cli._require_positive("--radius", None, allow_none=True)
    with pytest.raises(TypeError):
        cli._require_positive("--radius", None)


def _pot_args(**kw):
    args = dict(top_side_mm=40.0, bottom_side_mm=20.0, height_mm=45.0, mass_g=15.0, radius=None, n_particles=None,
                threads=1)
    args.update(kw)
    return SimpleNamespace(**args)


@pytest.mark.parametrize("kw, message", [
    (dict(top_side_mm=0.0), "--top-side-mm: must be a positive number, got 0"),
    (dict(bottom_side_mm=-2.0), "--bottom-side-mm: must be a positive number, got -2"),
    (dict(height_mm=math.nan), "--height-mm: must be a positive number, got nan"),
    (dict(mass_g=math.inf), "--mass-g: must be a positive number, got inf"),
    (dict(radius=0.0), "--radius: must be a positive number, got 0"),
    (dict(n_particles=0), "--n-particles: must be at least 1, got 0"),
    (dict(threads=0), "--threads: must be at least 1, got 0"),
])
def test_the_pots_options_are_checked(kw, message):
    with pytest.raises(ScenarioError) as exc:
        cli._check_pot_options(_pot_args(**kw))
    assert str(exc.value) == message


def test_the_pots_options_at_their_least():
    cli._check_pot_options(_pot_args(n_particles=1, threads=1, radius=1.3))
    cli._check_pot_options(_pot_args())


def _radii_args(lo=1.56, hi=2.60, step=0.13):
    return SimpleNamespace(min_mm=lo, max_mm=hi, step_mm=step)


def test_the_bond_radii_are_the_range_by_the_step():
    expected = [round(1.56 + 0.13 * k, 4) for k in range(9)]          # Table 3's 1.56 to 2.60 mm
    assert cli._bond_radii(_radii_args()).tolist() == expected
    assert cli._bond_radii(_radii_args(2.0, 2.0, 0.5)).tolist() == [2.0]    # one radius: min = max
    assert cli._bond_radii(_radii_args(1.0, 2.0, 0.3)).tolist() == [1.0, 1.3, 1.6, 1.9]
    # the bound: exactly MAX_BOND_RADII radii are built, one more is refused before any is
    assert cli.MAX_BOND_RADII == 10_000
    assert len(cli._bond_radii(_radii_args(1.0, 10_000.0, 1.0))) == 10_000
    with pytest.raises(ScenarioError) as exc:
        cli._bond_radii(_radii_args(1.0, 10_001.0, 1.0))
    assert str(exc.value) == "--step-mm: at most 10000 bond radii from --min-mm to --max-mm, got 1e+04 with 1"
    with pytest.raises(ScenarioError) as exc:
        cli._bond_radii(_radii_args(1.0, 2.0, 1e-6))
    assert str(exc.value) == "--step-mm: at most 10000 bond radii from --min-mm to --max-mm, got 1e+06 with 1e-06"


@pytest.mark.parametrize("args, message", [
    (_radii_args(2.0, 1.5), "--max-mm: must be at least --min-mm (2), got 1.5"),
    (_radii_args(lo=0.0), "--min-mm: must be a positive number, got 0"),
    (_radii_args(hi=-1.0), "--max-mm: must be a positive number, got -1"),
    (_radii_args(step=math.nan), "--step-mm: must be a positive number, got nan"),
])
def test_a_bad_range_of_bond_radii_is_refused(args, message):
    with pytest.raises(ScenarioError) as exc:
        cli._bond_radii(args)
    assert str(exc.value) == message


def test_the_bond_table_never_goes_over_the_pot(tmp_path):
    pot = tmp_path / "pot"
    pot.mkdir()
    for name in ("particles.csv", "pot.json"):
        (pot / name).write_text("x\n")
    (tmp_path / "link").symlink_to(pot)
    for output, plot, message in (
            (pot / "particles.csv", None, f"-o/--output: {pot / 'particles.csv'} is an input of the command (the pot); "
                                          "choose another file"),
            (tmp_path / "link" / "pot.json", None, f"-o/--output: {tmp_path / 'link' / 'pot.json'} is an input"),
            (tmp_path / "b.csv", pot / "pot.json", f"--plot: {pot / 'pot.json'} is an input of the command")):
        with pytest.raises(ScenarioError) as exc:
            cli._refuse_writing_over_the_pot(SimpleNamespace(pot=str(pot), output=str(output),
                                                             plot=None if plot is None else str(plot)))
        assert str(exc.value).startswith(message)
    cli._refuse_writing_over_the_pot(SimpleNamespace(pot=str(pot), output=str(pot / "bonds.csv"),
                                                     plot=str(pot / "bonds.png")))
    cli._refuse_writing_over_the_pot(SimpleNamespace(pot=str(pot), output=str(tmp_path / "b.csv"), plot=None))


def test_a_file_is_no_output_folder(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(ScenarioError) as exc:
        cli._refuse_file_as_folder(f, "-o/--outdir")
    assert str(exc.value) == f"-o/--outdir: {f} is a file; expected a folder (new or existing)"
    cli._refuse_file_as_folder(tmp_path, "-o/--outdir")
    cli._refuse_file_as_folder(tmp_path / "new", "-o/--outdir")


def test_the_parameter_file_is_bounded_before_the_model_reads_it(tmp_path):
    cli._check_parameter_file(tmp_path / "missing.yaml")          # the model names a missing file itself
    ok = tmp_path / "p.yaml"
    ok.write_text("bond_radius_mm: 1.8\n")
    cli._check_parameter_file(ok)
    zero = tmp_path / "z.yaml"
    zero.write_text("bond_radius_mm: 0100\n")
    with pytest.raises(ScenarioError) as exc:
        cli._check_parameter_file(zero)
    msg = str(exc.value)
    assert msg.startswith(f"--params: {zero}") and "key 'bond_radius_mm'" in msg and "config key" not in msg
    # a .json file is not read as YAML (a leading zero is JSON's syntax error, left to the model)
    js = tmp_path / "p.json"
    js.write_text('{"bond_radius_mm": 0100}')
    cli._check_parameter_file(js)
    deep = tmp_path / "d.JSON"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ScenarioError) as exc:
        cli._check_parameter_file(deep)
    assert str(exc.value) == (f"--params: {deep}: expected JSON nested less deep than Python's reader allows, "
                              "got 'too deep'")


def test_the_json_depth_check_leaves_syntax_to_the_model():
    cli._check_json_depth('{"a": [1, 2]}', "p.json")
    cli._check_json_depth("{not json", "p.json")
    from potcal.errors import InputError
    with pytest.raises(InputError, match="nested less deep"):
        cli._check_json_depth("[" * 100_000 + "]" * 100_000, "p.json")


def test_pot_hands_the_model_si_units(tmp_path, monkeypatch, capsys):
    import potcal.model.pot as pot
    seen = {}
    info = {"n_particles": 7, "radius_mm": 2.5, "seed": 3, "packing_fraction": 0.5, "fill_height_mm": 30.0,
            "particle_density_kg_m3": 900.0, "packing_seconds": 1.0, "other": "not printed"}

    def build_pot(outdir, **kw):
        seen.update(kw, outdir=outdir)
        return info

    monkeypatch.setattr(pot, "build_pot", build_pot)
    out = tmp_path / "p"
    assert cli.main(["pot", "-o", str(out), "--seed", "3", "--n-particles", "7", "--radius", "2.5", "--top-side-mm",
                     "50", "--bottom-side-mm", "30", "--height-mm", "60", "--mass-g", "12", "--threads", "2",
                     "--no-bulk-density"]) == 0
    assert seen["outdir"] == str(out) and seen["n_particles"] == 7 and seen["seed"] == 3 and seen["threads"] == 2
    assert seen["radius"] == pytest.approx(2.5e-3, rel=1e-12) and seen["mass"] == pytest.approx(0.012, rel=1e-12)
    assert seen["use_bulk_density"] is False
    f = seen["frustum"]
    assert (f.top_side, f.bottom_side, f.height) == pytest.approx((0.05, 0.03, 0.06), rel=1e-12)
    printed = json.loads(capsys.readouterr().out)
    assert printed == {k: v for k, v in info.items() if k != "other"}
    # the defaults: the paper's pot (40 and 20 mm sides, 45 mm high, 15 g), the radius left to the model
    from potcal.model.presets import PRESETS
    assert cli.main(["pot", "-o", str(out)]) == 0
    f = seen["frustum"]
    assert (f.top_side, f.bottom_side, f.height) == pytest.approx((0.04, 0.02, 0.045), rel=1e-12)
    assert seen["radius"] is None and seen["n_particles"] is None and seen["seed"] == 0 and seen["threads"] == 1
    assert seen["mass"] == pytest.approx(0.015, rel=1e-12)
    assert seen["use_bulk_density"] is PRESETS["study"]["use_bulk_density"]


def test_pot_refuses_a_file_as_folder_before_the_options(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    assert cli.main(["pot", "-o", str(f), "--mass-g", "0"]) == 2
    assert capsys.readouterr().err == f"error: -o/--outdir: {f} is a file; expected a folder (new or existing)\n"


def test_bonds_hands_the_model_the_radii_and_the_scale(tmp_path, monkeypatch, capsys):
    import potcal.model.pot as pot
    seen = {}
    monkeypatch.setattr(pot, "read_pot", lambda d: (np.zeros((2, 3)), 2.6e-3, {}))

    def table(x, radius, radii, scale):
        seen.update(radii=list(radii), scale=scale)
        return [{"bond_radius_mm": r, "n_bonds": int(10 * r)} for r in radii]

    monkeypatch.setattr(pot, "bond_count_table", table)
    monkeypatch.setattr(pot, "write_bond_table", lambda out, rows, plot=None: seen.update(out=out, plot=plot))
    args = ["bonds", "--pot", str(tmp_path), "-o", str(tmp_path / "b.csv"), "--min-mm", "1.5", "--max-mm", "2.0",
            "--step-mm", "0.25"]
    assert cli.main(args + ["--scale-bond-radius", "--plot", str(tmp_path / "b.png")]) == 0
    assert seen["radii"] == [1.5, 1.75, 2.0] and seen["scale"] == pytest.approx(2.6e-3 / pot.PAPER_RADIUS, rel=1e-12)
    assert seen["out"] == str(tmp_path / "b.csv") and seen["plot"] == str(tmp_path / "b.png")
    assert capsys.readouterr().out == "1.500 mm: 15 bonds\n1.750 mm: 17 bonds\n2.000 mm: 20 bonds\n"
    assert cli.main(args + ["--no-scale-bond-radius"]) == 0
    assert seen["scale"] == 1.0 and seen["plot"] is None


def test_sensor_hands_the_model_si_units(tmp_path, monkeypatch, capsys):
    import potcal.model.sensor as sensor
    seen = {}

    def read_sensor(run, scan_rate, phase, spec):
        seen.update(run=run, scan_rate=scan_rate, phase=phase, spec=spec)
        return SimpleNamespace(summary=lambda: {"peak_force_N": 1.5})

    monkeypatch.setattr(sensor, "read_sensor", read_sensor)
    assert cli.main(["sensor", str(tmp_path), "--scan-rate", "200", "--phase-ms", "2.5", "--saturation-mpa", "0.5",
                     "--threshold-kpa", "3", "--levels", "255"]) == 0
    assert seen["run"] == str(tmp_path) and seen["scan_rate"] == 200.0
    assert seen["phase"] == pytest.approx(2.5e-3, rel=1e-12)
    spec = seen["spec"]
    assert spec.noise_threshold == pytest.approx(3e3, rel=1e-12) and spec.saturation == pytest.approx(5e5, rel=1e-12)
    assert spec.levels == 255
    assert json.loads(capsys.readouterr().out) == {"peak_force_N": 1.5}
    # the defaults: 100 Hz from the release, the 5250's 0.179 MPa, no threshold, not quantised
    assert cli.main(["sensor", str(tmp_path)]) == 0
    spec = seen["spec"]
    assert seen["scan_rate"] == 100.0 and seen["phase"] == 0.0
    assert spec.saturation == pytest.approx(0.179e6, rel=1e-12) and spec.noise_threshold == 0.0 and spec.levels is None


def test_drop_checks_the_parameter_file_then_hands_over(tmp_path, monkeypatch, capsys):
    import potcal.model.drop as drop
    seen = []
    monkeypatch.setattr(drop, "run_drop_cli", lambda args: seen.append(args))
    params = tmp_path / "p.yaml"
    params.write_text("bond_radius_mm: 1.8\n")
    argv = ["drop", "--pot", str(tmp_path), "--params", str(params), "--drop-height-mm", "50", "-o", str(tmp_path / "d")]
    assert cli.main(argv) == 0
    assert len(seen) == 1 and seen[0].params == str(params) and seen[0].drop_height_mm == 50.0
    params.write_text("bond_radius_mm: 0100\n")
    assert cli.main(argv) == 2 and len(seen) == 1
    assert capsys.readouterr().err.startswith(f"error: --params: {params}")


def test_synthesize_is_handed_its_own_arguments(monkeypatch):
    import potcal.synthesize as synthesize
    seen = []
    monkeypatch.setattr(synthesize, "main", lambda argv: seen.append(argv) or 7)
    assert cli.main(["synthesize", "--seed", "3", "-o", "x"]) == 7
    assert seen == [["--seed", "3", "-o", "x"]]


def test_the_bond_radii_are_kept_to_a_tenth_of_a_micrometre():
    # 1.0, 1.123456 and 1.246912 mm: kept to 4 decimals of a mm
    assert cli._bond_radii(_radii_args(1.0, 1.3, 0.123456)).tolist() == [1.0, 1.1235, 1.2469]


def test_every_command_is_listed_with_its_help():
    import argparse
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert [c.dest for c in sub._choices_actions] == ["pot", "bonds", "drop", "sensor", "synthesize"]
    assert all(c.help and c.help.strip() for c in sub._choices_actions)
    text = parser.format_help()
    for c in sub._choices_actions:
        assert " ".join(c.help.split()[:3]) in " ".join(text.split())
