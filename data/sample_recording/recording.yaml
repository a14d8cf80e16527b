# slosh recording metadata (depth_scale: units per metre; roi in pixels; m)
source: synthetic
generator: slosh synth
depth_scale: 1000.0
container:
  radius: 0.04
  fill: 0.08
truth:
  omega_n: 21.23
  xi: 0.008
  excitation_end_s: 1.091916
  roi_circle:
  - 64.759
  - 53.03
  - 10.558
  camera_tilt_deg: 15.0
  distance_m: 0.8
  seed: 1
