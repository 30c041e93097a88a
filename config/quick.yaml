# Quick configuration: a coarse pot and one seed, for a run of the whole DEM DAG in a few minutes.
#   snakemake --cores 2 --configfile config/quick.yaml
# Extends config/config.yaml (Snakemake merges the two); results go to results_quick/.
responses: dem
results_dir: results_quick
dem:
  seeds: [1]
  n_particles: 300
  particle_radius_mm: null
  rayleigh_fraction: 0.05
  scale_bond_radius: true
