"""Loading the certificate's compiled kernels in the background while a plan is being solved.

The first call of a numba kernel in a process loads its cached machine code and numba's
registries: ~0.3 s for the linear recurrence (:mod:`.linear_response`) and about as much for
the nonlinear integrator (:mod:`slosh_cli.core.liquid.nonlinear_kernel`) on the 2-core
reference machine, paid when the first certificate is computed. A plan computes that
certificate only after seconds of SOCP solves, during which clarabel releases the interpreter
lock, so :func:`start` does the loading then, on a daemon thread, with two tiny calls. numba
compiles and loads under its own lock: a kernel the main thread calls meanwhile waits for the
load to finish, it does not load twice. Nothing else changes (the same kernels, the same
results); an error in the background is dropped, the main thread's own call raises it.
"""

from __future__ import annotations

import threading

import numpy as np


def _load() -> None:
    from scipy.interpolate import PPoly

    from slosh_cli.core.certify.linear_response import linear_on_grid
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.core.liquid.nonlinear import simulate_nonlinear

    model = LiquidModel(omega_n=20.0, xi=0.01)
    grid = np.array([0.0, 0.01, 0.02])
    acc = np.zeros((2, 3))
    linear_on_grid(model, grid, acc[:, :2], acc[:, :2])
    pieces = PPoly(np.zeros((2, 2, 3)), grid)
    simulate_nonlinear(model, pieces, grid)
    simulate_nonlinear(model, pieces, grid, omega=np.zeros((2, 3)))


def _quietly() -> None:
    try:
        _load()
    except Exception:  # noqa: BLE001 - an optimisation only: the real call reports it
        pass


def start() -> threading.Thread:
    """Start loading the kernels on a daemon thread (returned, e.g. to join in a test)."""
    thread = threading.Thread(target=_quietly, name="slosh-kernel-warm-up", daemon=True)
    thread.start()
    return thread
