# The paper's optimum (Zeng et al. 2022, Section 3.4), in the paper's names and units.
# X5, X9, X11 from the Box-Behnken optimisation; the others at the means of Table 3's ranges.
pot_poisson_ratio: 0.37
pot_shear_modulus_MPa: 1.4
restitution_pot_pot: 0.37
static_friction_pot_pot: 0.84
rolling_friction_pot_pot: 0.35        # X5
restitution_pot_steel: 0.21
static_friction_pot_steel: 0.79
rolling_friction_pot_steel: 0.28
bond_stiffness_MN_per_m3: 0.53        # X9, normal = shear
ultimate_stress_MPa: 0.11             # normal = shear
bond_radius_mm: 1.97                  # X11
