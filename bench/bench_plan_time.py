"""Planning time of `slosh plan` (the default, certified minimum-time method) per benchmark path
and alpha_lim, beside a baseline tree measured in the same run.

Every run is a fresh `python -m slosh_cli plan PATH --alpha-lim A --json` in a subprocess (what a
user waits for, interpreter start and imports included), for this tree and, interleaved row by
row (which tree runs first alternates), for the baseline: the files of ``--baseline-commit``
(``git archive`` under /tmp on first use; each tree runs on its own PYTHONPATH) or the tree given
with ``--baseline DIR``. Printed per run: wall clock, CPU time of the child (user + system,
``resource.getrusage``), the planned motion time and whether every stop was reached; then the
same as a markdown table to paste into BENCHMARKS.md. The load average is printed before and
after: on a shared machine the wall clock is inflated, the CPU time much less so.
Target: wall clock <= 10 s per run on an unloaded 2-core machine.

    .venv/bin/python bench/bench_plan_time.py                      # all paths x none,15,10,5
    .venv/bin/python bench/bench_plan_time.py --no-baseline        # this tree only
    .venv/bin/python bench/bench_plan_time.py --paths arc --alphas 5 --dense 10,50
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PATHS = ["straight", "l_shape", "lift_move_lower", "arc", "diagonal"]
ALPHAS = ["none", "15", "10", "5"]
BASELINE_COMMIT = "66e953b"
"""The code before the planning-time work of this benchmark's last table (BENCHMARKS.md)."""


def baseline_tree(commit: str) -> Path:
    """The files of ``commit`` under /tmp (``git archive``, made once and reused; the repository
    itself is left as it is)."""
    tree = Path(tempfile.gettempdir()) / f"slosh_bench_base_{commit}"
    if not (tree / "slosh_cli").is_dir():
        tree.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    return tree


def dense_arc(k: int, out_dir: Path) -> Path:
    """bench/paths/arc.yaml with its 60 deg arc through ``k`` evenly spaced pass-through
    waypoints instead of 5 (the hostile-input case of many dense waypoints)."""
    text = (ROOT / "bench" / "paths" / "arc.yaml").read_text()
    head, rest = text.split("waypoints:\n", 1)
    tail = rest[rest.index("limits:"):]
    lines = ["waypoints:"]
    for i in range(1, k + 2):
        a = math.radians(30.0 - 60.0 * i / (k + 1))
        lines.append(f"- xyz: [{0.5 * math.cos(a):.5f}, {0.5 * math.sin(a):.5f}, 0.4]")
        if i <= k:
            lines.append("  pass: true")
    path = out_dir / f"arc_{k}_pass.yaml"
    path.write_text(head + "\n".join(lines) + "\n" + tail)
    return path


def run_once(tree: Path, path: Path, alpha: str, timeout: float) -> dict:
    """One planning run of ``tree``'s code: wall clock, child CPU time, motion time."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "slosh_cli", "plan", str(path),
               "--alpha-lim", "inf" if alpha == "none" else alpha, "--method", "optimal",
               "-o", str(Path(tmp) / "t.csv"), "--json", "--quiet"]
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
        return f"{'':>32}"
    motion = "-" if r["motion"] is None else f"{r['motion']:.3f}"
    return f"{r['wall']:7.1f} {r['cpu']:7.1f} {motion:>7} {r['status']:>8}"


def _cells(r: dict | None) -> str:
    if r is None:
        return ""
    motion = "-" if r["motion"] is None else f"{r['motion']:.3f}"
    if r["status"] not in ("ok",):
        motion += f" ({r['status']})"
    return f" {r['wall']:.1f} | {r['cpu']:.1f} | {motion} |"


def markdown(rows: list[dict], baseline: str | None) -> str:
    """The rows as a markdown table (this tree, then the baseline if any)."""
    head = "| path | α_lim ° | wall s | CPU s | motion s |"
    rule = "|---|---|---|---|---|"
    if baseline is not None:
        head += f" baseline ({baseline}): wall s | CPU s | motion s |"
        rule += "---|---|---|"
    out = [head, rule]
    for r in rows:
        out.append(f"| {r['path']} | {r['alpha_lim_deg']} |{_cells(r['new'])}"
                   f"{_cells(r['baseline'])}")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", default=",".join(PATHS), help="names in bench/paths ('' none)")
    ap.add_argument("--alphas", default=",".join(ALPHAS), help="deg, 'none' for no limit")
    ap.add_argument("--dense", default="", help="also the arc through K pass-through "
                    "waypoints, e.g. 10,50")
    ap.add_argument("--baseline", type=Path, default=None, help="tree of the code to compare with")
    ap.add_argument("--baseline-commit", default=BASELINE_COMMIT,
                    help="commit to compare with if --baseline is not given")
    ap.add_argument("--no-baseline", action="store_true", help="this tree only")
    ap.add_argument("--timeout", type=float, default=600.0, help="s per run")
    ap.add_argument("--json", dest="json_out", type=Path, default=None)
    args = ap.parse_args()
    base = None
    if not args.no_baseline:
        base = args.baseline if args.baseline is not None else baseline_tree(args.baseline_commit)
    label = None if base is None else (args.baseline_commit if args.baseline is None
                                       else str(base))
    tmp = Path(tempfile.mkdtemp(prefix="slosh_bench_plan_"))
    paths = [(p, ROOT / "bench" / "paths" / f"{p}.yaml") for p in args.paths.split(",") if p]
    paths += [(f"arc, {k} pass", dense_arc(int(k), tmp)) for k in args.dense.split(",") if k]
    load0 = os.getloadavg()
    print(f"load average at start: {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} "
          f"({os.cpu_count()} cores)")
    print(f"{'path':<16} {'alpha':>5} | {'this tree: wall_s cpu_s motion_s':>32} | "
          f"{'baseline: wall_s cpu_s motion_s':>32}")
    rows = []
    for name, path in paths:
        for alpha in args.alphas.split(","):
            order = [ROOT] if base is None else ([ROOT, base] if len(rows) % 2 == 0
                                                 else [base, ROOT])
            got = {tree: run_once(tree, path, alpha, args.timeout) for tree in order}
            new, old = got[ROOT], None if base is None else got[base]
            rows.append({"path": name, "alpha_lim_deg": alpha, "new": new, "baseline": old})
            print(f"{name:<16} {alpha:>5} | {_fmt(new):>32} | {_fmt(old):>32}", flush=True)
    for key, tag in (("new", "this tree"), ("baseline", "baseline ")):
        done = [r[key] for r in rows if r[key] is not None]
        if done:
            print(f"{tag}: worst wall {max(r['wall'] for r in done):.1f} s, worst CPU "
                  f"{max(r['cpu'] for r in done):.1f} s")
    load1 = os.getloadavg()
    print(f"load average at end: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}\n")
    print(markdown(rows, label))
    if args.json_out is not None:
        args.json_out.write_text(json.dumps({"load_start": load0, "load_end": load1,
                                             "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
