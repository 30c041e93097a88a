# The default study on two packing seeds instead of three: about a quarter less time, the same calibration.
#   snakemake --cores 2 --configfile config/two_seeds.yaml
# Extends config/config.yaml (Snakemake merges the two); results go to results_two_seeds/.
# Measured 2026-12-21 at f6f6360 in the same clone as the three-seed run (README, "The two commands"): 88 drops
# instead of 123, Snakemake 27 min 52 s against 37 min 49 s; the same factors screened (X9, X11), the optimum
# X9 0.513 / X11 1.926 (three seeds: 0.512 / 1.926), lack of fit p 0.65 (0.68), the verification at 350 mm
# +0.12 % (+0.15 %), every validation error within 0.1 percentage point. Two seeds still give the lack-of-fit
# test its pure error; one seed (quick.yaml) does not. Since 69e00ed a drop that design rows share is computed
# once: 76 of the 88 runs drop the pot (not measured on two seeds since).
results_dir: results_two_seeds
dem:
  seeds: [1, 2]
