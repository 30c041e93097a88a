# The pot of this project's first calibration (the default until issue 13): every pair closer than twice
# the bond radius is bonded (the count follows X11), touching spheres also push through Hertz-Mindlin,
# the particle density matches the pot's mass, the peak is read every step, and the bonds are EDEM's
# linear elastic ones. At the paper's parameters it is a stiffer pot than EDEM's (16-39 N where EDEM's
# Table 4 has 4.4-18 N), so the calibration does not reach the measured force: verification 22.74 N
# against 6.84 N, the validation +78 ... +232 % (README, "What our DEM reaches", measured 2026-12-18).
#   snakemake --cores 2 --configfile config/touching_spheres.yaml
# Extends config/config.yaml (Snakemake merges the two); results go to results_touching_spheres/.
results_dir: results_touching_spheres
dem:
  rayleigh_fraction: 0.01             # the paper's step, at which this model was measured (its own convergence
                                      # was not studied: the study of config.yaml's model does not apply)
  rolling_friction_torque: capped     # the rolling torque as this model was run
  use_bulk_density: false
  peak_force: instantaneous
  bond_formation_distance_mm: null
  bond_count: null                  # bonds below twice the bond radius (no fit to a count)
  contact_while_bonded: true
  bond_compressive_strength_MPa: null
  bond_unloading_stiffness_ratio: null
  yield_pressure_pot_steel_MPa: null
