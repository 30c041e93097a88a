"""Hysteretic bonds with a compressive plateau, three parameters calibrated to three measured numbers: the
pot's impact force at 350 mm and at 50 mm, and its rebound at 350 mm (issue 13).

    .venv/bin/python benchmarks/three_parameter_calibration.py [--pot DIR] [--workdir DIR] [--iterations 6]
        [--start X9:SIGMA_PA:U ...] [--bond-radius-mm 1.805] [--plate-yield-MPa 0.1] [--json FILE]

The pot and conventions are those of ``bond_yield_calibration.py`` (the EDEM-like pot, the seed-1 packing
with the bulk density, X11 held, the rest at the paper's optimum, a pot-plate contact that yields at 0.1 MPa).
The free parameters are the bonds' loading stiffness X9 (``bond_stiffness_MN_per_m3``), their compressive
strength sigma_y (``bond_compressive_strength_MPa``, the plateau) and their unloading stiffness ratio u
(``bond_unloading_stiffness_ratio``, the hysteresis).  The targets are read from the sheets: the pot's mean
impact force at 350 mm and at 50 mm (impacts.csv) and its pot-on-steel restitution (bounce.csv, from 350 mm).
Two parameters fitted at 350 mm alone leave the force's growth with the height free, and it came out
F ~ v^0.98 against the measured v^0.53; the 50 mm force pins that growth.  150 and 250 mm are held out
(``peak_reading_by_height.py --params <solution> ...`` then ``heldout_heights.py``).

Each point is two drops, at 350 and 50 mm, one per core.  The search is Newton's in log space: ln F350,
ln e350 and ln F50 are fitted as affine functions of (ln X9, ln sigma_y, ln u) through four points near
the last solution (it and the three others nearest in that space that do not lie in a plane with it), and solved for the three targets; a step that would change a
parameter by more than a factor --trust is shortened to that factor (damped Newton).  When every such
four nearly lie in a plane, a point 10 % off the last solution across the nearest four's plane is dropped first.  It stops
when the solution is within --tol-force (relative) of both forces and --tol-restitution of the restitution,
or after --iterations.  Drops already in --workdir are reused; everything is written to
benchmarks/results/three_parameter_calibration.json.
"""
import argparse
import itertools
import json
import math
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from bond_yield_calibration import EDEM_LIKE, pack_edem_like_pot
from potcal.model.drop import PAPER_OPTIMUM
from potcal.properties import derive_all
from potcal.sheets import read_raw_dir

ROOT = Path(__file__).resolve().parents[1]
PARAMETERS = ("X9", "sigma_y_Pa", "u")
OUTPUTS = ("F350_N", "e350", "F50_N")
FLAT = 0.05  # smallest singular value over the largest of the four points' spread below which they are flat


def measured(raw):
    """The three targets and their 95 % half-widths, from the sheets."""
    sheets = read_raw_dir(raw)
    _, r350 = derive_all(sheets, target_drop_height_mm=350)
    _, r50 = derive_all(sheets, target_drop_height_mm=50)
    e = r350["restitution"]["pot_steel"]
    return ({"F350_N": r350["target"]["impact_force_N"], "e350": e["mean"], "F50_N": r50["target"]["impact_force_N"]},
            {"F350_N": r350["target"]["ci_half_width_N"], "e350": e["ci_half_width"],
             "F50_N": r50["target"]["ci_half_width_N"]})


def spread_flatness(xs):
    """The smallest singular value over the largest of the points' spread about their mean (0: they lie in
    a plane), and the unit direction in which they are flattest."""
    sv, vt = np.linalg.svd(xs - xs.mean(axis=0))[1:]
    return (float(sv[-1] / sv[0]) if sv[0] > 0 else 0.0), vt[-1]


