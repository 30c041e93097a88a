$schema: "https://json-schema.org/draft/2020-12/schema"
description: Configuration of the seedling-pot DEM calibration study (paper units at the edges).
type: object
additionalProperties: false
properties:
  raw_dir:
    type: string
    minLength: 1
    pattern: "\\S"
    description: Folder with the measurement sheets pots.csv, bounce.csv, tilt.csv and impacts.csv.
    default: data/raw
  results_dir:
    type: string
    minLength: 1
    pattern: "\\S"
    description: Output root; every result goes below it, under properties/ and <responses>/.
    default: results
  paper_dir:
    type: string
    minLength: 1
    pattern: "\\S"
    description: Folder with the paper's tables as CSV (replay responses and the side-by-side comparison).
    default: data/raw/paper
  responses:
    type: string
    enum: [paper, dem]
    description: >-
      Where the design points' responses come from. `paper` replays the paper's Tables 4, 6 and 8;
      `dem` runs our DEM drop test per design point and replicate packing.
    default: dem
  dem:
    type: object
    description: The DEM model of the pot and its drop test (responses = dem).
    default: {seeds: [1, 2, 3], n_particles: null, particle_radius_mm: 1.3, use_bulk_density: true,
              rayleigh_fraction: null, time_step_study: benchmarks/results/timestep_convergence.json,
              scale_bond_radius: false, start_gap_mm: 0.5, peak_force: stored,
              bond_formation_distance_mm: null, bond_count: 42027, contact_while_bonded: false,
              rolling_friction_torque: implicit, bond_compressive_strength_MPa: null,
              bond_unloading_stiffness_ratio: fit, yield_pressure_pot_steel_MPa: ultimate_stress,
              plate: {density_kg_m3: 7850, shear_modulus_MPa: 70000, poisson_ratio: 0.3}}
    additionalProperties: false
    properties:
      seeds:
        type: array
        items: {type: integer, minimum: 0}
        minItems: 1
        uniqueItems: true
        description: Packing seeds; each is one replicate pot, reused by every design point.
        default: [1, 2, 3]
      n_particles:
        type: [integer, "null"]
        minimum: 10
        description: >-
          Spheres in the pot; null fills the measured pot's frustum (pots.csv) with spheres of
          particle_radius_mm at the paper's solid fraction of 0.567 (2587 in the paper's 40/20/45 mm pot).
        default: null
      particle_radius_mm:
        type: [number, "null"]
        exclusiveMinimum: 0
        description: >-
          Sphere radius [mm] (the paper's 1.3); null picks one that fills the pot with n_particles (at a
          solid fraction of 0.50), or 1.3 mm when n_particles is null too.
        default: 1.3
      use_bulk_density:
        type: boolean
        description: >-
          Particle density = bulk density of the pot (Table 1's 357 kg/m^3, what EDEM users often do) instead
          of pot mass / sphere volume (false).
        default: true
      rayleigh_fraction:
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 1
        description: >-
          The drop's time step as a fraction of the Rayleigh step. null (the default): the fraction the
          time-step convergence study chose for this model (dem.time_step_study; docs/timestep.md): the largest
          at which every observable at every measured height and design corner is within a third of its
          seed-to-seed spread, and 0.5 %, of its converged value; refused for a model or factor ranges the study
          did not measure. 0.01 is the paper's setting ("the time step was 1 %").
        default: null
      time_step_study:
        type: string
        description: >-
          The result file of the time-step convergence study (benchmarks/dem/timestep_convergence.py) that a
          null dem.rayleigh_fraction reads (its default_rayleigh_fraction, and the model and factor ranges it was
          measured on); a relative path is taken from the working directory, else from the workflow's folder.
        default: benchmarks/results/timestep_convergence.json
      scale_bond_radius:
        type: boolean
        description: >-
          Scale the bond radius with the sphere radius (over the paper's 1.3 mm), so that a coarse pot keeps
          the paper's bond radius relative to its spheres.
        default: false
      start_gap_mm:
        type: number
        exclusiveMinimum: 0
        description: The fall starts this far above the plate with the analytic impact velocity [mm].
        default: 0.5
      peak_force:
        type: string
        enum: [instantaneous, stored, stored_phase_mean]
        description: >-
          Which peak is the simulated impact force: the instantaneous peak of the plate force; the
          peak of the force saved every 1e-4 s (the paper's EDEM storage interval), on the grid that
          starts at the release; or that stored peak averaged over 64 phases of the grid (what the
          grid stores in expectation: the paper does not tie its save grid to the impact, and one
          phase catches a spike shorter than the interval at some heights only).
        default: stored
      bond_formation_distance_mm:
        type: [number, "null"]
        exclusiveMinimum: 0
        description: >-
          Centre distance [mm] below which two spheres are bonded when the drop starts, as a fixed number
          (scaled with the bond radius when scale_bond_radius is true). null with dem.bond_count null: twice
          the bond radius (the bond disc's diameter, our first rule, so the bond count follows X11). null with
          a dem.bond_count (the default): fitted by the workflow to that count on the study's packings
          (results/dem/fits/bond_formation.json). EDEM bonds the pairs "in contact" by a contact radius that its
          manual says must be set larger than the physical radius; the paper states neither it nor the rule.
        default: null
      bond_count:
        type: [integer, "null"]
        minimum: 1
        description: >-
          The number of bonds the pot should carry, to which the workflow fits the bond formation distance
          (the mean over the packings' seeds; rule fit_bond_formation); null: no fit (a fixed
          dem.bond_formation_distance_mm, or twice the bond radius). 42027: the paper's count, the same for
          every design. Needs dem.bond_formation_distance_mm null; the fitted distance is the packing's own (not
          scaled by scale_bond_radius).
        default: 42027
      contact_while_bonded:
        type: boolean
        description: >-
          Whether two spheres joined by an intact bond also push on each other through Hertz-Mindlin where
          they overlap (true: both act, our pot before issue 13) or the bond alone carries them (false, what
          Table 4 identifies). EDEM's manual says the bond acts in addition to the base model and that
          broken-bond particles interact as hard spheres; it does not say whether the base model acts
          between bonded spheres.
        default: false
      rolling_friction_torque:
        type: string
        enum: [capped, uncapped, implicit]
        description: >-
          How EDEM's constant directional rolling torque -mu_r F_n R w/|w| is applied. implicit (the default):
          summed over a sphere's contacts and applied in its half kicks so that it stops a spin and never
          reverses it; a sphere whose other torques stay below its rolling resistance does not turn, at any
          step (the one of the three that converges with the time step, docs/timestep.md). capped: per
          contact, capped at I |w| / dt (the default before the step was chosen by convergence: a sphere
          held by it creeps at a rate proportional to the step). uncapped: per contact, as EDEM documents it
          (the torque then reverses a slow spin every step).
        default: implicit
      bond_compressive_strength_MPa:
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 1000
        description: >-
          Beyond EDEM's documented model: the compressive stress [MPa] at which a bond's normal force
          stops growing (elastic-perfectly plastic in compression; it unloads with its elastic stiffness and
          keeps a permanent set; tension and shear unchanged). null: off, the bonds stay linear elastic as
          EDEM's manual documents them. A crushable substrate: it lowers the rebound and makes the force
          grow less than linearly with the impact speed.
        default: null
      bond_unloading_stiffness_ratio:
        type: [number, "null", string]
        minimum: 1
        maximum: 10000
        pattern: "^fit$"      # the one string it takes
        description: >-
          Beyond EDEM's documented model: a bond's unloading (and tensile) normal stiffness over its loading
          one, X9 (Walton and Braun's hysteresis, in a bond). A compressed bond keeps the permanent set
          (1 - 1/u) of its largest compression and dissipates that share of the work done on it, so that the
          force is set by X9 and the rebound by u. fit (the default): the workflow fits u so that the DEM
          pot's whole-pot restitution at the calibration height, at the study's base point (every factor at
          its average value), on the study's packings, equals the measured pot-steel restitution of
          bounce.csv at that height (rule fit_unloading_ratio, results/dem/fits/unloading_ratio.json). A
          number: that u. null or 1: off, the bonds stay linear elastic as EDEM's manual documents them.
        default: fit
      yield_pressure_pot_steel_MPa:
        type: [number, "null", string]
        exclusiveMinimum: 0
        maximum: 100000
        pattern: "^ultimate_stress$"      # the one string it takes
        description: >-
          Beyond EDEM's documented model: Thornton's limiting contact pressure [MPa] of every sphere-plate
          contact (Hertz up to the yield overlap, then elastic-perfectly plastic, unloading on Thornton's
          curve). ultimate_stress (the default): the pot material's ultimate stress, the mid-range of the
          ultimate_stress factor's levels (Table 3's X10: 0.11 MPa), taken as the stress at which the pot
          yields on the plate (an identification, not a fit; 0.1 MPa was set by hand before). A number: that
          pressure. null: off, Hertz as EDEM's manual documents it. In a bond-carried pot the limit takes away
          the 0.1 ms first-touch spike of the bottom spheres, so that the stored peak is the body's pulse.
        default: ultimate_stress
      plate:
        type: object
        description: >-
          The plate the pot is dropped on (a plane): the paper's steel by default (density 7850 kg/m^3,
          Poisson's ratio 0.3, shear modulus 7.0e10 Pa, 5 mm thick); another plate for another test rig.
        default: {density_kg_m3: 7850, shear_modulus_MPa: 70000, poisson_ratio: 0.3}
        additionalProperties: false
        required: [density_kg_m3, shear_modulus_MPa, poisson_ratio]
        properties:
          density_kg_m3:
            type: number
            exclusiveMinimum: 0
            description: Plate density [kg/m^3].
            default: 7850
          shear_modulus_MPa:
            type: number
            exclusiveMinimum: 0
            description: Plate shear modulus [MPa] (the paper's 7.0e10 Pa).
            default: 70000
          poisson_ratio:
            type: number
            exclusiveMinimum: -1
            exclusiveMaximum: 0.5
            description: Plate Poisson's ratio.
            default: 0.3
  edem_reproduction:
    type: object
    description: "Beyond the paper (DEM mode): our DEM at the paper's 35 published design points (Tables 4, 6, 8) beside EDEM's responses, with the RMS log ratio on Table 4 and, held out, on Tables 6 and 8 (results/dem/tables/edem_reproduction.csv and .json, a 1:1 figure, a report section)."
    default: {enabled: true, seeds: [1]}
    additionalProperties: false
    properties:
      enabled:
        type: boolean
        description: Run the reproduction stage (18 distinct points of Tables 6 and 8 per seed; Table 4's points are the screening runs).
        default: true
      seeds:
        type: array
        items: {type: integer, minimum: 0}
        minItems: 1
        uniqueItems: true
        description: Replicate packing seeds for the points of Tables 6 and 8 (each must be one of dem.seeds, whose packings they reuse); Table 4's points carry the screening's seeds.
        default: [1]
  validation:
    type: object
    description: Validation of the calibrated model (DEM mode).
    default: {drop_heights_mm: []}
    additionalProperties: false
    properties:
      drop_heights_mm:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        description: Drop heights [mm] to validate at; empty means every height in impacts.csv.
        default: []
  paraview:
    type: object
    description: >-
      ParaView output of the validation runs (every measured height, the verification at the optimum
      among them): binary VTK frames of the spheres, bonds and plate with a .pvd series in physical time,
      in each run's folder under vtk/ (src/dem/vtk.py). It changes no result.
    default: {vtk_frame_interval_ms: null}
    additionalProperties: false
    properties:
      vtk_frame_interval_ms:
        type: [number, "null"]
        exclusiveMinimum: 0
        description: >-
          A frame every this many ms of simulated time; null writes none. At paper resolution a frame is
          3.2 MB and a 350 mm drop at 0.25 ms writes 22 of them (70 MB per run).
        default: null
  discrepancy:
    type: object
    description: The discrepancy stage (DEM mode) - what the calibrated model gets wrong and which candidate mechanism explains it.
    default: {emulator: dem, threshold_nats: 4.60517, threshold_misfit_nats: 0.0, ambiguity_nats: 2.302585, gof_alpha: 0.001, assumed_trial_cv: 0.056, bootstrap: 2000, seed: 0, dem_candidates: true, dem_design_points: 3, dem_measurement_design_points: 17, dem_refinement_rounds: 3}
    additionalProperties: false
    properties:
      emulator:
        type: string
        description: "dem: fit the effective-contact emulator to this study's DEM validation runs; or the path of an emulator JSON (data/emulator/reference.json is the one potcal synthesize uses by default)."
        default: dem
      threshold_nats:
        type: number
        exclusiveMinimum: 0
        description: Held-out evidence (nats, against the baseline, after the parameter penalty) a candidate needs to be named; ln 100 = odds of 100 to 1.
        default: 4.60517
      threshold_misfit_nats:
        type: number
        description: Held-out evidence a candidate needs when the baseline already fails a goodness-of-fit test (the discrepancy is established; any candidate that removes it and beats the baseline after the penalty may be named).
        default: 0.0
      ambiguity_nats:
        type: number
        minimum: 0
        description: Candidates within this many nats of the best are reported as ambiguous_with; ln 10.
        default: 2.302585
      gof_alpha:
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        description: Level of each goodness-of-fit test (lack of fit by height and specimen, trends with order and water content, scatter by height).
        default: 0.001
      assumed_trial_cv:
        type: number
        exclusiveMinimum: 0
        description: Trial-to-trial scatter (coefficient of variation) assumed where provenance.csv says the per-trial values are not measured (the paper's CV, 5.6 %).
        default: 0.056
      bootstrap:
        type: integer
        minimum: 100
        description: Bootstrap resamples of the held-out errors for the gain's confidence interval.
        default: 2000
      seed:
        type: integer
        description: Seed of the bootstrap.
        default: 0
      dem_candidates:
        type: boolean
        description: "Run the candidate mechanisms in the DEM itself (potcal.discrepancy.dem_candidates): each physical candidate dropped on a small design over its parameter at every measured pot height on the first packing, each point recalibrated to the target force and rebound (X9, u), the measurement candidates read off the validation runs' stored plate contacts; scored on held-out heights. About 80 drops."
        default: true
      dem_design_points:
        type: integer
        minimum: 2
        maximum: 9
        description: Design points per physical candidate over its physical range (log-spaced where the range spans decades).
        default: 3
      dem_measurement_design_points:
        type: integer
        minimum: 2
        maximum: 65
        description: Design points per measurement candidate (read off the stored plate contacts of the validation runs, and of each physical design point's own drops for the pairs; no drops, so a dense grid costs little; the scan rate's reading is not monotonic in the interval).
        default: 17
      dem_refinement_rounds:
        type: integer
        minimum: 0
        maximum: 6
        description: "Rounds of refinement of the physical candidates' designs: after each scoring, the (at most two) physical candidates with evidence are dropped again at their fitted parameter, or halfway to the range edge their fit sits at, and scored again; 0 keeps the first design."
        default: 3
  target:
    type: object
    description: The calibration target, a measured mean impact force.
    default: {specimen: pot, drop_height_mm: 350, confidence: 0.95}
    additionalProperties: false
    properties:
      specimen:
        type: string
        enum: [pot, seedling]
        description: Which specimen's force is the target.
        default: pot
      drop_height_mm:
        type: number
        exclusiveMinimum: 0
        description: Drop height of the target trials [mm].
        default: 350
      confidence:
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        description: Confidence level of the target's uncertainty band (t interval of the mean).
        default: 0.95
  factors:
    type: array
    description: The screening factors (Table 3) with their low and high levels in the paper's units.
    minItems: 2
    items:
      type: object
      additionalProperties: false
      required: [symbol, name, low, high]
      properties:
        symbol: {type: string, pattern: "^X[0-9]+$", description: "Factor symbol (X1, X2, ...)."}
        name: {type: string, description: "Domain name of the DEM parameter, e.g. bond_radius (potcal/model/params.py lists them)."}
        unit: {type: string, description: Unit of low and high (paper units)., default: "-"}
        low: {type: number, description: Level coded -1.}
        high: {type: number, description: Level coded +1.}
        measured:
          type: string
          description: Dotted path in properties.json whose mean is the factor's value when held fixed.
    default: []
  screening:
    type: object
    description: Rule that picks the significant factors from the screening.
    default: {alpha: 0.05, max_factors: 3, pin_factors: []}
    additionalProperties: false
    properties:
      alpha:
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        description: Significance level for Lenth's test on the effects.
        default: 0.05
      max_factors:
        type: integer
        minimum: 1
        description: At most this many factors (largest |effect|) go on to the response surface.
        default: 3
      pin_factors:
        type: array
        items: {type: string}
        description: If non-empty, these factors are used instead of the rule's choice.
        default: []
  steepest_ascent:
    type: object
    description: The path that narrows the range of the significant factors, and how its interval is chosen.
    default: {rule: full_range, n_steps: 6, direction: {}, step_coded: 0.4, decimals: null, physical_bounds: {}, pin_interval: {}}
    additionalProperties: false
    properties:
      rule:
        type: string
        enum: [full_range, effects]
        description: >-
          full_range moves each factor across its screening range in equal steps (the paper's Table 6);
          effects is the classical path from the centre with steps proportional to the effects.
        default: full_range
      n_steps:
        type: integer
        minimum: 3
        description: Number of points on the path.
        default: 6
      direction:
        type: object
        additionalProperties: {type: string, enum: [up, down, effect]}
        description: Per factor, the direction of the full_range path (default up).
        default: {}
      step_coded:
        type: number
        exclusiveMinimum: 0
        description: Coded step of the largest-effect factor for the effects rule.
        default: 0.4
      decimals:
        type: [integer, "null"]
        minimum: 0
        description: Round the path's physical values to this many decimals (null keeps them exact).
        default: null
      physical_bounds:
        type: object
        additionalProperties: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        description: Per factor, [min, max] physical limits that the path may not cross.
        default: {}
      pin_interval:
        type: object
        additionalProperties: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        description: Per factor, [low, high] levels that override the interval chosen from the path.
        default: {}
  box_behnken:
    type: object
    description: The response-surface design.
    default: {centre_points: 5}
    additionalProperties: false
    properties:
      centre_points:
        type: integer
        minimum: 1
        description: Number of centre points (they give the pure error).
        default: 5
  optimisation:
    type: object
    description: Optimisation of the surface to the target.
    default: {grid_points_per_axis: 41, named_points: []}
    additionalProperties: false
    properties:
      grid_points_per_axis:
        type: integer
        minimum: 5
        maximum: 201
        description: Grid resolution of the target level set over the coded cube.
        default: 41
      named_points:
        type: array
        description: Named physical points (e.g. the paper's optima) at which the surface is evaluated.
        default: []
        items:
          type: object
          additionalProperties: false
          required: [label, values]
          properties:
            label: {type: string, description: Name of the point.}
            values:
              type: object
              additionalProperties: {type: number}
              description: Factor symbol to physical value.
