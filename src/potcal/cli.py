"""The pot experiment's command line: ``potcal pot|bonds|drop|sensor|synthesize ...`` (also
``python -m potcal``; ``potcal CMD --help``).  The generic engine's own command is ``python -m dem run``."""
from __future__ import annotations

import argparse
import json
import sys

from dem.cli_help import HelpWithDefaults
from dem.errors import exit_code

from . import __version__


def _refuse_file_as_folder(path, option):
    from pathlib import Path
    from dem.errors import ScenarioError
    if Path(path).exists() and not Path(path).is_dir():
        raise ScenarioError(f"{option}: {path} is a file; expected a folder (new or existing)")


def _require_positive(option, value, allow_none=False):
    """A finite number > 0 for ``option`` (None allowed where ``allow_none``), else a ScenarioError naming it."""
    import math
    from dem.errors import ScenarioError
    if value is None and allow_none:
        return
    if not (math.isfinite(value) and value > 0):
        raise ScenarioError(f"{option}: must be a positive number, got {value:g}")


MAX_BOND_RADII = 10_000       # rows of the bond table (the default range has 9)


def _check_pot_options(args):
    """The pot's shape and counts, checked here before the model builds anything (issue 39)."""
    from dem.errors import ScenarioError
    for option in ("top_side_mm", "bottom_side_mm", "height_mm", "mass_g"):
        _require_positive("--" + option.replace("_", "-"), getattr(args, option))
    _require_positive("--radius", args.radius, allow_none=True)
    if args.n_particles is not None and args.n_particles < 1:
        raise ScenarioError(f"--n-particles: must be at least 1, got {args.n_particles}")
    if args.threads < 1:
        raise ScenarioError(f"--threads: must be at least 1, got {args.threads}")


def _bond_radii(args):
    """The bond radii of ``potcal bonds`` (mm): --min-mm to --max-mm by --step-mm, each checked and the
    count bounded before the range is built."""
    import numpy as np
    from dem.errors import ScenarioError
    for option in ("min_mm", "max_mm", "step_mm"):
        _require_positive("--" + option.replace("_", "-"), getattr(args, option))
    if args.max_mm < args.min_mm:
        raise ScenarioError(f"--max-mm: must be at least --min-mm ({args.min_mm:g}), got {args.max_mm:g}")
    if (args.max_mm - args.min_mm) / args.step_mm + 1 > MAX_BOND_RADII:
        raise ScenarioError(f"--step-mm: at most {MAX_BOND_RADII} bond radii from --min-mm to --max-mm, got "
                            f"{(args.max_mm - args.min_mm) / args.step_mm + 1:.3g} with {args.step_mm:g}")
    return np.round(np.arange(args.min_mm, args.max_mm + 1e-9, args.step_mm), 4)


def _refuse_writing_over_the_pot(args):
    """The bond table and its plot go beside or away from the pot, never over its particles.csv or pot.json."""
    from pathlib import Path
    from dem.errors import ScenarioError
    from .safe_paths import real
    inputs = {real(Path(args.pot) / name) for name in ("particles.csv", "pot.json")}
    for option, path in (("-o/--output", args.output), ("--plot", args.plot)):
        if path is not None and real(path) in inputs:
            raise ScenarioError(f"{option}: {path} is an input of the command (the pot); choose another file")


def _check_parameter_file(path):
    """A drop's parameter file bounded before the model reads it: size, and for YAML the aliases, depth and
    leading-zero integers (potcal.bounded_yaml); an InputError's message becomes a ScenarioError's."""
    from pathlib import Path
    from dem.errors import ScenarioError
    from .bounded_yaml import check_yaml_text, read_text_bounded
    from .errors import InputError
    if not Path(path).is_file():
        return                        # the model names a missing file itself
    try:
        text = read_text_bounded(path, "parameter file")
        if Path(path).suffix.lower() != ".json":
            check_yaml_text(text, path)
        else:
            _check_json_depth(text, path)
    except InputError as exc:
        raise ScenarioError(f"--params: {str(exc).replace('config key', 'key', 1)}") from None


