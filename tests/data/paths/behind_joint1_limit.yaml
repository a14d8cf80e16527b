# an independent tester's path (synthetic): behind_joint1_limit
robot: irb140
tool:
  xyz: [0, 0, 0.1]
  rpy_deg: [180, 0, 0]
start_deg: [159.44395, 1.07565, 21.67213, -0.0, 67.25222, 339.44395]
waypoints:
- xyz: [-0.45, -0.15, 0.45]
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 10
