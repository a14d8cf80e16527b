# Up and down twice at the path's full velocity near the base: the vertical motion is not limited
# by the liquid, so the optimal reference runs at the task limits (tests/test_min_time_reference.py)
robot: irb140
tool: {xyz: [0, 0, 0.10], rpy_deg: [180, 0, 0]}
start_deg: [0, 20, 10, 0, 60, 0]
waypoints:
  - {xyz: [0.3705, 0.1819, 0.4499], pass: true}
  - {xyz: [0.3, 0.1498, 0.2222], pass: true}
  - {xyz: [0.3705, 0.1819, 0.4499], pass: true}
  - {xyz: [0.3, 0.1498, 0.2222]}
limits: {velocity: 0.4, acceleration: 2.0, jerk: 174.0, yaw_velocity_deg: 180, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 25.51, xi: 0.0059}
alpha_lim_deg: 15
