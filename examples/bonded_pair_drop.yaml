# Two bonded glass beads and a loose one dropped onto a steel plate (1 ms), bonds per the
# EDEM "Hertz-Mindlin with bonding" model; the plate contacts are recorded for a pressure sensor.
time_step: {rayleigh_fraction: 0.2}
duration: 1.0e-3
gravity: [0.0, 0.0, -9.81]
output_interval: 1.0e-5
threads: 1
record_wall_contacts: true
materials:
  glass: {density: 2800.0, youngs_modulus: 4.8e10, poisson: 0.2}
  steel: {density: 7850.0, shear_modulus: 7.0e10, poisson: 0.3}
interactions:
  - {materials: [glass, glass], restitution: 0.5, static_friction: 0.3, rolling_friction: 0.01}
  - {materials: [glass, steel], restitution: 0.5, static_friction: 0.3, rolling_friction: 0.01}
particles:
  - {position: [0.0, 0.0, 0.0011], radius: 0.001, material: glass, velocity: [0, 0, -1.0]}
  - {position: [0.0021, 0.0, 0.0011], radius: 0.001, material: glass, velocity: [0, 0, -1.0]}
  - {position: [0.006, 0.0, 0.0011], radius: 0.001, material: glass, velocity: [0.1, 0, -1.0], angular_velocity: [0, 50.0, 0]}
walls:
  - {name: plate, point: [0, 0, 0], normal: [0, 0, 1], material: steel}
bonds:
  materials: [glass, glass]
  radius: 0.8e-3
  formation_distance: 2.5e-3
  normal_stiffness: 1.0e12
  shear_stiffness: 1.0e12
  normal_strength: 1.0e8
  shear_strength: 1.0e8
