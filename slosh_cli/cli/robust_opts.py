"""``verify``'s robust options: ``--omega-n LO:HI --xi LO:HI`` and ``--robust K``, and the report.

The box of liquids (:class:`slosh_cli.core.certify.robust.ParamBox`):

* ``--omega-n LO:HI --xi LO:HI``: the ranges as given (a single number is a zero-width range);
  the point model of the ordinary certificate is the box's centre.
* ``--robust K``: omega_n +- K omega_n_std and xi +- K xi_std from the model file's standard
  errors (``slosh identify`` writes them). A tank-theory model (``xi_is_estimate``, as
  ``slosh model`` writes) has no standard errors: its documented spreads, omega_n +- 2 % and
  xi +- 30 %, are used as the box whatever K (they are ranges, not standard errors).
"""

from __future__ import annotations

import math

import click

from slosh_cli.cli.options import NON_NEGATIVE
from slosh_cli.errors import InputError, shown
from slosh_cli.io.csv_table import parse_numbers

TANK_OMEGA_REL = 0.02
"""Spread of a tank-theory omega_n (first-mode formula of an upright cylinder), relative."""
TANK_XI_REL = 0.30
"""Spread of the Mikishev-Dorozhkin damping estimate, relative (NASA SP-106)."""


class NumberOrRange(click.ParamType):
    """A number ``W`` or a range ``LO:HI``: a float or a (lo, hi) tuple."""

    name = "W|LO:HI"

    def convert(self, value, param, ctx):
        if isinstance(value, (float, tuple)):
            return value
        text = str(value)
        vals = parse_numbers(text, sep=":")
        if vals is None or len(vals) > 2 or (len(vals) == 2 and not vals[0] <= vals[1]):
            self.fail(f"expected a number or a range LO:HI with LO <= HI, got {shown(text, 30)!r}",
                      param, ctx)
        return vals[0] if len(vals) == 1 else (vals[0], vals[1])


def liquid_range_options(f):
    """--model / --omega-n W|LO:HI / --xi W|LO:HI / --robust K."""
    f = click.option("--robust", "robust_k", type=NON_NEGATIVE, default=None, metavar="K",
                     help="Certify every liquid within K standard errors of the model file's omega_n "
                          "and xi (a tank-theory model: omega_n +-2 %, xi +-30 %).")(f)
    f = click.option("--xi", type=NumberOrRange(), default=None,
                     help="Damping ratio, or a range LO:HI to certify every value of.")(f)
    f = click.option("--omega-n", "omega_n", type=NumberOrRange(), default=None,
                     help="Natural frequency, rad/s, or a range LO:HI to certify every value of.")(f)
    f = click.option("--model", "model_path", type=click.Path(dir_okay=False), default=None,
                     help="Model file (model.yaml) with omega_n and xi.")(f)
    return f


def split_ranges(omega_n, xi):
    """(omega_n, xi, ranges): the point values for the model and ((lo, hi), (lo, hi)) or None."""
    if not isinstance(omega_n, tuple) and not isinstance(xi, tuple):
        return omega_n, xi, None
    if omega_n is None or xi is None:
        raise InputError("--omega-n and --xi go together: give both (rad/s, and the damping "
                         "ratio), or a model file", field="--omega-n/--xi")
    w = omega_n if isinstance(omega_n, tuple) else (omega_n, omega_n)
    z = xi if isinstance(xi, tuple) else (xi, xi)
    return 0.5 * (w[0] + w[1]), 0.5 * (z[0] + z[1]), (w, z)


