# A 0.15 m lift whose acceleration limit (12 m/s^2) is above g: braking at it at the top would
# accelerate the container downward faster than the liquid falls (tests/test_plan_cli.py)
robot: irb140
tool: {xyz: [0, 0, 0.1], rpy_deg: [180, 0, 0]}
start_deg: [0, 20, 10, 0, 60, 0]
waypoints:
- {xyz: [0.52222, 0, 0.48529]}
limits: {velocity: 1.0, acceleration: 12.0, jerk: 200.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
liquid: {omega_n: 22.7, xi: 0.008}
alpha_lim_deg: 15
