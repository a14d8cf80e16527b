"""The printed resolution of a column of numbers: how far each value may be from the number the
writer had, the noise model of the consistency checks (:mod:`.consistency`), the rest check at
the end (:func:`.pivot.end_slope_bound`) and the joint checks (:mod:`.joint_limits`).

A column is printed in one of two ways, and the values alone say which:

* **fixed decimals** (``%.6f``, most CSV writers): every value is a multiple of 10^-d;
* **significant digits** (``%.6g``, ``%e``, C++ ``ostream``'s default of 6 digits): every value
  has at most S significant digits, so its step grows with its magnitude. A column that spans
  decades then has small values with many decimals (1.23457e-05) beside large ones with few
  (0.123457); taking the smallest value's step for the whole column would claim the large values
  exact to 1e-10 when they are exact to 5e-7, and the checks would refuse a consistent file.

Both models fit any column; the one that explains more of its distinct values with their full
digits is the printer (a fixed-decimal column uses all d decimals on about 9 values in 10; a
significant-digit column uses all S digits on about 9 in 10, but all d decimals only in its
smallest decade), provided values have at least :data:`MIN_SIGNIFICANT` digits. The column's
resolution is that model's coarsest step: exact to half of it is
then true of every value, whichever of the two printed it (``tests/test_resolution.py`` checks
this on generated columns).
"""

from __future__ import annotations

import numpy as np

MIN_STEP_FOR_INTEGERS = 1e-3
"""The step taken for a column of integers: integers say nothing about a column's resolution
(a coordinate that stays at 0 or a joint at 90 deg), so they are not taken as printed to 1."""

MIN_SIGNIFICANT = 3
"""The fewest significant digits read as a significant-digit printer: values of one or two
digits (1, 0.9, 0.25) are short numbers, not evidence of ``%.2g``."""

_MAX_DIGITS = 15
"""Beyond this many significant digits a value is taken as printed in full (float64 rounding).
15 is C's DBL_DIG (``%.15g``, ``setprecision(15)``, a spreadsheet's 15 digits), which must be
read as 15 digits (half a step of 10^(e-14), 5 times float64's rounding); at 15 digits the test
of a multiple passes for any double, so a value printed in full is read as 15 digits too, a
step ~20 times its float64 rounding: coarser, never finer."""


def column_resolution(values: np.ndarray, printed: float | None = None) -> float:
    """The step a column was printed with, in its units: each value is exact to half of it.

    Fixed decimals: 10^-d for the fewest decimals d that print every value (1e-3 for a column of
    integers, :data:`MIN_STEP_FOR_INTEGERS`). Significant digits (see the module docstring):
    10^(e - S + 1) for the largest value's decimal exponent e and S the most significant digits
    any value has. Full precision (repr, ``%.17g``): the float64 rounding of the largest value.

    ``printed``: the coarsest step the column's text shows (its reader's, e.g. 1e-10 for cells
    written ``0.0300000000``), in the same units; the result is at most that. The values alone
    cannot tell 0.03 printed with 10 decimals from 0.03 printed with 2: a velocity column of a
    bang-bang motion whose values are all round (multiples of 0.03 m/s) would be read as exact
    to 5 mm/s, and its zero rows as a container that may still move.
    """
    step = _inferred(values)
    if printed is None or not printed > 0:
        return step
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v)]
    big = float(np.max(v, initial=0.0))
    floor = 4.0 * np.finfo(float).eps * max(big, 1e-300)
    if np.all(v == np.round(v)):
        # integers: the values say nothing of the step (MIN_STEP_FOR_INTEGERS is a guess), the
        # text does: 800 in mm is exact to 0.5 mm, 0.00 to 0.005; only a column of zeros printed
        # as integers ("0", what writers print for an exact zero) keeps the guess
        if big == 0.0 and printed >= 1.0:
            return step
        return max(float(printed), floor)
    return max(min(step, float(printed)), floor)


def _inferred(values: np.ndarray) -> float:
    """:func:`column_resolution` from the values alone."""
    v = np.unique(np.abs(np.asarray(values, dtype=float).ravel()))
    v = v[np.isfinite(v) & (v > 0)]
    big = float(v[-1]) if v.size else 0.0
    floor = 4.0 * np.finfo(float).eps * max(big, 1e-300)
    if v.size == 0:
        return max(MIN_STEP_FOR_INTEGERS, floor)
    exponent, digits = _digits(v)
    if np.any(digits > _MAX_DIGITS):
        return floor
    decimals = digits - 1 - exponent
    d_fixed = int(decimals.max())
    if d_fixed <= 0:
        return max(MIN_STEP_FOR_INTEGERS, floor)
    s_max = int(digits.max())
    fixed_share = np.mean(decimals == d_fixed)
    sig_share = np.mean(digits == s_max)
    fixed = 10.0 ** -d_fixed
    sig = 10.0 ** (int(exponent.max()) - s_max + 1)
    if s_max < MIN_SIGNIFICANT or fixed_share > sig_share:
        step = fixed
    elif sig_share > fixed_share:
        step = sig
    else:   # as many values explained either way: the coarser step holds under both
        step = max(fixed, sig)
    return max(step, floor)


