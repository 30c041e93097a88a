"""Command line: ``python -m dem run SCENARIO.yaml -o OUTDIR [--threads N]``."""
from __future__ import annotations

import argparse
import json
import sys

from .errors import BlowUpError, ScenarioError


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m dem", description="Bonded-particle DEM engine")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario file")
    run.add_argument("scenario", help="scenario YAML file")
    run.add_argument("-o", "--outdir", required=True, help="output folder")
    run.add_argument("--threads", type=int, default=None, help="override the scenario's threads")
    args = parser.parse_args(argv)
    from .runner import run_scenario
    try:
        result = run_scenario(args.scenario, args.outdir, threads=args.threads)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BlowUpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    s = result.summary
    print(json.dumps({k: s[k] for k in ("steps", "time_step", "wall_seconds", "particle_steps_per_second",
                                        "bonds_formed", "bonds_broken")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
