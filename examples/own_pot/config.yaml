# A worked example: a made-up pot, 25 % larger in every dimension than the paper's (50/25/56 mm, about
# 30 g), with its own sheets (examples/own_pot/raw/) and another bond-stiffness range.
# The DEM pot is packed in this pot's shape (pots.csv), filled at the paper's solid fraction.  The `dem` block is
# config.yaml's: the spheres take this pot's bulk density, bonds form below 5.12 mm (a property of the 1.3 mm
# spheres' packing, not of the pot's size), and the hysteretic bonds keep u = 36.16, which was calibrated on the
# paper's pot (this example's bounce sheets are the paper's); for a pot of your own, recalibrate u or set
# dem.bond_unloading_stiffness_ratio to null (README, "Your own pot").
#   snakemake --cores 2 --configfile examples/own_pot/config.yaml                     # paper resolution
#   snakemake --cores 2 --configfile config/quick.yaml examples/own_pot/config.yaml \
#       --config results_dir=results_own_pot_quick                                   # quick resolution
# Extends config/config.yaml (Snakemake merges them; `factors` is replaced as a whole).
raw_dir: examples/own_pot/raw
dem:
  # this pot's X9 range (below) reaches beyond the 0.2-1.2 MN/m3 the time-step convergence study measured, so the
  # workflow does not take its step by itself (docs/timestep.md): here it is set to the step the study chose, which
  # held at its stiffest corner (X9 1.2, X11 2.6 mm; the stability limit there 45 % of the Rayleigh step) but was
  # not measured at 1.6 MN/m3; rerun benchmarks/dem/timestep_convergence.py --configfile this file to check it
  rayleigh_fraction: 0.1
results_dir: results_own_pot
optimisation:
  named_points: []            # the paper's optimum belongs to the paper's pot
factors:
  - {symbol: X1, name: pot_poisson_ratio, unit: "-", low: 0.30, high: 0.44}
  - {symbol: X2, name: pot_shear_modulus, unit: MPa, low: 1.04, high: 1.76}
  - {symbol: X3, name: restitution_pot_pot, unit: "-", low: 0.26, high: 0.48, measured: restitution.pot_pot}
  - {symbol: X4, name: static_friction_pot_pot, unit: "-", low: 0.75, high: 0.92, measured: static_friction.pot_pot}
  - {symbol: X5, name: rolling_friction_pot_pot, unit: "-", low: 0.35, high: 0.43}
  - {symbol: X6, name: restitution_pot_steel, unit: "-", low: 0.17, high: 0.24, measured: restitution.pot_steel}
  - {symbol: X7, name: static_friction_pot_steel, unit: "-", low: 0.70, high: 0.88, measured: static_friction.pot_steel}
  - {symbol: X8, name: rolling_friction_pot_steel, unit: "-", low: 0.26, high: 0.30}
  - {symbol: X9, name: bond_stiffness, unit: MN/m3, low: 0.4, high: 1.6}   # the paper: 0.2-1.2
  - {symbol: X10, name: ultimate_stress, unit: MPa, low: 0.06, high: 0.16}
  - {symbol: X11, name: bond_radius, unit: mm, low: 1.56, high: 2.60}
