"""How much a calibrated parameter set's drops move from one packing to another (issue 13).

    .venv/bin/python benchmarks/seed_spread.py --params FILE [--params FILE ...] [--seeds 1 2 3]
        [--heights 350 50] [--workdir DIR] [--json FILE]

A calibration (``bond_yield_calibration.py``, ``three_parameter_calibration.py``) fits one packing, seed 1.
This packs the paper's pot at each of --seeds (the bulk density, the EDEM-like conventions of
config/edem_like.yaml) and drops each --params file (paper units, e.g. a calibration's
``solution_parameters``) at each of --heights, two drops at a time.  Prints the stored peak force and the
restitution per seed, their mean and sample standard deviation over the seeds, and the coefficient of
variation, and writes them to --json (default benchmarks/results/seed_spread.json).  Packings and drops
already in --workdir are reused.
"""
import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from bond_yield_calibration import EDEM_LIKE, pack_edem_like_pot

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--params", nargs="+", required=True, action="extend",
                    help="parameter files (paper units; a JSON object, or a calibration's JSON with "
                         "solution_parameters)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--heights", type=float, nargs="+", default=[350.0, 50.0], help="drop heights, mm")
    ap.add_argument("--workdir", default="/tmp/seed_spread")
    ap.add_argument("--json", default=str(ROOT / "benchmarks/results/seed_spread.json"))
    a = ap.parse_args()
    work = Path(a.workdir)
    work.mkdir(parents=True, exist_ok=True)
    py = sys.executable

    def pot(seed):
        return pack_edem_like_pot(work / f"pot_seed{seed}", seed)

    sets = []
    for i, f in enumerate(a.params):
        p = json.loads(Path(f).read_text())
        p = p.get("solution_parameters", p)
        pfile = work / f"params_{i}.json"
        pfile.write_text(json.dumps(p))
        sets.append((Path(f).name, pfile, p))

    with ThreadPoolExecutor(2) as ex:
        pots = dict(zip(a.seeds, ex.map(pot, a.seeds)))

    def drop(job):
        i, seed, h = job
        out = work / f"params_{i}_seed{seed}_{h:g}mm"
        if not (out / "summary.json").exists():
            subprocess.run([py, "-m", "potcal", "drop", "--pot", str(pots[seed]), "--params", str(sets[i][1]),
                            "--drop-height-mm", f"{h:g}", "-o", str(out), "--threads", "1"] + EDEM_LIKE,
                           check=True, stdout=subprocess.DEVNULL)
        s = json.loads((out / "summary.json").read_text())
        return {"seed": seed, "drop_height_mm": h, "stored_N": s["peak_force_stored_N"],
                "restitution": s["restitution"], "bonds_formed": s["bonds_formed"], "bonds_broken": s["bonds_broken"]}

    jobs = [(i, seed, h) for i in range(len(sets)) for h in a.heights for seed in a.seeds]
    with ThreadPoolExecutor(2) as ex:
        rows = list(ex.map(drop, jobs))
    res = []
    for i, (name, _, params) in enumerate(sets):
        print(name)
        for h in a.heights:
            r = [row for (j, _, hh), row in zip(jobs, rows) if j == i and hh == h]
            summary = {}
            for key in ("stored_N", "restitution"):
                v = np.array([x[key] for x in r if x[key] is not None], float)
                sd = float(v.std(ddof=1)) if v.size > 1 else None
                summary[key] = {"mean": float(v.mean()), "sd": sd,
                                "cv": None if sd is None else sd / float(v.mean())}
            print(f"  {h:5g} mm  " + "  ".join(f"seed {x['seed']}: {x['stored_N']:.3f} N, e {x['restitution']}"
                                              for x in r)
                  + f"  -> force cv {summary['stored_N']['cv']}, restitution sd {summary['restitution']['sd']}")
            res.append({"parameters_from": name, "parameters": params, "drop_height_mm": h, "drops": r,
                        **summary})
    Path(a.json).write_text(json.dumps({"conventions": "edem-like", "seeds": a.seeds, "results": res},
                                       indent=1) + "\n")
    print("wrote", a.json)


if __name__ == "__main__":
    main()