def _check_json_depth(text, path):
    """JSON that Python's recursive reader can take (a syntax error is left to the model, which names it)."""
    from .errors import InputError
    try:
        json.loads(text)
    except RecursionError:
        raise InputError(path, "JSON nested less deep than Python's reader allows", got="too deep") from None
    except ValueError:
        pass


def _cmd_pot(args):
    from .model.pot import build_pot
    _refuse_file_as_folder(args.outdir, "-o/--outdir")
    _check_pot_options(args)
    from .model.pot import Frustum
    frustum = Frustum(top_side=args.top_side_mm * 1e-3, bottom_side=args.bottom_side_mm * 1e-3,
                      height=args.height_mm * 1e-3)
    info = build_pot(args.outdir, n_particles=args.n_particles,
                     radius=None if args.radius is None else args.radius * 1e-3, seed=args.seed,
                     mass=args.mass_g * 1e-3, use_bulk_density=args.bulk_density, threads=args.threads,
                     frustum=frustum)
    print(json.dumps({k: info[k] for k in ("n_particles", "radius_mm", "seed", "packing_fraction",
                                           "fill_height_mm", "particle_density_kg_m3", "packing_seconds")}))


def _cmd_bonds(args):
    from .model.pot import PAPER_RADIUS, bond_count_table, read_pot, write_bond_table
    radii = _bond_radii(args)
    _refuse_writing_over_the_pot(args)
    x, radius, _ = read_pot(args.pot)
    # coarse pots: the paper's bond radii scaled by sphere radius / 1.3 mm (as drop --scale-bond-radius does)
    rows = bond_count_table(x, radius, radii, scale=radius / PAPER_RADIUS if args.scale_bond_radius else 1.0)
    write_bond_table(args.output, rows, plot=args.plot)
    for r in rows:
        print(f"{r['bond_radius_mm']:.3f} mm: {r['n_bonds']} bonds")


def _cmd_sensor(args):
    from .model.sensor import SensorSpec, read_sensor
    spec = SensorSpec(noise_threshold=args.threshold_kpa * 1e3, saturation=args.saturation_mpa * 1e6,
                      levels=args.levels)
    r = read_sensor(args.run, scan_rate=args.scan_rate, phase=args.phase_ms * 1e-3, spec=spec)
    print(json.dumps(r.summary()))


def _cmd_drop(args):
    from .model.drop import run_drop_cli
    _check_parameter_file(args.params)
    run_drop_cli(args)


