"""Plot Chung & Ooi tests 4, 5, 7 from our engine beside the analytical curves (run on demand).

    .venv/bin/python benchmarks/dem/peers/plot_chung_ooi.py [-o benchmarks/dem/results/chung_ooi_oblique.png]

Panels: (a) test 5, normalised recoil angle psi2 vs normalised incidence psi1 (steel, polyethylene):
engine, the stick/slip reference of this contact law (scipy) and the gross-sliding line;
(b) test 5, normalised spin R w'/(mu vn); (c) test 4, tangential restitution of the contact point and
rebound angle vs incidence angle (Al oxide, Al alloy) with the sliding closed form;
(d) test 7, rebound spin and tangential velocity of sphere 1 vs initial spin (Al alloy, copper)
with the sliding closed form.  The simulation helpers are those of tests/dem/test_chung_ooi_oblique.py.
"""
import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "tests" / "dem"))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("-o", "--output", default=str(ROOT / "benchmarks/dem/results/chung_ooi_oblique.png"))
    args = ap.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numba
    numba.set_num_threads(1)
    import test_chung_ooi_oblique as t

    fig, ax = plt.subplots(2, 2, figsize=(11, 8.5))
    psi1 = np.linspace(0.05, 10.0, 40)
    for mat, name, col in ((t.STEEL, "steel", "C0"), (t.POLYETHYLENE, "polyethylene", "C1")):
        kappa = t.stiffness_ratio(mat)
        ours = t.mbf_curve(mat, 1e-5, 5.0, 0.3, 1.0, psi1)
        ref = np.array([t.mbf_reference(p, 0.3, kappa) for p in psi1])
        ax[0, 0].plot(psi1, ref[:, 0], "-", color=col, label=f"{name}: stick/slip reference")
        ax[0, 0].plot(psi1, ours[:, 0], "o", ms=3, color=col, label=f"{name}: engine")
        ax[0, 0].plot(psi1, psi1 - 7 * kappa, ":", color=col, lw=1, label=f"{name}: sliding closed form")
        ax[0, 1].plot(psi1, ref[:, 1], "-", color=col, label=f"{name}: reference")
        ax[0, 1].plot(psi1, ours[:, 1], "o", ms=3, color=col, label=f"{name}: engine")
    ax[0, 0].axhline(0, color="k", lw=0.5)
    ax[0, 0].set(xlabel=r"$\psi_1 = \kappa V_{ct}/(\mu V_{cn})$", ylabel=r"$\psi_2 = \kappa V'_{ct}/(\mu e V_{cn})$",
                 title="test 5 (e = 1, mu = 0.3): recoil angle (MBF)", ylim=(-2, 5))
    ax[0, 0].legend(fontsize=7)
    ax[0, 1].axhline(5.0, color="k", lw=0.8, ls=":", label="sliding 2.5(1+e)")
    ax[0, 1].set(xlabel=r"$\psi_1$", ylabel=r"$R\omega'/(\mu V_{cn})$", title="test 5: rebound spin")
    ax[0, 1].legend(fontsize=7)

    angles = np.linspace(2.0, 85.0, 30)
    radius, speed, mu, e = 2.5e-3, 3.9, 0.092, 0.98
    k = t.friction_impulse_factor(e)
    vn, vt = speed * np.cos(np.radians(angles)), speed * np.sin(np.radians(angles))
    sliding = np.tan(np.radians(angles)) > 3.5 * mu * k
    for mat, name, col in ((t.AL_OXIDE, "Al oxide", "C2"), (t.AL_ALLOY, "Al alloy", "C3")):
        et, reb = [], []
        for a_vn, a_vt in zip(vn, vt):
            v, w = t.wall_impact(mat, radius, a_vn, a_vt, mu, e)
            et.append((v[0] - radius * w[1]) / a_vt)
            reb.append(math.degrees(math.atan2(v[0], v[2])))
        ax[1, 0].plot(angles, et, "o", ms=3, color=col, label=f"{name}: $V'_{{ct}}/V_{{ct}}$ engine")
        ax[1, 0].plot(angles, np.array(reb) / 90.0, "s", ms=3, mfc="none", color=col,
                      label=f"{name}: rebound angle / 90 deg, engine")
    ax[1, 0].plot(angles[sliding], 1 - 3.5 * mu * k * vn[sliding] / vt[sliding], "k-", lw=1,
                  label="sliding closed form")
    ax[1, 0].plot(angles[sliding], np.degrees(np.arctan2(vt - mu * k * vn, e * vn))[sliding] / 90.0,
                  "k--", lw=1, label="sliding closed form (angle)")
    ax[1, 0].axhline(0, color="k", lw=0.5)
    ax[1, 0].set(xlabel="incidence angle from the normal [deg]", title="test 4 (3.9 m/s, mu = 0.092, e = 0.98)")
    ax[1, 0].legend(fontsize=7)

    omegas = np.array([0.175, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 7.0, 9.0, 12.0, 17.0, 22.0])
    dv = 0.4 * t.friction_impulse_factor(0.5) * 0.2
    for mat, name, col in ((t.AL_ALLOY, "Al alloy", "C4"), (t.COPPER, "copper", "C5")):
        w1, v1 = [], []
        for om in omegas:
            sim, _ = t.two_sphere_spin_impact(mat, om)
            w1.append(sim.w[0, 1])
            v1.append(sim.v[0, 0])
        ax[1, 1].plot(omegas, w1, "o", ms=3, color=col, label=f"{name}: $\\omega'_1$ engine")
        ax[1, 1].plot(omegas, 10 * np.array(v1), "s", ms=3, mfc="none", color=col,
                      label=f"{name}: $10\\,v'_{{t,1}}$ [m/s] engine")
    slide = omegas > 3.5 * dv / 0.1
    ax[1, 1].plot(omegas[slide], omegas[slide] - 2.5 * dv / 0.1, "k-", lw=1, label="sliding closed form")
    ax[1, 1].plot(omegas[slide], 10 * dv + 0 * omegas[slide], "k--", lw=1, label="sliding closed form (10 v')")
    ax[1, 1].plot(omegas, 2 * omegas / 7, "k:", lw=1, label="rigid rolling limit 2w/7")
    ax[1, 1].set(xlabel=r"initial spin $\omega$ [rad/s]", xscale="log",
                 title="test 7: two spheres (0.2 m/s each, mu = 0.4, e = 0.5)")
    ax[1, 1].legend(fontsize=7)
    fig.tight_layout()
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
