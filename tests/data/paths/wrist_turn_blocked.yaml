# an independent tester's path (synthetic): wrist_turn_blocked
robot: irb140
tool:
  xyz: [0, 0, 0.1]
  rpy_deg: [180, 0, 0]
start_deg: [0.0, 4.63533, 17.93042, -0.0, 67.43424, 360.0]
waypoints:
- xyz: [0.45, 0.0, 0.4]
  yaw_deg: 90
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 30, xi: 0.003}
alpha_lim_deg: 8
