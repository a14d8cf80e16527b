"""Soundness and looseness of `slosh verify` against the independent reference, over generated
trajectories (the generator and reference of tests/test_verify_differential.py).

Run: .venv/bin/python bench/bench_verify_reference.py [N]     (default N = 300; ~2 s per case)
Prints: the number of model certificates checked, how many are below the reference by more than
0.001 deg (the target: none) and the worst difference, and the looseness (certified / truth - 1)
for trajectories ending at rest: worst, 99th percentile and median, with the worst case's shape.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
import test_verify_differential as harness
from reference_sloshing import reference_maxima

from slosh_cli.core.certify.verify import certify


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    rows = []

    @settings(max_examples=n, derandomize=True, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(harness.cases())
    def run(case):
        cert = certify(case.traj, case.model, None, positions=case.positions)
        tail = 12 if cert.ends_at_rest else 0
        ref = reference_maxima(case.model.omega_n, case.model.xi, case.pieces, max_tail_periods=tail,
                               min_tail_periods=min(1, tail))
        for name in ("linear", "nonlinear"):
            truth = ref[name][0]
            rows.append((case.label, name, cert.ends_at_rest, cert.models[name].alpha_max, truth,
                         case.model.omega_n, case.model.xi))

    run()
    diff = np.array([r[3] - r[4] for r in rows])
    below = int(np.sum(diff < -math.radians(0.001)))
    print(f"{len(rows)} model certificates ({len(rows) // 2} generated trajectories): {below} below the "
          f"reference by more than 0.001 deg; smallest certified - truth {math.degrees(diff.min()):+.2e} deg")
    rest = [r for r in rows if r[2] and r[4] > math.radians(0.01)
            and not (r[1] == "nonlinear" and r[4] > math.radians(170))]
    loose = np.array([r[3] / r[4] - 1 for r in rest])
    k = int(np.argmax(loose))
    w = rest[k]
    print(f"looseness (ending at rest, truth > 0.01 deg, {len(rest)} certificates): worst "
          f"{100 * loose[k]:.3f} % ({w[0]}, {w[1]}, omega_n {w[5]:.1f}, xi {w[6]}: certified "
          f"{math.degrees(w[3]):.4f} vs {math.degrees(w[4]):.4f} deg), 99th percentile "
          f"{100 * np.percentile(loose, 99):.3f} %, median {100 * np.median(loose):.3f} %")


if __name__ == "__main__":
    main()
