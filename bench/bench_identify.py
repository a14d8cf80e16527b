"""Accuracy and speed of `slosh identify` on synthetic Kinect-v2-like recordings (`slosh synth`).

    .venv/bin/python bench/bench_identify.py accuracy [--quick] [--seeds N] [--no-shake]
    .venv/bin/python bench/bench_identify.py speed [--frames 300 900] [--baseline DIR]
        [--repeats 3] [--kinds folder db3]
    .venv/bin/python bench/bench_identify.py record-length

accuracy: renders at 0.7 and 0.9 m, xi 0.005 / 0.02 / 0.05, camera tilted 0 and 40 deg, each
without and with a hand shake that moves the glass across the image (`slosh synth --shake-move`:
8 cm, 5 periods, then put down 3.6 cm from where it stood), each identified with the ROI given
(the renderer's true disc where the glass finally stands) and found automatically; targets omega_n within 0.5 %, xi within 10 %. Decay
length: 2 time constants 2/(xi omega_n), 6-20 s. --quick: 0.8 m, xi 0.02 only.
speed: end-to-end frames/s of the `slosh identify REC -o m.yaml` command (process start, decode,
ROI, planes, fit, model written) on 512x424 frames at 30 fps (default 300 frames, 10 s), as a
folder of PNGs and as a RealSense .db3 (written by librealsense's recorder), ROI automatic and
given, and the command's own internal figure; with --baseline DIR (a checkout of other code,
e.g. `git worktree add /tmp/base <commit>`) the same runs of that code, interleaved with this
code's so that both see the same load. A markdown table: best and median wall clock, median CPU
of the process tree, the load average.
record-length: Monte Carlo of the decay fit alone (no rendering) at the per-frame tilt noise the
renders show (~0.28 deg at 4 deg amplitude): sd(xi)/xi against the number of cycles recorded.
Everything goes through the real command line, run as subprocesses; figures are printed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = str(ROOT / ".venv" / "bin" / "python") if (ROOT / ".venv").is_dir() else sys.executable
OMEGA = 21.2326   # tank theory for the default glass (R = 40 mm, h = 80 mm)
HAND = (0.08, 5, "0.03,-0.02")  # hand shake: up to 8 cm for 5 periods, put down 3.6 cm away
TARGET_W, TARGET_XI = 0.5, 10.0   # %


def _tree_cpu(root: int, seen: dict[int, float]) -> None:
    """Record the CPU time (user + system, s) of ``root`` and its live descendants in ``seen``
    (Linux /proc; a process's last sample before it exits is kept)."""
    tick = os.sysconf("SC_CLK_TCK")
    stack = [root]
    while stack:
        pid = stack.pop()
        try:
            with open(f"/proc/{pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            seen[pid] = (int(fields[11]) + int(fields[12])) / tick
            for task in os.listdir(f"/proc/{pid}/task"):
                with open(f"/proc/{pid}/task/{task}/children") as f:
                    stack += [int(c) for c in f.read().split()]
        except (OSError, IndexError, ValueError):
            continue


def timed(cmd: list[str], env=None, cwd=None) -> tuple[float, float, str, str, int]:
    """Run ``cmd``: wall clock s, CPU s of its whole process tree, stdout, stderr, exit code.
    The CPU is the larger of the child's rusage (itself and the descendants it waited for) and
    the sum over the tree sampled from /proc every 20 ms (processes that are not waited for,
    e.g. a forkserver's workers, are missed by the first)."""
    import resource
    import threading

    seen: dict[int, float] = {}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=cwd)
    done = threading.Event()

    def sample() -> None:
        while not done.is_set():
            _tree_cpu(proc.pid, seen)
            done.wait(0.02)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    out, err = proc.communicate()
    wall = time.perf_counter() - t0
    done.set()
    sampler.join()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    waited = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, max(waited, sum(seen.values())), out, err, proc.returncode


def cli(code: str | None = None) -> tuple[list[str], dict, str]:
    """The command line, environment and working folder that run the CLI of ``code`` (a source
    folder; default: this checkout), whatever is installed in the interpreter."""
    code = str(code or ROOT)
    # run from the code's folder: `python -m` puts the working folder first on the path
    return [PYTHON, "-m", "slosh_cli"], {**os.environ, "PYTHONPATH": code}, code


def sh(*args, code: str | None = None) -> dict:
    """Run the CLI (of ``code``, a source folder, if given; else this checkout)."""
    cmd, env, cwd = cli(code)
    r = subprocess.run([*cmd, *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd)
    if r.returncode != 0:
        return {"error": r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"}
    return json.loads(r.stdout) if r.stdout.strip().startswith("{") else {}


def accuracy(quick: bool, seeds: int, shakes: list[bool], code: str | None = None) -> int:
    dists = [0.7, 0.9]
    xis = [0.005, 0.02, 0.05]
    tilts = [0.0, 40.0]
    if quick:
        dists, xis, tilts = [0.8], [0.02], [0.0, 40.0]
    # every render gets its own seed, so the cases' noise is independent (the unshaken cases keep
    # the seeds they had before hand shakes were added)
    plain = [(d, z, tl, False) for d in dists for z in xis for tl in tilts]
    shaken = [(d, z, tl, True) for d in dists for z in xis for tl in tilts]
    cases = []
    for block, base in ((plain, 100), (shaken, 500)):
        if block[0][3] not in shakes:
            continue
        cases += [(d, z, tl, sk, base + i) for i, (d, z, tl, sk, _) in
                  enumerate((*c, s) for c in block for s in range(seeds))]
    tmp = Path(tempfile.mkdtemp(prefix="bench_identify_"))

    def one(case):
        d, z, tl, shake, seed = case
        decay = min(max(2.0 / (z * OMEGA), 6.0), 20.0)
        rec = tmp / f"d{d}_z{z}_t{tl}_h{int(shake)}_s{seed}"
        hand = []
        excite = 2
        if shake:
            hand = ["--shake-move", HAND[0], "--shake-cycles", HAND[1], "--shake-end", HAND[2]]
            excite = HAND[1]
        summ = sh("synth", rec, "--omega-n", OMEGA, "--xi", z, "--distance", d, "--camera-tilt-deg",
                  tl, "--duration", round(decay + 1.1 + (excite - 2) * 2 * math.pi / OMEGA, 2),
                  "--seed", seed, "--json", "--quiet", *hand)
        roi = ",".join(f"{v:.3f}" for v in summ["roi_circle"])
        out = []
        for mode, extra in (("given", ["--roi", roi]), ("auto", [])):
            res = sh("identify", rec, "--json", "--quiet", "--jobs", 1, *extra, code=code)
            out.append((case, mode, res))
        subprocess.run(["rm", "-rf", str(rec)])
        return out

    t0 = time.perf_counter()
    with ThreadPoolExecutor(2) as ex:
        rows = [r for res in ex.map(one, cases) for r in res]
    print(f"# accuracy: omega_n true {OMEGA} rad/s; {len(rows)} identifications in "
          f"{time.perf_counter() - t0:.0f} s")
    print(f"{'dist_m':>6} {'xi':>6} {'tilt':>5} {'shake':>5} {'seed':>4} {'roi':>5} | "
          f"{'omega_n':>8} {'err%':>6} {'sd%':>5} {'xi_fit':>8} {'err%':>6} {'sd%':>5} | "
          f"{'frames':>6} {'rej':>4} ok")
    worst: dict = {}
    fails = 0
    for (d, z, tl, shake, seed), mode, r in rows:
        hand = "hand" if shake else "-"
        if "error" in r:
            print(f"{d:6.2f} {z:6.3f} {tl:5.0f} {hand:>5} {seed:4d} {mode:>5} | ERROR {r['error']}")
            fails += 1
            continue
        ew = 100 * (r["omega_n"] / OMEGA - 1)
        ez = 100 * (r["xi"] / z - 1)
        ok = abs(ew) <= TARGET_W and abs(ez) <= TARGET_XI
        fails += not ok
        w0, z0 = worst.get(shake, (0.0, 0.0))
        worst[shake] = (max(w0, abs(ew)), max(z0, abs(ez)))
        print(f"{d:6.2f} {z:6.3f} {tl:5.0f} {hand:>5} {seed:4d} {mode:>5} | {r['omega_n']:8.4f} "
              f"{ew:+6.2f} {100 * r['omega_n_std'] / r['omega_n']:5.2f} {r['xi']:8.5f} {ez:+6.1f} "
              f"{100 * r['xi_std'] / r['xi']:5.1f} | {r['frames_used']:6d} "
              f"{r['frames_rejected']:4d} {'yes' if ok else 'NO'}")
    import numpy as np

    groups: dict = {}
    for (d, z, tl, shake, seed), mode, r in rows:
        if "error" not in r:
            groups.setdefault((d, z, tl, "hand" if shake else "none", mode), []).append(
                (100 * (r["omega_n"] / OMEGA - 1), 100 * r["omega_n_std"] / r["omega_n"],
                 100 * (r["xi"] / z - 1), 100 * r["xi_std"] / r["xi"],
                 100 * r.get("xi_std_iid", float("nan")) / r["xi"]))
    if seeds > 1:
        print("# over seeds: mean error, scatter (sd) and mean reported sd, in %; xi also the RMS "
              "error and the mean sd of s^2 (J^T J)^-1 alone (iid)")
        for key, vals in groups.items():
            v = np.array(vals)
            print(f"#   d={key[0]} xi={key[1]} tilt={key[2]:.0f} shake={key[3]} roi={key[4]}: "
                  "omega_n "
                  f"{v[:, 0].mean():+.3f} / {v[:, 0].std():.3f} / {v[:, 1].mean():.3f}; xi "
                  f"{v[:, 2].mean():+.1f} / {v[:, 2].std():.1f} / {v[:, 3].mean():.1f}, RMS "
                  f"{np.sqrt(np.mean(v[:, 2] ** 2)):.1f}, iid {v[:, 4].mean():.1f} (n={len(v)})")
    for shake, (ww, wz) in sorted(worst.items()):
        print(f"# {'hand shake' if shake else 'no shake'}: worst |omega_n error| {ww:.2f} % "
              f"(target {TARGET_W:g} %), worst |xi error| {wz:.1f} % (target {TARGET_XI:g} %)")
    print(f"# {fails} of {len(rows)} outside the targets")
    return 0 if fails == 0 else 1


def speed(frame_counts: list[int], baseline: str | None, repeats: int, kinds: list[str]) -> int:
    """End-to-end runs of `slosh identify REC -o MODEL --json --quiet` (this code and, with
    ``baseline``, the code in that folder, interleaved), as a markdown table."""
    import statistics

    tmp = Path(tempfile.mkdtemp(prefix="bench_speed_"))
    codes = [("this code", None)] + ([("baseline", baseline)] if baseline else [])
    for _, code in codes:   # as an installed package is: compiled once (a shell may set
        # PYTHONDONTWRITEBYTECODE, and every run would compile the package's modules again)
        subprocess.run([PYTHON, "-m", "compileall", "-q", str(Path(code or ROOT) / "slosh_cli")],
                       check=False)
    rows = []
    t_start = time.perf_counter()
    for frames in frame_counts:
        dur = (frames - 1) / 30.0
        for kind in kinds:
            rec = tmp / (f"rec{frames}" + (".db3" if kind == "db3" else ""))
            summ = sh("synth", rec, "--omega-n", OMEGA, "--xi", 0.01, "--duration", round(dur, 3),
                      "--drop-frames", 0, "--json", "--quiet")
            if "error" in summ:
                print(f"speed: cannot write the {kind} recording: {summ['error']}")
                continue
            n = summ["frames"]
            for label, extra in (("auto", []), ("given", ["--roi", "256,203,10"])):
                runs: dict = {name: [] for name, _ in codes}
                for _ in range(repeats):   # interleaved: both codes see the same load
                    for name, code in codes:
                        cmd, env, cwd = cli(code)
                        wall, cpu, out, err, rc = timed(
                            [*cmd, "identify", str(rec), "-o", str(tmp / "m.yaml"), "--json",
                             "--quiet", *extra], env=env, cwd=cwd)
                        load = os.getloadavg()[0]
                        if rc != 0:
                            runs[name].append((None, err.strip().splitlines()[-1][:60]))
                        else:
                            runs[name].append(((wall, cpu, load), json.loads(out)))
                for name, _ in codes:
                    good = [r for r in runs[name] if r[0] is not None]
                    if not good:
                        rows.append((f"{n} {kind}", label, name, runs[name][0][1]))
                        continue
                    walls = sorted(r[0][0] for r in good)
                    cpus = sorted(r[0][1] for r in good)
                    loads = [r[0][2] for r in good]
                    internal = statistics.median(r[1]["timing_s"]["frames_per_s"] for r in good)
                    rows.append((f"{n} {kind}", label, name,
                                 f"{walls[0]:.2f} | {n / walls[0]:.0f} | "
                                 f"{statistics.median(walls):.2f} | {statistics.median(cpus):.2f}"
                                 f" | {internal:.0f} | {min(loads):.1f}-{max(loads):.1f}"))
            subprocess.run(["rm", "-rf", str(rec)])
    print(f"# `slosh identify REC -o m.yaml --json --quiet`, end to end (process start to exit), "
          f"{repeats} runs each, interleaved; {time.perf_counter() - t_start:.0f} s; "
          f"{os.cpu_count()} cores")
    print("| recording | ROI | code | best wall s | frames/s (best) | median wall s | "
          "median CPU s | internal frames/s | load average |")
    print("|---|---|---|---|---|---|---|---|---|")
    for rec, roi, name, cells in rows:
        print(f"| {rec} | {roi} | {name} | {cells} |")
    subprocess.run(["rm", "-rf", str(tmp)])
    return 0


def record_length() -> int:
    import numpy as np

    sys.path.insert(0, str(ROOT))
    from slosh_cli.core.identify.decay_fit import fit_decay

    rng = np.random.default_rng(0)
    noise = math.radians(0.28)
    amp = math.radians(4.0)
    print("# sd(xi)/xi and mean error from 12 noise draws: 4 deg start amplitude, 0.28 deg "
          "per-frame noise per component, 30 Hz, 3.38 Hz")
    print(f"{'xi':>6} {'cycles':>6} {'seconds':>7} {'amp_end':>7} | {'sd%':>6} {'bias%':>6}")
    for z in (0.005, 0.01, 0.02, 0.05):
        for cyc in (10, 20, 40, 80):
            dur = cyc * 2 * math.pi / OMEGA
            if z * OMEGA * dur > 6 and cyc > 10:
                continue   # decayed into the noise long before
            est = []
            for _ in range(12):
                t = np.arange(0, dur + 1.5, 1 / 30) + rng.normal(0, 0.002, int((dur + 1.5) * 30) + 1)[
                    : len(np.arange(0, dur + 1.5, 1 / 30))]
                t = np.sort(t)
                s = t - 1.5
                e = np.where(s > 0, np.exp(-z * OMEGA * s), 0)
                ph = OMEGA * math.sqrt(1 - z * z) * s
                y = np.stack([amp * 0.87 * e * np.cos(ph), amp * 0.5 * e * np.cos(ph)], 1)
                y[s <= 0] = rng.normal(0, amp * 0.3, ((s <= 0).sum(), 2))
                y += rng.normal(0, noise, y.shape)
                try:
                    est.append(fit_decay(t, y).xi)
                except Exception:
                    pass
            est = np.array(est)
            print(f"{z:6.3f} {cyc:6d} {dur:7.1f} {math.exp(-z * OMEGA * dur):7.2f} | "
                  f"{100 * est.std() / z:6.1f} {100 * (est.mean() / z - 1):+6.1f}")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["accuracy", "speed", "record-length"])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--frames", type=int, nargs="+", default=[300],
                    help="speed: recording lengths in frames at 30 fps (default 300: 10 s)")
    ap.add_argument("--repeats", type=int, default=3, help="speed: runs per case and code")
    ap.add_argument("--kinds", nargs="+", default=["folder", "db3"], choices=["folder", "db3"],
                    help="speed: recording formats")
    ap.add_argument("--baseline", default=None, metavar="DIR",
                    help="speed: also time the code in DIR (a source checkout)")
    ap.add_argument("--code", default=None, metavar="DIR",
                    help="accuracy: identify with the code in DIR (renders with this checkout's)")
    ap.add_argument("--no-shake", action="store_true", help="accuracy: only the unshaken renders")
    ap.add_argument("--shake-only", action="store_true", help="accuracy: only the hand shakes")
    a = ap.parse_args()
    if a.what == "accuracy":
        shakes = [False] if a.no_shake else [True] if a.shake_only else [False, True]
        return accuracy(a.quick, a.seeds, shakes, a.code)
    if a.what == "speed":
        return speed(a.frames, a.baseline, a.repeats, a.kinds)
    return record_length()


if __name__ == "__main__":
    sys.exit(main())
