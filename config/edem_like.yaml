# The conventions identified on the paper's Table 4 alone (issue 13; benchmarks/edem_settings_scan.py,
# benchmarks/results/edem_settings_table4.csv): the settings under which our DEM comes closest to EDEM's
# published responses. Not the default: the whole study on them (measured 2026-12-15, README "Beside EDEM")
# reaches the target at 350 mm (+0.10 %) but misses the other heights by -23 % to +36 % (the save-grid
# reading catches the 0.1 ms first-touch spike at some heights only), rebounds with e = 0.90 (measured 0.21) and takes 61 min on 2 cores:
#   snakemake --cores 2 --configfile config/edem_like.yaml
# Extends config/config.yaml (Snakemake merges the two); results go to results_edem_like/.
results_dir: results_edem_like
dem:
  use_bulk_density: true            # particle density = Table 1's bulk density (357 kg/m^3)
  bond_formation_distance_mm: 5.12  # one fixed distance: the paper's 42 027 bonds on the seed-1 packing, at every X11
  contact_while_bonded: false       # an intact bond alone carries its pair
  peak_force: stored                # the peak on the 1e-4 s save grid, as EDEM writes it
