# bench path 'l_shape': L-shaped move: 0.25 m along +x, a pass-through corner, 0.4 m along -y.
# Shared by bench/bench_plan.py and the tests; start_deg puts the container upright at [0.35, 0.25, 0.4].
robot: irb140
tool:
  xyz: [0, 0, 0.1]
  rpy_deg: [180, 0, 0]
start_deg: [35.53768, 1.53549, 21.20153, 0.0, 67.26299, 35.53768]
waypoints:
- xyz: [0.6, 0.25, 0.4]
  pass: true
  name: corner
- xyz: [0.6, -0.15, 0.4]
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 15
