# Every target does its own set-up first (scripts/setup.sh is idempotent).
.PHONY: setup demo test test-all bench clean

setup:
	@bash scripts/setup.sh

# identify the liquid from the shipped (synthetic) recording, plan the sample path with it,
# certify the result; everything lands in out/.
demo: setup
	mkdir -p out
	.venv/bin/slosh identify data/sample_recording -o out/model.yaml --alpha-out out/alpha.csv --plot out/identify.png
	.venv/bin/slosh plan data/sample_path.yaml --model out/model.yaml -o out/traj.csv --rapid out/traj.mod --plot out/plan.png
	.venv/bin/slosh verify out/traj.csv --plot out/verify.png

test: setup
	.venv/bin/python -m pytest -q -n 2 -m "not slow"

test-all: setup
	.venv/bin/python -m pytest -q -n 2

# the quick figures quoted in BENCHMARKS.md (bench_baselines.py, ~1 h, is run by hand)
bench: setup
	.venv/bin/python bench/bench_verify.py
	.venv/bin/python bench/bench_bound.py
	.venv/bin/python bench/bench_plan.py --variants consistent/envelope
	.venv/bin/python bench/bench_identify.py accuracy --quick

clean:
	rm -rf out .pytest_cache
