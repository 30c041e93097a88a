"""The engine's command line: ``python -m dem run SCENARIO -o OUTDIR`` (``python -m dem run --help``).

The pot experiment's commands (pot, bonds, drop, sensor, synthesize) are ``potcal``'s."""
from __future__ import annotations

import argparse
import json
import sys

from . import __version__
from .cli_help import HelpWithDefaults
from .errors import exit_code


def _cmd_run(args):
    from .runner import run_scenario
    result = run_scenario(args.scenario, args.outdir, threads=args.threads, vtk=args.vtk)
    s = result.summary
    print(json.dumps({k: s[k] for k in ("steps", "time_step", "wall_seconds", "particle_steps_per_second",
                                        "bonds_formed", "bonds_broken")}))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m dem", description="Bonded-particle DEM engine",
                                     formatter_class=HelpWithDefaults)
    parser.add_argument("--version", action="version", version=f"dem {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario file", formatter_class=HelpWithDefaults,
                         description="Run a scenario file (its keys: docs/dem.md) and write its outputs to OUTDIR.")
    run.add_argument("scenario", help="scenario YAML file")
    run.add_argument("-o", "--outdir", required=True, help="output folder")
    run.add_argument("--threads", type=int, default=None, help="override the scenario's threads (default: its own, 1)")
    run.add_argument("--vtk", action="store_true",
                     help="also write a binary VTK frame at every output interval: OUTDIR/vtk/series.pvd "
                          "(particles, bonds, walls; physical time) for ParaView (default: off)")
    return parser


def main(argv=None):
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in ("pot", "bonds", "drop", "sensor", "synthesize"):
        print(f"error: '{argv[0]}' is the pot experiment's command: run `potcal {argv[0]}` "
              f"(or `python -m potcal {argv[0]}`)", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    return exit_code(_cmd_run, args)


if __name__ == "__main__":
    sys.exit(main())
