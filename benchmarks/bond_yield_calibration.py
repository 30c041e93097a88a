"""Bonds that yield in compression, calibrated to the two numbers measured at 350 mm: the pot's impact force
and its rebound (issue 13).

    .venv/bin/python benchmarks/bond_yield_calibration.py [--pot DIR] [--workdir DIR] [--iterations 4]
        [--start SIGMA_PA:X9 ...] [--bond-radius-mm 1.805] [--plate-yield-MPa 0.1] [--json FILE]

(``--iterations 0`` drops the start points only: a scan at another bond radius, for instance.)

The EDEM-like pot (config/edem_like.yaml's conventions: bonds below a centre distance of 5.12 mm, no Hertz
between bonded spheres, the stored peak on the 1e-4 s save grid; the seed-1 packing with the bulk density;
the bond radius X11 of the EDEM-like study's optimum, the rest at the paper's optimum; a pot-plate contact
that yields at --plate-yield-MPa, 0.1 MPa, which takes the 0.1 ms first-touch spike away, so that the
force is the body's pulse however it is read: with an elastic plate contact, the save grid catches the
spike at some heights and drops only) gets two free
parameters: the bonds' compressive strength sigma_y (``bond_compressive_strength_MPa``, config
``dem.bond_compressive_strength_MPa``) and their stiffness X9.  The targets are the pot's mean impact force
at 350 mm (impacts.csv) and its mean pot-on-steel restitution (bounce.csv, dropped from 350 mm); the other
heights are not used, so that they can judge the result (``peak_reading_by_height.py --params``).

The search is Newton's in log space.  ln F and ln e are fitted as planes in (ln sigma_y, ln X9) (or ln u with
``--first u``: the bonds' unloading stiffness ratio instead, sigma_y off) through the
three drops nearest (in that space) to the last solution; the planes are solved for the targets; the
solution is dropped, beside a second point 10 % higher in the first parameter that keeps the planes local (two drops at
a time, one per core).  Where the two planes are nearly parallel (the two parameters move the force and the
rebound together), Newton's step leaves the region (a factor over --trust in a parameter): the search then
goes to the nearest point of the target restitution, and reports the force there and its distance from the
target.  It stops when the solution's drop is within --tol-force of the force (relative) and
--tol-restitution of the restitution, when the rebound is met with the force out of reach, or after
--iterations.  Drops already in --workdir are reused; every
drop is written to benchmarks/results/bond_yield_calibration.json with the targets and the solution.
"""
import argparse
import json
import math
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from potcal.model.drop import PAPER_OPTIMUM
from potcal.properties import derive_all
from potcal.sheets import read_raw_dir

ROOT = Path(__file__).resolve().parents[1]
EDEM_LIKE = ["--model", "edem_like", "--bond-formation-distance-mm", "5.12"]   # the distance of its study
HEIGHT_MM = 350


def pack_edem_like_pot(out, seed=1):
    """The paper's pot packed at ``seed`` with the bulk density into folder ``out``, unless it is there."""
    out = Path(out)
    if not (out / "pot.json").exists():
        subprocess.run([sys.executable, "-m", "potcal", "pot", "--seed", str(seed), "-o", str(out), "--bulk-density"],
                       check=True, stdout=subprocess.DEVNULL)
    return out


def targets(raw):
    """(force N, restitution) measured on the pot at 350 mm, and their 95 % half-widths."""
    _, rec = derive_all(read_raw_dir(raw), target_drop_height_mm=HEIGHT_MM)
    f, e = rec["target"], rec["restitution"]["pot_steel"]
    return f["impact_force_N"], f["ci_half_width_N"], e["mean"], e["ci_half_width"]


def planes(points, around, first="sigma_y_Pa"):
    """ln F and ln e fitted as planes in (ln first, ln X9; first: sigma_y or u) through the three drops
    nearest to ``around`` (log space): (coefficients of ln F, of ln e, the drops used), or None if they do not span a plane."""
    x = np.log([[p[first], p["X9"]] for p in points])
    near = np.argsort(np.linalg.norm(x - np.log(around), axis=1))[:3]
    a = np.column_stack([np.ones(3), x[near]])
    if abs(np.linalg.det(a)) < 1e-9:
        return None
    cf = np.linalg.solve(a, np.log([points[i]["stored_N"] for i in near]))
    ce = np.linalg.solve(a, np.log([points[i]["restitution"] for i in near]))
    return cf, ce, [int(i) for i in near]


