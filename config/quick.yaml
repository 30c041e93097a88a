# Quick configuration: a coarse pot and one seed, for a run of the whole DEM DAG in a few minutes.
#   snakemake --cores 2 --configfile config/quick.yaml
# Extends config/config.yaml (Snakemake merges the two); results go to results_quick/.
# The coarse pot keeps the touching-sphere conventions (config/touching_spheres.yaml): the default's
# fixed formation distance and its hysteretic bonds were identified and calibrated on the paper's
# 2587-sphere pot and are not defined for 300 spheres, so this run exercises the DAG, not the calibration.
responses: dem
results_dir: results_quick
dem:
  seeds: [1]
  n_particles: 300
  particle_radius_mm: null
  rayleigh_fraction: 0.05
  scale_bond_radius: true
  use_bulk_density: false
  peak_force: instantaneous
  bond_formation_distance_mm: null
  bond_count: null                  # bonds below twice the bond radius (no fit to a count)
  contact_while_bonded: true
  rolling_friction_torque: capped
  bond_compressive_strength_MPa: null
  bond_unloading_stiffness_ratio: null
  yield_pressure_pot_steel_MPa: null
