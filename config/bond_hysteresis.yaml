# Hysteretic bonds on the EDEM-like pot (issue 13; README, "Beside EDEM"): the model that, calibrated at
# 350 mm alone (benchmarks/bond_yield_calibration.py --first u), reaches the measured force and rebound there
# and predicts 150 and 250 mm within 8 % (50 mm 33 % low). An overlay of config/edem_like.yaml:
#   snakemake --cores 2 --configfile config/edem_like.yaml config/bond_hysteresis.yaml
# Results go to results_bond_hysteresis/. The design then calibrates X9 (and the other factors) with u held.
# Run end to end 2026-12-18 (README, "Beside EDEM"): screening selects X9 and X11, the optimum (X9 0.510 MN/m^3,
# X11 1.926 mm) lies inside the design region, the verification at 350 mm gives 6.856 N (+0.23 %), the rebound
# 0.212, and the pot is -34 / -6 / +2 % off at 50 / 150 / 250 mm. 123 drops of 13 342 steps: about 85 min on 2 cores.
results_dir: results_bond_hysteresis
dem:
  bond_unloading_stiffness_ratio: 36.16   # u of the calibration (benchmarks/results/bond_hysteresis_calibration.json)
  yield_pressure_pot_steel_MPa: 0.1       # the plate contact of that calibration: no first-touch spike
