# The study's science. Threads and resources live in the rules and in profiles, not here.
# Every key is described, with its default, in workflow/schemas/config.schema.yaml.

raw_dir: data/raw            # measurement sheets (pots.csv, bounce.csv, tilt.csv, impacts.csv)
results_dir: results         # output root
paper_dir: data/raw/paper    # the paper's tables (replay mode and side-by-side comparison)
responses: dem               # dem: run our DEM drop test per design point and seed; paper: replay the paper's Tables 4, 6, 8

# The DEM model (responses: dem): the paper's resolution, a bond-carried pot (README, "Beside EDEM"), at the time
# step chosen by convergence (docs/timestep.md). The conventions EDEM leaves unstated are those identified on the
# paper's Table 4 alone (benchmarks/edem_settings_scan.py); the bonds are hysteretic in compression. The numbers
# beyond the paper's factors are fitted by the workflow to the data (results/dem/fits/): the formation distance to
# the paper's bond count, the unloading ratio u to the measured rebound (workflow/rules/fits.smk).
# Our earlier pot, whose touching spheres' Hertz contacts carry the load: config/touching_spheres.yaml;
# the EDEM-like pot with EDEM's documented (elastic) bonds: config/edem_like.yaml.
dem:
  seeds: [1, 2, 3]
  n_particles: null            # null: fill the measured pot (pots.csv) at the paper's solid fraction (2587 here)
  particle_radius_mm: 1.3
  use_bulk_density: true       # particle density = Table 1's bulk density (357 kg/m^3)
  rayleigh_fraction: null     # the step chosen by convergence (docs/timestep.md); 0.01: the paper's "time step was 1%"
  time_step_study: benchmarks/results/timestep_convergence.json   # the convergence study's result
  scale_bond_radius: false   # true for a coarse pot: bond radius scaled by sphere radius / 1.3 mm
  start_gap_mm: 0.5
  peak_force: stored          # the peak on the 1e-4 s save grid, as EDEM writes it (or `instantaneous`)
  # conventions EDEM leaves unstated (issue 13; the schema says what EDEM's manual documents for each)
  bond_formation_distance_mm: null  # one distance at every X11, fitted to bond_count on the packings
  bond_count: 42027                 # the paper's bond count
  contact_while_bonded: false       # an intact bond alone carries its pair (no Hertz between them)
  rolling_friction_torque: implicit  # EDEM's constant rolling torque, applied per sphere in its half kicks (docs/timestep.md)
  # beyond EDEM's documented model (README, "Beside EDEM")
  bond_compressive_strength_MPa: null     # no compressive yield plateau
  bond_unloading_stiffness_ratio: fit     # hysteretic bonds, unloading u times stiffer: u fitted to the measured rebound
  yield_pressure_pot_steel_MPa: ultimate_stress   # Thornton's limit on the sphere-plate contacts: the pot's ultimate stress (X10's mid-range)
  plate: {density_kg_m3: 7850, shear_modulus_MPa: 70000, poisson_ratio: 0.3}   # the paper's steel plate

edem_reproduction:            # beyond the paper: our DEM at EDEM's 35 published points (Tables 4, 6, 8)
  enabled: true
  seeds: [1]                  # for Tables 6 and 8; Table 4's points are the screening runs (dem.seeds)

validation:
  drop_heights_mm: []         # empty: every height in impacts.csv

paraview:                     # ParaView frames (vtk/series.pvd) of the validation runs; no result changes
  vtk_frame_interval_ms: null  # e.g. 0.25: a frame every 0.25 ms of simulated time

discrepancy:                  # beyond the paper: what the calibrated model gets wrong, and why
  emulator: dem               # dem: fitted to this study's validation runs; or an emulator JSON path
  threshold_nats: 4.60517     # held-out evidence to name a cause: ln 100 (odds 100:1)
  threshold_misfit_nats: 0.0  # ... when the baseline already fails a goodness-of-fit test
  ambiguity_nats: 2.302585    # candidates within ln 10 of the best are ambiguous_with
  gof_alpha: 0.001            # level of each goodness-of-fit test
  assumed_trial_cv: 0.056     # trial scatter where per-trial values are not measured (provenance.csv)
  bootstrap: 2000
  seed: 0
  dem_candidates: true        # the candidates run in the DEM itself on one packing (about 80 drops)
  dem_design_points: 3        # design points per candidate over its physical range
  dem_measurement_design_points: 17   # design points per measurement candidate (no drops)
  dem_refinement_rounds: 3    # rounds of design points added where the physical candidates' fits land

target:
  specimen: pot
  drop_height_mm: 350
  confidence: 0.95

# Table 3: the Plackett-Burman factors and their levels (paper's units).
# `measured` names the properties.json entry whose mean is "the average value" used when the factor is
# held fixed; without it the mid-range is used (the paper's literature values).
factors:
  - {symbol: X1, name: pot_poisson_ratio, unit: "-", low: 0.30, high: 0.44}
  - {symbol: X2, name: pot_shear_modulus, unit: MPa, low: 1.04, high: 1.76}
  - {symbol: X3, name: restitution_pot_pot, unit: "-", low: 0.26, high: 0.48, measured: restitution.pot_pot}
  - {symbol: X4, name: static_friction_pot_pot, unit: "-", low: 0.75, high: 0.92, measured: static_friction.pot_pot}
  - {symbol: X5, name: rolling_friction_pot_pot, unit: "-", low: 0.35, high: 0.43}
  - {symbol: X6, name: restitution_pot_steel, unit: "-", low: 0.17, high: 0.24, measured: restitution.pot_steel}
  - {symbol: X7, name: static_friction_pot_steel, unit: "-", low: 0.70, high: 0.88, measured: static_friction.pot_steel}
  - {symbol: X8, name: rolling_friction_pot_steel, unit: "-", low: 0.26, high: 0.30}
  - {symbol: X9, name: bond_stiffness, unit: MN/m3, low: 0.2, high: 1.2}
  - {symbol: X10, name: ultimate_stress, unit: MPa, low: 0.06, high: 0.16}
  - {symbol: X11, name: bond_radius, unit: mm, low: 1.56, high: 2.60}

screening:
  alpha: 0.05
  max_factors: 3
  pin_factors: []

steepest_ascent:
  rule: full_range          # the paper's Table 6: each factor across its range in equal steps
  n_steps: 6
  direction: {}             # per factor: up | down | effect; unlisted factors go `up` (the paper's path)
  step_coded: 0.4
  decimals: 2               # round the path to what is entered in the DEM code (Table 6 has 2)
  physical_bounds: {}
  pin_interval: {}

box_behnken:
  centre_points: 5

optimisation:
  grid_points_per_axis: 41
  named_points:
    - label: "paper optimum (English abstract and text)"
      values: {X5: 0.35, X9: 0.53, X11: 1.97}
    - label: "paper optimum (Chinese abstract)"
      values: {X5: 0.36, X9: 0.22, X11: 1.66}
