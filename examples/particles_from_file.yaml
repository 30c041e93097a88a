# A small column of beads read from a particle file, settling under gravity onto a plate.
time_step: 1.0e-7
duration: 5.0e-4
gravity: [0.0, 0.0, -9.81]
output_interval: 1.0e-5
materials:
  glass: {density: 2800.0, youngs_modulus: 4.8e10, poisson: 0.2}
  steel: {density: 7850.0, shear_modulus: 7.0e10, poisson: 0.3}
interactions:
  - {materials: [glass, glass], restitution: 0.5, static_friction: 0.3, rolling_friction: 0.0}
  - {materials: [glass, steel], restitution: 0.5, static_friction: 0.3, rolling_friction: 0.0}
particles: {file: column_particles.csv}
walls:
  - {name: plate, point: [0, 0, 0], normal: [0, 0, 1], material: steel}