def resolve_box(mf, ranges, robust_k):
    """The ParamBox of the flags, or None when neither ranges nor --robust were given."""
    from slosh_cli.core.certify.robust import ParamBox
    from slosh_cli.errors import ModelError

    if ranges is not None and robust_k is not None:
        raise click.UsageError("give either --omega-n LO:HI --xi LO:HI or --robust K, not both")
    if ranges is None and robust_k is None:
        return None
    if ranges is not None:
        (w_lo, w_hi), (z_lo, z_hi) = ranges
    else:
        m = mf.model
        if mf.omega_n_std is not None and mf.xi_std is not None:
            dw, dz = robust_k * mf.omega_n_std, robust_k * mf.xi_std
        elif mf.xi_is_estimate:
            dw, dz = TANK_OMEGA_REL * m.omega_n, TANK_XI_REL * m.xi
        else:
            raise InputError("--robust needs a model file with omega_n_std and xi_std (slosh identify "
                             "writes them) or a tank-theory model; or give --omega-n LO:HI --xi LO:HI",
                             field="robust")
        w_lo, w_hi, z_lo, z_hi = m.omega_n - dw, m.omega_n + dw, m.xi - dz, m.xi + dz
    try:
        return ParamBox(w_lo, w_hi, z_lo, z_hi)
    except ModelError as exc:   # the flags that gave the range, or K times the model's spread
        which = "xi" if str(exc).startswith("xi") else "omega_n"
        if ranges is not None:
            raise InputError(str(exc), field=f"--{which.replace('_', '-')}") from exc
        raise InputError(f"{exc}: --robust {robust_k:g} times the model's spread of {which} "
                         "reaches past it; give a smaller K or the range itself (--omega-n LO:HI "
                         "--xi LO:HI)", path=getattr(mf, "path", None), field="--robust") from exc


def robust_dict(rc) -> dict:
    deg = math.degrees
    b = rc.box
    return {
        "omega_n_range": [b.omega_lo, b.omega_hi],
        "xi_range": [b.xi_lo, b.xi_hi],
        "linear_bound_deg": deg(rc.linear_bound),
        "linear_worst_deg": deg(rc.linear_worst),
        "worst_omega_n": rc.omega_worst,
        "worst_xi": rc.xi_worst,
        "corner_worst_deg": deg(rc.corner_worst),
        "nonlinear_at_worst_deg": deg(rc.at_worst.nonlinear.alpha_max),
        "nonlinear_checked": {"liquids": "the linear model's worst and the box's 4 corners",
                              "max_deg": deg(rc.nonlinear_worst), "omega_n": rc.nonlinear_omega,
                              "xi": rc.nonlinear_xi, "bound_over_box": False},
        "liquids_evaluated": rc.cells,
        "converged": rc.converged,
        "pass": rc.passed,
    }


def print_robust(r: dict) -> None:
    w, z = r["omega_n_range"], r["xi_range"]
    click.echo(f"  robust: every liquid with omega_n in [{w[0]:.3f}, {w[1]:.3f}] rad/s, "
               f"xi in [{z[0]:.4f}, {z[1]:.4f}]")
    click.echo(f"    linear model: <= {r['linear_bound_deg']:.3f} deg for all of them (worst found "
               f"{r['linear_worst_deg']:.3f} deg at omega_n {r['worst_omega_n']:.3f}, xi "
               f"{r['worst_xi']:.4f}; corners {r['corner_worst_deg']:.3f} deg)")
    nl = r["nonlinear_checked"]
    click.echo(f"    nonlinear model at that liquid: {r['nonlinear_at_worst_deg']:.3f} deg; at it and "
               f"the 4 corners at most {nl['max_deg']:.3f} deg (omega_n {nl['omega_n']:.3f}, xi "
               f"{nl['xi']:.4f})")
    if not r["converged"]:
        click.echo("    (the bound did not reach its tolerance within the evaluation budget; it still holds)")
    res = {True: "PASS", False: "FAIL", None: "no limit"}[r["pass"]]
    click.echo(f"    robust result: {res}" + (
        " (the linear model for every liquid of the box; the nonlinear model at those 5 "
        "liquids only: certify another with --omega-n W --xi Z)" if r["pass"] else ""))