def local_fit(points, around):
    """Affine fits of the log outputs in the log parameters through four points near ``around``: the nearest
    point and the three others, among the eight nearest, closest in sum (log space) of those whose spread is
    not flat.  Returns (4 x 3 coefficients, a row of ones' coefficient first, or None if every such choice is
    flat; indices of the points; the flatness of their spread; the unit direction in log space in which the
    nearest four are flattest)."""
    x = np.log([[p[k] for k in PARAMETERS] for p in points])
    dist = np.linalg.norm(x - np.log(around), axis=1)
    order = [int(i) for i in np.argsort(dist)]
    flatness, across = spread_flatness(x[order[:4]])
    best = None
    for rest in itertools.combinations(order[1:8], 3):
        near = [order[0], *rest]
        f = spread_flatness(x[near])[0]
        if f >= FLAT and (best is None or dist[near].sum() < dist[best].sum()):
            best, flatness = near, f
    if best is None:
        return None, order[:4], flatness, across
    a = np.column_stack([np.ones(4), x[best]])
    y = np.log([[points[i][k] for k in OUTPUTS] for i in best])
    return np.linalg.solve(a, y), best, flatness, across


def newton_step(coef, around, target, trust):
    """The step (log space) that solves the affine fits for the targets, shortened to a factor ``trust``:
    (new point, the unshortened factors, whether it was shortened)."""
    x0 = np.log(around)
    grad = coef[1:].T  # rows: outputs; columns: parameters
    resid = np.log([target[k] for k in OUTPUTS]) - (coef[0] + grad @ x0)
    step = np.linalg.solve(grad, resid)
    longest = float(np.max(np.abs(step)))
    shortened = longest > math.log(trust)
    factors = [float(v) for v in np.exp(step)]
    if shortened:
        step = step * math.log(trust) / longest
    return tuple(float(f"{v:.4g}") for v in np.exp(x0 + step)), factors, shortened


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pot", help="packed pot folder (default: pack the paper's pot, seed 1, bulk density)")
    ap.add_argument("--workdir", default="/tmp/three_parameter_calibration", help="where the drops go")
    ap.add_argument("--raw", default=str(ROOT / "data/raw"), help="measurement sheets")
    ap.add_argument("--start", nargs="+",
                    help="four or more start points X9[MN/m^3]:SIGMA_Y[Pa]:U (default: 1.34:200:15 1.8:200:15 "
                         "1.34:300:15 1.34:200:30)")
    ap.add_argument("--bond-radius-mm", type=float, default=1.805, help="X11, held fixed")
    ap.add_argument("--plate-yield-MPa", type=float, default=0.1,
                    help="Thornton's limiting pressure of the pot-plate contact (0: elastic)")
    ap.add_argument("--iterations", type=int, default=6)
    ap.add_argument("--trust", type=float, default=2.0, help="largest factor a step may change a parameter by")
    ap.add_argument("--tol-force", type=float, default=0.03, help="relative, for both forces")
    ap.add_argument("--tol-restitution", type=float, default=0.01, help="absolute")
    ap.add_argument("--json", default=str(ROOT / "benchmarks/results/three_parameter_calibration.json"))
    a = ap.parse_args()
    work = Path(a.workdir)
    work.mkdir(parents=True, exist_ok=True)
    py = sys.executable
    pot = a.pot or pack_edem_like_pot(work / "pot")
    target, half_width = measured(a.raw)
    print("targets:", {k: round(v, 3) for k, v in target.items()}, "95 % half-widths:",
          {k: round(v, 3) for k, v in half_width.items()})
    fixed = dict(PAPER_OPTIMUM, bond_radius_mm=a.bond_radius_mm)
    if a.plate_yield_MPa > 0:
        fixed["yield_pressure_pot_steel_MPa"] = a.plate_yield_MPa

    def parameters(x9, sigma_pa, u):
        return dict(fixed, bond_stiffness_MN_per_m3=x9, bond_compressive_strength_MPa=sigma_pa * 1e-6,
                    bond_unloading_stiffness_ratio=u)

    def drop(x9, sigma_pa, u, height_mm):
        name = f"X9_{x9:.6g}_sy{sigma_pa:.6g}Pa_u{u:.6g}"
        out = work / f"{name}_{height_mm}mm"
        if not (out / "summary.json").exists():
            pfile = work / f"{name}.json"
            pfile.write_text(json.dumps(parameters(x9, sigma_pa, u)))
            subprocess.run([py, "-m", "potcal", "drop", "--pot", str(pot), "--params", str(pfile),
                            "--drop-height-mm", str(height_mm), "-o", str(out), "--threads", "1"] + EDEM_LIKE,
                           check=True, stdout=subprocess.DEVNULL)
        return json.loads((out / "summary.json").read_text())

    def point(x9, sigma_pa, u):
        with ThreadPoolExecutor(2) as ex:
            s350, s50 = ex.map(lambda h: drop(x9, sigma_pa, u, h), (350, 50))
        row = {"X9": x9, "sigma_y_Pa": sigma_pa, "u": u, "F350_N": s350["peak_force_stored_N"],
               "e350": s350["restitution"], "F50_N": s50["peak_force_stored_N"], "e50": s50["restitution"],
               "steps_350": s350["steps"], "wall_seconds": s350["wall_seconds"] + s50["wall_seconds"]}
        print(f"  X9 {x9:6.4g}  sigma_y {sigma_pa:6.4g} Pa  u {u:6.4g}:  F350 {row['F350_N']:6.3f} N  "
              f"e350 {row['e350']}  F50 {row['F50_N']:6.3f} N", flush=True)
        return row

    def within(p):
        return (p["e350"] is not None and abs(p["e350"] - target["e350"]) < a.tol_restitution
                and abs(p["F350_N"] / target["F350_N"] - 1) < a.tol_force
                and abs(p["F50_N"] / target["F50_N"] - 1) < a.tol_force)

    starts = a.start or ["1.34:200:15", "1.8:200:15", "1.34:300:15", "1.34:200:30"]
    points = [point(*(float(v) for v in s.split(":"))) for s in starts]
    around = tuple(points[0][k] for k in PARAMETERS)
    history, solution, status = [], None, "not converged"
    for it in range(a.iterations):
        usable = [p for p in points if p["e350"]]
        coef, near, flatness, across = local_fit(usable, around)
        if coef is None:
            extra = tuple(float(f"{v:.4g}") for v in np.exp(np.log(around) + math.log(1.1) * across))
            print(f"iteration {it + 1}: the four nearest points are flat ({flatness:.3f}); dropping {extra}")
            points.append(point(*extra))
            coef, near, flatness, across = local_fit([p for p in points if p["e350"]], around)
            if coef is None:
                status = "the points do not span the parameter space"
                break
        new, factors, shortened = newton_step(coef, around, target, a.trust)
        print(f"iteration {it + 1}: fit through {near} (flatness {flatness:.3f}); d ln(F350, e350, F50) / "
              f"d ln(X9, sigma_y, u) = {np.round(coef[1:].T, 3).tolist()} -> {new}"
              + (f" (shortened from the factors {np.round(factors, 3).tolist()})" if shortened else ""), flush=True)
        solution = point(*new)
        points.append(solution)
        around = new
        history.append({"iteration": it + 1, "fit_through": near, "flatness": flatness,
                        "jacobian_dln_outputs_dln_parameters": coef[1:].T.tolist(), "newton_factors": factors,
                        "shortened": shortened, "dropped": solution})
        if within(solution):
            status = "calibrated"
            break
    res = {"targets": target, "targets_ci_half_width": half_width, "parameters": list(PARAMETERS),
           "outputs": list(OUTPUTS), "fixed": fixed, "conventions": "edem-like", "pot": str(pot),
           "tolerances": {"force_relative": a.tol_force, "restitution": a.tol_restitution},
           "drops": points, "iterations": history, "status": status, "solution": solution,
           "solution_parameters": None if solution is None else parameters(
               solution["X9"], solution["sigma_y_Pa"], solution["u"])}
    Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
    print(status, "; wrote", a.json)


if __name__ == "__main__":
    main()
