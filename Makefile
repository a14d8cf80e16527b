# Every target does its own set-up first (scripts/setup.sh is idempotent).
.PHONY: setup demo test test-all bench clean

setup:
	@bash scripts/setup.sh

demo: setup
	.venv/bin/slosh verify data/sample_traj.csv --plot out/verify.png

test: setup
	.venv/bin/python -m pytest -q -n 2 -m "not slow"

test-all: setup
	.venv/bin/python -m pytest -q -n 2

bench: setup
	.venv/bin/python bench/run_all.py

clean:
	rm -rf out .pytest_cache
