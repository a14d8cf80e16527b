# slosh plan example: move a glass of milk 0.5 m sideways at 0.4 m height.
# Run:  slosh plan data/sample_path.yaml -o out/traj.csv --rapid out/traj.mod --plot out/plan.png
robot: irb140                 # or {urdf: FILE, flange: FRAME}
tool: {xyz: [0, 0, 0.10], rpy_deg: [180, 0, 0]}   # container frame w.r.t. tool0; its z must point up
start_deg: [0, 20, 10, 0, 60, 0]                   # joint configuration at rest, container upright
waypoints:                    # container frame origin in the base frame (m), yaw about the vertical (deg)
  - {xyz: [0.45, 0.25, 0.40], yaw_deg: 0}      # the start heading is 180: a half turn on the way
  - {xyz: [0.45, -0.25, 0.40]}
limits: {velocity: 1.0, acceleration: 5.0, jerk: 100.0, yaw_velocity_deg: 90, yaw_acceleration_deg: 360}
sample_time: 0.004
liquid: {omega_n: 22.7, xi: 0.008}    # glass R = 3.5 cm, 8 cm of milk (docs: sloshing physics); or  model: model.yaml
alpha_lim_deg: 15                      # --alpha-lim overrides; omit for no limit