# -- plan / bound: a plan or bound for every liquid of a box ----------------------------------------
def box_options(f):
    """--robust K / --omega-n LO:HI / --xi LO:HI for ``slosh plan`` and ``slosh bound``."""
    f = click.option("--robust", "robust_k", type=NON_NEGATIVE, default=None,
                     metavar="K",
                     help="Plan for every liquid within K standard errors of the model's omega_n "
                          "and xi (a tank-theory model: omega_n +-2 %, xi +-30 %); the plan passes "
                          "'slosh verify --robust K'. See docs/robust.md.")(f)
    f = click.option("--xi", "box_xi", type=NumberOrRange(), default=None,
                     help="Damping ratio, or a range LO:HI to plan for every value of "
                          "(with --omega-n).")(f)
    f = click.option("--omega-n", "box_omega_n", type=NumberOrRange(), default=None,
                     help="Natural frequency, rad/s, or a range LO:HI to plan for every value of "
                          "(with --xi).")(f)
    return f


def spec_with_box(spec, model_file, omega_n, xi, robust_k):
    """(spec, box): the path problem with the liquid of the flags (``model_file``: a ``--model``
    file, else the path's own liquid) and the box of liquids to plan for (None: the model only).

    ``--omega-n/--xi`` replace the liquid (ranges: by the box's centre, as ``slosh verify``
    does); ``--robust K`` takes the box from the model's standard errors (:func:`resolve_box`).
    """
    import dataclasses

    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.io.model_file import ModelFile, liquid_problem

    if (omega_n is None) != (xi is None):
        raise InputError("--omega-n and --xi go together: give both (rad/s, and the damping "
                         "ratio), or a model file", field="--omega-n/--xi")
    w, z, ranges = split_ranges(omega_n, xi)
    if omega_n is not None:
        if model_file is not None:
            raise click.UsageError("give either --model or --omega-n/--xi, not both")
        if ranges is None:
            problem = liquid_problem(w, z)
            if problem is not None:
                raise InputError(problem[1], field="--" + problem[0].replace("_", "-"))
            model_file = ModelFile(model=LiquidModel(w, z), source="from flags")
    mf = model_file if model_file is not None else (spec.liquid_file or ModelFile(spec.liquid))
    box = resolve_box(mf, ranges, robust_k)
    liquid = mf.model if ranges is None else LiquidModel(w, z)
    return dataclasses.replace(spec, liquid=liquid), box


def box_dict(box, liquids) -> dict:
    """The box and the liquids a plan or bound was constrained at, for ``--json``."""
    return {"omega_n_range": [box.omega_lo, box.omega_hi], "xi_range": [box.xi_lo, box.xi_hi],
            "liquids": [[m.omega_n, m.xi] for m in liquids]}


def plan_robust(box, reference) -> dict:
    """A robust plan's part of ``slosh plan --json``: the box, the liquids its reference was
    planned for (besides the model) and that reference's robust certificate."""
    out = box_dict(box, reference.liquids)
    if reference.robust is not None:
        out["certificate"] = robust_dict(reference.robust)
    return out


def print_plan_robust(r: dict) -> None:
    w, z = r["omega_n_range"], r["xi_range"]
    line = (f"robust             every liquid with omega_n in [{w[0]:.3f}, {w[1]:.3f}] rad/s, xi in "
            f"[{z[0]:.4f}, {z[1]:.4f}]: planned at {len(r['liquids']) + 1} of them")
    c = r.get("certificate")
    if c is not None:
        line += (f"; reference <= {c['linear_bound_deg']:.3f} deg over the box (linear), "
                 f"{c['nonlinear_at_worst_deg']:.3f} deg nonlinear at its worst liquid")
    click.echo(line)


def bound_liquids(box, spec, frame_state) -> tuple:
    """The liquids ``slosh bound`` constrains besides the model: the plan's first grid
    (spaced for twice the path's kinematic minimum time; any liquids of the box keep the
    bound a lower bound, more of them make it tighter)."""
    import numpy as np

    from slosh_cli.core.min_time.certified_reference import HORIZON_FACTOR
    from slosh_cli.core.min_time.liquid_grid import grid_besides
    from slosh_cli.core.paths import min_travel_time

    start = np.array([*frame_state.position, frame_state.yaw])
    horizon = HORIZON_FACTOR * min_travel_time(spec.waypoints, start, spec.limits)
    return grid_besides(box, spec.liquid, horizon)
