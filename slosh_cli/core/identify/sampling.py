"""Whether a recording's frame rate tells the slosh found from its aliases.

Frames taken ``fs`` times a second cannot tell an oscillation at ``f`` from one at
``|k fs - f|`` or ``k fs + f`` (k = 1, 2, ...): the samples are the same (aliasing; Oppenheim and
Schafer, *Discrete-Time Signal Processing*, sampling of continuous-time signals). The decay fit
then finds the alias below the Nyquist limit ``fs / 2`` with a tiny standard error, a confidently
wrong omega_n (and a xi scaled by the same factor, xi omega being what decays). Timestamp jitter
does not rescue it. So:

* tank theory (the container given) matching the slosh found, and no alias nearly as well:
  accepted;
* an alias that tank theory matches better than the slosh found, or as well (within twice the
  slosh found's distance): refused, the recording is too slow for this container;
* without tank theory, a slosh found with fewer than :data:`MIN_FRAMES_PER_PERIOD` frames per
  period, so near the Nyquist limit that it and its first alias are alike, when that alias is
  a plausible slosh too: refused;
* an alias that is still a plausible slosh of a container (below :data:`SLOSH_MAX_HZ`): a
  warning naming it; a frame rate above twice the slosh frequency (30 fps for a glass) rules it
  out;
* tank theory matching neither the slosh found nor an alias: a warning (a wrong radius or
  fill, a container that is no cylinder, or a slosh faster than any alias considered).
"""

from __future__ import annotations

import math

import numpy as np

from slosh_cli.errors import IdentificationError

MIN_FRAMES_PER_PERIOD = 2.5
"""Frames per slosh period below which the slosh found is too near the Nyquist limit (2) to be
told from its first alias (``fs - f``, as near on the other side) without tank theory."""
SLOSH_MAX_HZ = 7.0
"""Hz: the first sloshing mode of an upright cylinder is below sqrt(xi11 g / R) / (2 pi)
(tank theory, core/liquid/tank.py: tanh < 1), 6.8 Hz for a radius of 1 cm, the smallest container
considered: an alias above this is not a slosh."""
THEORY_MATCH = 0.15
"""Relative distance within which a frequency matches tank theory's (the fill and radius are
measured by hand; identified/theory is 0.97-1.03 on the shipped and test recordings)."""


def frame_rate(t: np.ndarray) -> float:
    """Frames per second: the inverse of the median step (dropped frames do not move it)."""
    return float(1.0 / np.median(np.diff(np.asarray(t, dtype=float))))


def aliases(f: float, fs: float, f_max: float = SLOSH_MAX_HZ) -> tuple[float, ...]:
    """The frequencies (Hz) below ``f_max`` that frames at ``fs`` cannot tell from ``f``."""
    out = []
    for k in range(1, int(f_max / fs) + 2):
        for g in (k * fs - f, k * fs + f):
            if 0 < g < f_max and not math.isclose(g, f, rel_tol=1e-9):
                out.append(g)
    return tuple(sorted(out))


def check_sampling(t: np.ndarray, omega: float, expected_omega: float | None = None
                   ) -> tuple[str, ...]:
    """The warnings for the slosh ``omega`` (rad/s) found in frames at times ``t`` (s), or an
    IdentificationError if the frames cannot tell it from an alias (see the module docstring);
    ``expected_omega``: tank theory's (None: no container given)."""
    fs = frame_rate(t)
    f = omega / (2 * math.pi)
    near = aliases(f, fs)
    theory: tuple[str, ...] = ()
    if expected_omega is not None:
        fe = expected_omega / (2 * math.pi)
        off = {g: abs(g - fe) / fe for g in (f, *near)}
        best = min(off, key=off.get)
        if off[best] < THEORY_MATCH and best != f:
            raise IdentificationError(
                f"the slosh found ({f:.3f} Hz, omega_n {omega:.3f} rad/s) cannot be told from "
                f"its alias at {best:.3f} Hz, which tank theory's {fe:.3f} Hz matches better: "
                f"{fs:.3g} frames/s show both alike; record at {_fps_needed(max(fe, best))} "
                "frames/s or more")
        if off[f] < THEORY_MATCH:
            # near the Nyquist limit the slosh found and its first alias flank fs/2 closely:
            # there an alias inside the band or less than twice as far as the slosh found is a
            # rival; elsewhere one inside the band and less than twice as far
            strict = fs / f < MIN_FRAMES_PER_PERIOD
            reach = (max if strict else min)(THEORY_MATCH, 2 * off[f])
            rival = [g for g in near if off[g] < reach]
            if not rival:
                return ()      # tank theory confirms the slosh found, and no alias as well
            raise IdentificationError(
                f"the slosh found ({f:.3f} Hz) and its alias at {rival[0]:.3f} Hz are both near "
                f"tank theory's {fe:.3f} Hz, and {fs:.3g} frames/s show them alike; record at "
                f"{_fps_needed(max(f, rival[0]))} frames/s or more")
        theory = (f"the omega_n found is {omega / expected_omega:.2f} x tank theory's "
                  f"({expected_omega:.2f} rad/s): check the container's radius and fill, and "
                  f"that the frame rate ({fs:.3g} frames/s) is over four times the slosh's",)
    if not near:
        return theory      # every alias is faster than a container sloshes
    per_period = fs / f
    if per_period < MIN_FRAMES_PER_PERIOD:
        hint = ("" if expected_omega is not None else
                "give the container (--radius, --fill) to tell them apart, or ")
        raise IdentificationError(
            f"the slosh found ({f:.3f} Hz) is sampled only {per_period:.2f} times per period at "
            f"{fs:.3g} frames/s: so near the Nyquist limit ({fs / 2:.3g} Hz) it cannot be told "
            f"from its alias at {fs - f:.3f} Hz; {hint}record at "
            f"{_fps_needed(max(f, fs - f))} frames/s or more")
    listed = ", ".join(f"{2 * math.pi * g:.2f}" for g in near)
    check = "" if theory else "check it against tank theory (--radius, --fill), or "
    return theory + (f"at {fs:.3g} frames/s a slosh at omega_n {listed} rad/s would look the "
                     f"same as the {omega:.2f} rad/s found (aliasing): {check}record at "
                     f"{_fps_needed(max(near))} frames/s or more",)


def _fps_needed(f: float) -> int:
    """A frame rate that samples ``f`` Hz at least four times a period, rounded up to 5 fps."""
    return int(5 * math.ceil(4 * f / 5))


__all__ = ["MIN_FRAMES_PER_PERIOD", "SLOSH_MAX_HZ", "aliases", "check_sampling", "frame_rate"]
