# The conventions identified on the paper's Table 4 alone (issue 13; benchmarks/edem_settings_scan.py,
# benchmarks/results/edem_settings_table4.csv) with EDEM's documented bonds: linear elastic, no limit on
# the plate contacts. config/config.yaml adds to these conventions the hysteretic bonds that make the pot
# rebound as measured. The whole study on this overlay (measured 2026-12-15, README "Beside EDEM")
# reaches the target at 350 mm (+0.10 %) but misses the other heights by -23 % to +36 % (the save-grid
# reading catches the 0.1 ms first-touch spike at some heights only), rebounds with e = 0.90 (measured 0.21)
# and takes 61 min on 2 cores:
#   snakemake --cores 2 --configfile config/edem_like.yaml
# Extends config/config.yaml (Snakemake merges the two); results go to results_edem_like/.
results_dir: results_edem_like
dem:
  rayleigh_fraction: 0.01             # the paper's step, at which this model was measured (its own convergence
                                      # was not studied: the study of config.yaml's model does not apply)
  rolling_friction_torque: capped     # the rolling torque as this model was run
  bond_unloading_stiffness_ratio: null   # EDEM's linear elastic bonds
  yield_pressure_pot_steel_MPa: null     # Hertz on the plate, as EDEM documents it
