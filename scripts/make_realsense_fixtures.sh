#!/usr/bin/env bash
# The RealSense .bag fixtures of tests/test_identify_realsense.py, written once by librealsense's
# own recorder (pyrealsense2 2.57, the last release that records ROS 1 .bag; 2.58+ records .db3
# only, which the tests write themselves) from a software device fed by `slosh synth`.
#
#   bash scripts/make_realsense_fixtures.sh      (from the repository root; needs .venv)
#
# pyrealsense2 2.57 is installed without dependencies into a temporary folder put in front of
# the project's packages for these two commands only. The renders are small (44x56 pixels
# around the glass, 3.5 s at 30 fps: ~0.4 MB each) and their truth is in the test.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
.venv/bin/python -m pip install -q --target "$tmp" --no-deps "pyrealsense2==2.57.7.10387"
out=tests/data/realsense
mkdir -p "$out"
common=(--omega-n 22.7 --xi 0.02 --duration 3.5 --distance 0.9 --crop 234,178,44,56 --seed 5 --quiet)
for name in synth_depth synth_depth_colour; do
  rm -f "$out/$name.bag"
done
PYTHONPATH="$tmp:$PWD" .venv/bin/python -m slosh_cli synth "$out/synth_depth.bag" "${common[@]}"
PYTHONPATH="$tmp:$PWD" .venv/bin/python -m slosh_cli synth "$out/synth_depth_colour.bag" \
  "${common[@]}" --with-colour
ls -l "$out"