def build_parser() -> argparse.ArgumentParser:
    from .model.presets import PRESETS

    fmt = HelpWithDefaults
    parser = argparse.ArgumentParser(prog="potcal", description="The plug-seedling pot on the DEM engine: "
                                     "packing, bonds, drop test, virtual sensor, planted-effect sheets",
                                     formatter_class=fmt)
    parser.add_argument("--version", action="version", version=f"potcal {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    pot = sub.add_parser("pot", help="pack a pot (gravity deposition into the frustum; the paper's by default)",
                         formatter_class=fmt,
                         description="Pack the pot: spheres deposited into the frustum under gravity, pressed and "
                                     "tapped until the deposit fits below the rim (docs/dem.md).")
    pot.add_argument("-o", "--outdir", required=True, help="output folder (particles.csv, pot.json)")
    pot.add_argument("--seed", type=int, default=0, help="packing seed (one replicate pot per seed)")
    pot.add_argument("--n-particles", type=int, default=None,
                     help="spheres in the pot (default: as many as fill the frustum at the paper's solid "
                          "fraction of 0.567: 2587 of 1.3 mm in the paper's pot)")
    pot.add_argument("--radius", type=float, default=None,
                     help="sphere radius in mm (default: 1.3 mm; with --n-particles, the radius that fills "
                          "the pot with them, 1.3 mm for 2587 in the paper's pot)")
    pot.add_argument("--top-side-mm", type=float, default=40.0, help="side of the pot's square top, mm")
    pot.add_argument("--bottom-side-mm", type=float, default=20.0, help="side of the pot's square bottom, mm")
    pot.add_argument("--height-mm", type=float, default=45.0, help="height of the pot, mm")
    pot.add_argument("--mass-g", type=float, default=15.0, help="measured pot mass in g")
    pot.add_argument("--bulk-density", action=argparse.BooleanOptionalAction,
                     default=PRESETS["study"]["use_bulk_density"],
                     help="use the bulk density (mass / pot volume) as particle density, as the study does; "
                          "--no-bulk-density: the pot's mass over the spheres' volume (the touching-sphere pot's)")
    pot.add_argument("--threads", type=int, default=1, help="threads of the packing run")

    bonds = sub.add_parser("bonds", help="bond count against bond radius for a packed pot", formatter_class=fmt,
                           description="Count the bonds a packed pot forms at each bond radius (2 R_B rule).")
    bonds.add_argument("--pot", required=True, help="pot folder from `potcal pot`")
    bonds.add_argument("-o", "--output", required=True, help="CSV file")
    bonds.add_argument("--plot", default=None, help="PNG file for a plot (default: no plot)")
    bonds.add_argument("--min-mm", type=float, default=1.56, help="smallest bond radius, mm (Table 3's low level)")
    bonds.add_argument("--max-mm", type=float, default=2.60, help="largest bond radius, mm (Table 3's high level)")
    bonds.add_argument("--step-mm", type=float, default=0.13, help="bond radius step, mm")
    bonds.add_argument("--scale-bond-radius", action=argparse.BooleanOptionalAction,
                       default=PRESETS["study"]["scale_bond_radius"],
                       help="scale the bond radii by the pot's sphere radius / 1.3 mm, for a coarse pot, as "
                            "`potcal drop --scale-bond-radius` does (default: off, as the study)")

    from .model.drop import add_drop_arguments
    drop = sub.add_parser("drop", help="drop a packed pot onto the steel plate", formatter_class=fmt,
                          description="Drop a packed pot onto the steel plate and write its force history, "
                                      "plate contacts and summary (peak force, rebound).")
    add_drop_arguments(drop)

    sensor = sub.add_parser("sensor", help="what the Tekscan 5250 would read from a stored drop", formatter_class=fmt,
                            description="Read a stored drop's plate contacts as the pressure mat would.")
    sensor.add_argument("run", help="drop output folder (plate_contacts.npz) or an npz file")
    sensor.add_argument("--scan-rate", type=float, default=100.0, help="frames per second, Hz")
    sensor.add_argument("--phase-ms", type=float, default=0.0, help="time of the first frame after the release, ms")
    sensor.add_argument("--saturation-mpa", type=float, default=0.179,
                        help="pressure at which a sensel clips, MPa (the 5250 at its nominal sensitivity)")
    sensor.add_argument("--threshold-kpa", type=float, default=0.0, help="noise threshold, kPa")
    sensor.add_argument("--levels", type=int, default=None,
                        help="quantisation steps, e.g. 255 for 8 bits (default: not quantised)")

    sub.add_parser("synthesize", add_help=False,
                   help="planted-effect measurement sheets for the discrepancy stage (--help for its options)")
    return parser


def main(argv=None):
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "synthesize":
        from .synthesize import main as synthesize_main
        return synthesize_main(argv[1:])
    args = parser.parse_args(argv)
    return exit_code({"pot": _cmd_pot, "bonds": _cmd_bonds, "drop": _cmd_drop, "sensor": _cmd_sensor}[args.command],
                     args)


if __name__ == "__main__":
    sys.exit(main())
