# Chung & Ooi (2011) test 2: elastic normal impact of an aluminium-alloy sphere on a rigid plane.
# Hertz: peak force 11.47 kN, contact duration 725.5 us.  The plate is steel-stiff but its material
# has 100x the sphere's Young's modulus (peak force 0.4 % below the rigid-plane value).
time_step: 2.0e-7
duration: 1.0e-3
gravity: [0.0, 0.0, 0.0]
output_interval: 5.0e-6
threads: 1
materials:
  al_alloy: {density: 2699.0, youngs_modulus: 7.0e10, poisson: 0.33}
  rigid: {density: 7850.0, youngs_modulus: 7.0e12, poisson: 0.33}
interactions:
  - {materials: [al_alloy, rigid], restitution: 1.0, static_friction: 0.0, rolling_friction: 0.0}
particles:
  - {position: [0.0, 0.0, 0.1], radius: 0.1, material: al_alloy, velocity: [0.0, 0.0, -0.2]}
walls:
  - {name: plate, point: [0, 0, 0], normal: [0, 0, 1], material: rigid}