def _digits(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per positive value, its decimal exponent e (v = m 10^e, 1 <= m < 10) and the fewest
    significant digits that print it, searched up to :data:`_MAX_DIGITS`; a value that needs
    more (or too small to scale, below 1e-290) gets ``_MAX_DIGITS + 1``: printed in full."""
    exponent = np.floor(np.log10(v)).astype(int)
    tiny = exponent < -290
    exponent[tiny] = 0
    m = v / 10.0**exponent
    exponent += (m >= 10).astype(int) - (m < 1).astype(int)   # log10's rounding at a power
    m = np.where(m >= 10, m / 10, np.where(m < 1, m * 10, m))
    digits = np.full(v.size, _MAX_DIGITS + 1, dtype=int)
    todo = ~tiny
    for k in range(1, _MAX_DIGITS + 1):
        scaled = m[todo] * 10.0 ** (k - 1)
        hit = np.abs(scaled - np.round(scaled)) <= 1e-6 + 8 * np.finfo(float).eps * scaled
        idx = np.nonzero(todo)[0][hit]
        digits[idx] = k
        todo[idx] = False
        if not todo.any():
            break
    return exponent, digits


def varying_resolution(values: np.ndarray, steps: np.ndarray | None = None) -> np.ndarray:
    """Per column, its printed step (``steps`` if its reader found them, else
    :func:`column_resolution`), 0 for a column of one value: a file that prints the same number
    on every row says that coordinate does not change (its rounding is the same on every row and
    cancels in every difference)."""
    v = np.asarray(values, dtype=float)
    varying = np.ptp(v, axis=0) > 0
    if steps is not None:
        return np.where(varying, np.asarray(steps, dtype=float).ravel(), 0.0)
    return np.array([column_resolution(c) if var else 0.0 for c, var in zip(v.T, varying)])


def column_steps(values: np.ndarray, known: np.ndarray | None = None) -> np.ndarray:
    """Per column of ``values`` (N, k) or (N,), its step: ``known`` (its reader's) if given,
    else :func:`column_resolution` of the column's values."""
    v = np.asarray(values, dtype=float)
    v = v[:, None] if v.ndim == 1 else v
    if known is not None:
        return np.asarray(known, dtype=float).reshape(v.shape[1])
    return np.array([column_resolution(v[:, j]) for j in range(v.shape[1])])


def steps_of(traj, name: str) -> np.ndarray:
    """Per column of the trajectory's array ``name``, its step: the one its reader found
    (``Trajectory.steps``), else :func:`column_resolution` of the values."""
    return column_steps(getattr(traj, name), traj.steps.get(name) if traj.steps else None)


def step_of(traj, name: str, differences: bool = False) -> float:
    """One step for the whole array: the coarsest its reader found over its columns (with
    ``differences``, over the columns that vary: a constant column's rounding cancels in every
    difference of it), else :func:`column_resolution` of all its values together."""
    v = np.asarray(getattr(traj, name), dtype=float)
    stored = traj.steps.get(name) if traj.steps else None
    if stored is None:
        return column_resolution(v)
    stored = np.asarray(stored, dtype=float).ravel()
    varying = np.ptp(v[:, None] if v.ndim == 1 else v, axis=0) > 0
    if differences and varying.any():
        return float(np.max(stored[varying]))
    return float(np.max(stored))


def kinematic_steps(robot, q: np.ndarray, q_steps: np.ndarray) -> np.ndarray:
    """Per axis, how far the container may be from the positions a joint file's forward
    kinematics gives, for the joints' printed rounding (each joint exact to half its step):
    |J_p| times the steps, the largest over the first three and the last four samples, where
    the rest checks look (:func:`slosh_cli.core.certify.pivot.end_slope_bound`)."""
    n = len(q)
    rows = sorted({0, 1, 2, n - 4, n - 3, n - 2, n - 1} & set(range(n)))
    jp = [np.abs(robot.frame_state(q[k]).jacobian[:3]) @ np.asarray(q_steps) for k in rows]
    return np.max(jp, axis=0)
