# Hysteretic bonds on the EDEM-like pot (issue 13; README, "Beside EDEM"): the model that, calibrated at
# 350 mm alone (benchmarks/bond_yield_calibration.py --first u), reaches the measured force and rebound there
# and predicts 150 and 250 mm within 8 % (50 mm 33 % low). An overlay of config/edem_like.yaml:
#   snakemake --cores 2 --configfile config/edem_like.yaml config/bond_hysteresis.yaml
# Results go to results_bond_hysteresis/. The design then calibrates X9 (and the other factors) with u held.
# Not yet run end to end (issue 13, next step); its 350 mm drop takes 13 342 steps where edem_like.yaml's takes
# 19 629, and the whole study on that one took 61 min.
results_dir: results_bond_hysteresis
dem:
  bond_unloading_stiffness_ratio: 36.16   # u of the calibration (benchmarks/results/bond_hysteresis_calibration.json)
  yield_pressure_pot_steel_MPa: 0.1       # the plate contact of that calibration: no first-touch spike