def next_point(cf, ce, f_target, e_target, around, trust):
    """Newton's step on the planes towards both targets, when it stays within a factor ``trust`` of
    ``around`` in each parameter; otherwise the nearest point (log space) on the planes' line of the target
    restitution (the force is then out of reach on these planes).  Returns (first, X9, kind, sine of the
    angle between the two planes' gradients, the factors Newton's step would change the two by)."""
    x0 = np.log(around)
    gf, ge = cf[1:], ce[1:]
    sine = float(abs(gf[0] * ge[1] - gf[1] * ge[0]) / (np.linalg.norm(gf) * np.linalg.norm(ge)))
    rf = math.log(f_target) - (cf[0] + gf @ x0)
    re = math.log(e_target) - (ce[0] + ge @ x0)
    try:
        step = np.linalg.solve(np.array([gf, ge]), np.array([rf, re]))
    except np.linalg.LinAlgError:
        step = None
    newton = None if step is None else [float(v) for v in np.exp(step)]
    if step is not None and np.all(np.abs(step) <= math.log(trust)):
        kind = "both targets"
    else:
        step = ge * re / (ge @ ge)
        kind = "restitution only"
    x = np.exp(x0 + step)
    return float(x[0]), float(x[1]), kind, sine, newton


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pot", help="packed pot folder (default: pack the paper's pot, seed 1, bulk density)")
    ap.add_argument("--workdir", default="/tmp/bond_yield_calibration", help="where the drops go")
    ap.add_argument("--raw", default=str(ROOT / "data/raw"), help="measurement sheets")
    ap.add_argument("--start", nargs="+",
                    help="three or more start points FIRST:X9[MN/m^3] (default: 100:0.464 50:0.464 100:1.2 for "
                         "sigma_y in Pa, 10:0.464 20:0.464 10:1.2 for u)")
    ap.add_argument("--first", choices=["sigma_y", "u"], default="sigma_y",
                    help="the first free parameter: the bonds' compressive strength sigma_y [Pa] (the default), "
                         "or their unloading stiffness ratio u (hysteresis, bond_unloading_stiffness_ratio; "
                         "sigma_y then off)")
    ap.add_argument("--bond-radius-mm", type=float, default=1.805, help="X11, held fixed")
    ap.add_argument("--plate-yield-MPa", type=float, default=0.1,
                    help="Thornton's limiting pressure of the pot-plate contact (0: elastic); the default "
                         "0.1 MPa takes away the first-touch spike, so that every reading is the body's pulse")
    ap.add_argument("--iterations", type=int, default=4)
    ap.add_argument("--trust", type=float, default=3.0,
                    help="largest factor a Newton step may change a parameter by")
    ap.add_argument("--json", help="output file (default: benchmarks/results/bond_yield_calibration.json, "
                                   "_elastic_plate.json with --plate-yield-MPa 0, bond_hysteresis_calibration"
                                   ".json with --first u; in --workdir for another --pot or --raw)")
    ap.add_argument("--tol-force", type=float, default=0.02, help="relative")
    ap.add_argument("--tol-restitution", type=float, default=0.01, help="absolute")
    a = ap.parse_args()
    work = Path(a.workdir)
    work.mkdir(parents=True, exist_ok=True)
    py = sys.executable
    pot = a.pot or pack_edem_like_pot(work / "pot")
    f_t, f_hw, e_t, e_hw = targets(a.raw)
    print(f"targets at {HEIGHT_MM} mm: force {f_t:.3f} N (+-{f_hw:.3f}), restitution {e_t:.3f} (+-{e_hw:.3f})")

    fixed = dict(PAPER_OPTIMUM, bond_radius_mm=a.bond_radius_mm)
    if a.plate_yield_MPa > 0:
        fixed["yield_pressure_pot_steel_MPa"] = a.plate_yield_MPa

    first = "sigma_y_Pa" if a.first == "sigma_y" else "u"

    def drop(value, x9):
        name = (f"sy{value:.6g}Pa" if a.first == "sigma_y" else f"u{value:.6g}") + f"_X9_{x9:.6g}"
        out = work / name
        if not (out / "summary.json").exists():
            params = dict(fixed, bond_stiffness_MN_per_m3=x9)
            if a.first == "sigma_y":
                params["bond_compressive_strength_MPa"] = value * 1e-6
            else:
                params["bond_unloading_stiffness_ratio"] = value
            pfile = work / f"{name}.json"
            pfile.write_text(json.dumps(params))
            subprocess.run([py, "-m", "potcal", "drop", "--pot", str(pot), "--params", str(pfile),
                            "--drop-height-mm", str(HEIGHT_MM), "-o", str(out), "--threads", "1"] + EDEM_LIKE,
                           check=True, stdout=subprocess.DEVNULL)
        s = json.loads((out / "summary.json").read_text())
        row = {first: value, "X9": x9, "X11": a.bond_radius_mm, "instantaneous_N": s["peak_force_N"],
               "stored_N": s["peak_force_stored_N"], "restitution": s["restitution"], "steps": s["steps"],
               "wall_seconds": s["wall_seconds"], "drop": name}
        print(f"  {first} {value:8.4g}  X9 {x9:6.4g}  stored {row['stored_N']:6.3f} N  "
              f"instantaneous {row['instantaneous_N']:6.3f} N  e {row['restitution']}", flush=True)
        return row

    def drops(pairs):
        with ThreadPoolExecutor(2) as ex:
            return list(ex.map(lambda p: drop(*p), pairs))

    if a.start is None:
        a.start = ["100:0.464", "50:0.464", "100:1.2"] if a.first == "sigma_y" else ["10:0.464", "20:0.464", "10:1.2"]
    start = [tuple(float(v) for v in s.split(":")) for s in a.start]
    points = drops(start)
    around = start[0]
    solution, history = None, []
    status = "not converged" if a.iterations else "start points only"
    for it in range(a.iterations):
        fit = planes([p for p in points if p["restitution"]], around, first)
        if fit is None:
            status = "the start points do not span a plane"
            break
        cf, ce, near = fit
        value, x9, kind, sine, newton = next_point(cf, ce, f_t, e_t, around, a.trust)
        print(f"iteration {it + 1}: planes through {near} (sine of their gradients' angle {sine:.3f}; "
              f"d ln F / d ln ({a.first}, X9) = {cf[1]:.3f}, {cf[2]:.3f}; d ln e = {ce[1]:.3f}, {ce[2]:.3f}) "
              f"-> {kind}: {first} {value:.4g}, X9 {x9:.4g} MN/m^3", flush=True)
        value, x9 = float(f"{value:.4g}"), float(f"{x9:.4g}")
        new = drops([(value, x9), (float(f"{1.1 * value:.4g}"), x9)])
        points += new
        solution, around = new[0], (value, x9)
        history.append({"iteration": it + 1, "planes_through": near, "dlnF_dln_first_X9": cf[1:].tolist(),
                        "dlne_dln_first_X9": ce[1:].tolist(), "first": first, "gradient_sine": sine, "step": kind,
                        "newton_factors": newton,
                        "dropped": new[0]})
        e_ok = solution["restitution"] and abs(solution["restitution"] - e_t) < a.tol_restitution
        f_ok = abs(solution["stored_N"] / f_t - 1) < a.tol_force
        if e_ok and f_ok:
            status = "calibrated"
            break
        if e_ok and kind == "restitution only":
            status = (f"force out of reach: {solution['stored_N']:.3f} N at the measured restitution, "
                      f"{100 * (solution['stored_N'] / f_t - 1):+.1f} % from the target (Newton's step for "
                      f"both would change the two parameters by the factors {newton})")
            break
    res = {"targets": {"force_N": f_t, "force_ci_half_width_N": f_hw, "restitution": e_t,
                       "restitution_ci_half_width": e_hw, "drop_height_mm": HEIGHT_MM},
           "fixed": fixed, "conventions": "edem-like",
           "pot": str(pot), "drops": points, "iterations": history, "status": status,
           "solution": solution,
           "solution_parameters": None if solution is None else dict(
               fixed, bond_stiffness_MN_per_m3=solution["X9"],
               **({"bond_compressive_strength_MPa": solution["sigma_y_Pa"] * 1e-6} if a.first == "sigma_y"
                  else {"bond_unloading_stiffness_ratio": solution["u"]}))}
    stem = "bond_yield_calibration" if a.first == "sigma_y" else "bond_hysteresis_calibration"
    name = stem + ("" if a.plate_yield_MPa > 0 else "_elastic_plate") + ".json"
    shipped = a.pot is None and Path(a.raw).resolve() == (ROOT / "data/raw").resolve()
    # the repository's record is of the paper's pot and sheets; another pot's or sheets' goes to the workdir
    dest = Path(a.json) if a.json else (ROOT / "benchmarks/results" / name if shipped else work / name)
    dest.write_text(json.dumps(res, indent=1) + "\n")
    print(status, "; wrote", dest)


if __name__ == "__main__":
    main()
