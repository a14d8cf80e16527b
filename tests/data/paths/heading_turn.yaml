# A heading turn on the spot (+90 deg): the waypoint is the start's position to 5 decimals, so
# the leg also moves 6 um; the yaw acceleration limit (1600 deg/s^2) is above joint 6's (1500)
# (tests/test_min_time_reference.py)
robot: irb140
tool: {xyz: [0, 0, 0.1], rpy_deg: [180, 0, 0]}
start_deg: [-30.0, 20.0, 0.0, 0.0, 70.0, -30]
waypoints:
- {xyz: [0.4765, -0.27511, 0.39532], yaw_deg: -90}
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 360, yaw_acceleration_deg: 1600}
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 15
