"""core/baselines/toppra_import.py: toppra without matplotlib, and matplotlib still real after."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}).stdout


def test_toppra_loads_without_matplotlib_and_a_later_import_gets_the_real_one():
    out = _run(
        "import sys\n"
        "from slosh_cli.core.baselines.toppra_import import import_toppra\n"
        "t = import_toppra()\n"
        "print(not any(m.split('.')[0] == 'matplotlib' for m in sys.modules))\n"
        "import matplotlib.pyplot as plt\n"
        "print(type(plt).__name__, hasattr(plt, 'subplots'))\n"
        "import toppra.algorithm.algorithm as a\n"
        "print(a.plt.subplots is plt.subplots)\n")
    assert out.split() == ["True", "module", "True", "True"]


def test_the_timing_is_the_same_with_the_stand_in():
    """A TOPP-RA timing through the stand-in import equals one with matplotlib loaded first."""
    code = ("{pre}\nimport numpy as np\nfrom slosh_cli.core.baselines.toppra import toppra_segment\n"
            "r = toppra_segment(np.array([[0, 0, 0.4], [0.2, 0.1, 0.4], [0.4, 0, 0.4]]), 1.0, 5.0, 0.2)\n"
            "print(repr(r.time))")
    assert _run(code.format(pre="")) == _run(code.format(pre="import matplotlib.pyplot"))
