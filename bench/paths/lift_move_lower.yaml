# bench path 'lift_move_lower': lift 0.15 m, move 0.5 m along -y, lower 0.15 m (three stops).
# Shared by bench/bench_plan.py and the tests; start_deg puts the container upright at [0.45, 0.25, 0.3].
robot: irb140
tool:
  xyz: [0, 0, 0.1]
  rpy_deg: [180, 0, 0]
start_deg: [29.0546, 22.08582, 13.39875, 0.0, 54.51543, 29.0546]
waypoints:
- xyz: [0.45, 0.25, 0.45]
  name: lifted
- xyz: [0.45, -0.25, 0.45]
  name: moved
- xyz: [0.45, -0.25, 0.3]
  name: lowered
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 15
