# bench path 'arc': circular arc of radius 0.5 m about the base axis, 60 deg, through 5 pass-through points.
# Shared by bench/bench_plan.py and the tests; start_deg puts the container upright at [0.433, 0.25, 0.4].
robot: irb140
tool:
  xyz: [0, 0, 0.1]
  rpy_deg: [180, 0, 0]
start_deg: [30.00073, 12.22939, 9.19936, 0.0, 68.57126, 30.00073]
waypoints:
- xyz: [0.4698, 0.171, 0.4]
  pass: true
- xyz: [0.4924, 0.0868, 0.4]
  pass: true
- xyz: [0.5, 0.0, 0.4]
  pass: true
- xyz: [0.4924, -0.0868, 0.4]
  pass: true
- xyz: [0.4698, -0.171, 0.4]
  pass: true
- xyz: [0.433, -0.25, 0.4]
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 15
