# bench path 'diagonal': straight 0.5 m move diagonally in x and y at 0.4 m height (no pass-through).
# start_deg puts the container upright at [0.35, 0.25, 0.4] (heading 180 deg; solve_upright_ik).
robot: irb140
tool:
  xyz: [0, 0, 0.1]
  rpy_deg: [180, 0, 0]
start_deg: [35.53768, 1.53544, 21.20158, 0.0, 67.26297, 35.53769]
waypoints:
- xyz: [0.65, -0.15, 0.4]
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 15
