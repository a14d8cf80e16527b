"""Planning time of `slosh plan` (the default, certified minimum-time method) per benchmark path
and alpha_lim, beside a baseline tree measured in the same run.

Every run is a fresh `python -m slosh_cli plan PATH --alpha-lim A --method optimal --json` in a
subprocess (what a user waits for, interpreter start and imports included). Printed per run:
wall clock, CPU time of the child (user + system, from ``resource.getrusage``), the planned motion
time and whether it arrived, for this tree and for the baseline tree (``--baseline DIR``, e.g. a
``git worktree`` of the commit to compare with). The machine's load average is printed before
and after: on a shared machine the wall clock is inflated, the CPU time much less so.
Target: wall clock <= 10 s per run on an unloaded 2-core machine.

    .venv/bin/python bench/bench_plan_time.py --baseline /tmp/base
    .venv/bin/python bench/bench_plan_time.py --paths arc,diagonal --alphas 10,5   # this tree only
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PATHS = ["straight", "l_shape", "lift_move_lower", "arc", "diagonal"]
ALPHAS = ["inf", "15", "10", "5"]


def run_once(tree: Path, path: str, alpha: str, timeout: float) -> dict:
    """One planning run of ``tree``'s code: wall clock, child CPU time, motion time."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "slosh_cli", "plan", str(ROOT / "bench" / "paths" / f"{path}.yaml"),
               "--alpha-lim", alpha, "--method", "optimal", "-o", str(Path(tmp) / "t.csv"),
               "--json", "--quiet"]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout,
                                  check=False, cwd=tmp)
        except subprocess.TimeoutExpired:
            return {"wall": time.perf_counter() - t0, "cpu": float("nan"), "motion": None,
                    "status": f"timeout {timeout:.0f} s"}
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    motion, status = None, f"exit {proc.returncode}"
    if proc.returncode == 0:
        out = json.loads(proc.stdout)
        motion = out["motion_time_s"]
        status = "ok" if all(s["arrived"] for s in out["stops"]) else "not arrived"
    return {"wall": wall, "cpu": cpu, "motion": motion, "status": status}


def _fmt(r: dict | None) -> str:
    if r is None:
        return f"{'':>28}"
    motion = "-" if r["motion"] is None else f"{r['motion']:.3f}"
    return f"{r['wall']:7.1f} {r['cpu']:7.1f} {motion:>7} {r['status']:>5}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", default=",".join(PATHS))
    ap.add_argument("--alphas", default=",".join(ALPHAS), help="deg, 'inf' for no limit")
    ap.add_argument("--baseline", type=Path, default=None, help="tree of the code to compare with")
    ap.add_argument("--timeout", type=float, default=600.0, help="s per run")
    ap.add_argument("--json", dest="json_out", type=Path, default=None)
    args = ap.parse_args()
    print(f"load average at start: {os.getloadavg()}  ({os.cpu_count()} cores)")
    print(f"{'path':<16} {'alpha':>5} | {'this tree: wall_s cpu_s motion_s':>32} | "
          f"{'baseline: wall_s cpu_s motion_s':>32}")
    rows = []
    for path in args.paths.split(","):
        for alpha in args.alphas.split(","):
            new = run_once(ROOT, path, alpha, args.timeout)
            base = None if args.baseline is None else run_once(args.baseline, path, alpha,
                                                                args.timeout)
            rows.append({"path": path, "alpha_lim_deg": alpha, "new": new, "baseline": base})
            print(f"{path:<16} {alpha:>5} | {_fmt(new):>32} | {_fmt(base):>32}", flush=True)
    walls = [r["new"]["wall"] for r in rows]
    cpus = [r["new"]["cpu"] for r in rows]
    print(f"this tree: worst wall {max(walls):.1f} s, worst CPU {max(cpus):.1f} s")
    if args.baseline is not None:
        bw = [r["baseline"]["wall"] for r in rows]
        bc = [r["baseline"]["cpu"] for r in rows]
        print(f"baseline:  worst wall {max(bw):.1f} s, worst CPU {max(bc):.1f} s")
    print(f"load average at end: {os.getloadavg()}")
    if args.json_out is not None:
        args.json_out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
