"""``slosh model``: a liquid model file from tank theory (upright cylinder)."""

from __future__ import annotations

import math

import click

from slosh_cli.cli.common import EXIT_OK, emit_json, info, warn
from slosh_cli.cli.options import NUMBER, OutputFile

LARGE_CONTAINER_M = 2.0
"""m: a radius or fill above this is taken for a unit slip (mm typed as m) and warned: an IRB 140
carries 6 kg, a glass or a ladle is centimetres to decimetres across. Tank theory still applies."""


@click.command()
@click.option("--radius", "--radius-m", "radius", type=NUMBER, required=True, help="Inner radius of the container, m.")
@click.option("--fill", "--fill-m", "fill", type=NUMBER, required=True, help="Liquid fill depth, m.")
@click.option("--liquid", type=click.Choice(["water", "milk"]), default=None,
              help="Liquid for the damping estimate (default water).")
@click.option("--nu", type=NUMBER, default=None, help="Kinematic viscosity instead of --liquid, m^2/s.")
@click.option("-o", "--output", type=OutputFile(), default=None,
              help="Model file to write (default: print the YAML on stdout).")
@click.option("--json", "as_json", is_flag=True, help="Print the model as one JSON object.")
def model(radius, fill, liquid, nu, output, as_json):
    """Write a model file (omega_n, xi) for an upright cylindrical container from tank theory.

    omega_n is the first antisymmetric mode (within ~2 % of measurements in the literature);
    xi is the Mikishev-Dorozhkin clean-wall estimate, about +-30 %, marked as an estimate:
    identify it from a recording (slosh identify) when it matters.
    """
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.core.liquid.tank import (
        VISCOSITY_M2PS,
        cylinder_damping,
        cylinder_frequency,
    )
    from slosh_cli.errors import InputError, ModelError
    from slosh_cli.io import outputs
    from slosh_cli.io.model_file import ModelFile, liquid_problem, model_to_yaml, write_model

    if liquid is not None and nu is not None:
        raise InputError("give either --liquid or --nu, not both", field="--liquid/--nu")
    liquid_name = liquid or ("custom" if nu is not None else "water")
    nu_val = nu if nu is not None else VISCOSITY_M2PS[liquid_name]
    for flag, val in (("--radius", radius), ("--fill", fill), ("--nu", nu_val)):
        if not val > 0:
            raise InputError(f"{flag} must be > 0, got {val:g}", field=flag)
    try:
        omega = cylinder_frequency(radius, fill)
        xi = cylinder_damping(radius, fill, nu_val)
    except (ModelError, OverflowError, ZeroDivisionError) as exc:
        raise InputError(f"tank theory fails for --radius {radius:g} m, --fill {fill:g} m: {exc}",
                         field="--radius/--fill") from exc
    problem = liquid_problem(omega, xi)
    if problem is not None:   # xi alone out of range with a plausible omega_n: the viscosity
        flags = ("--nu" if problem[0] == "xi" and liquid_problem(omega, 0.01) is None
                 and nu is not None else "--radius/--fill")
        raise InputError(f"tank theory gives omega_n {omega:.4g} rad/s, xi {xi:.4g} for --radius "
                         f"{radius:g} m and --fill {fill:g} m (nu {nu_val:g} m^2/s): "
                         f"{problem[1]}; radius and fill are in m, nu in m^2/s", field=flags)
    for flag, val in (("--radius", radius), ("--fill", fill)):
        if val > LARGE_CONTAINER_M:
            warn(f"{flag} {val:g} m: a container a robot carries is centimetres across; if that "
                 f"is {val:g} mm, give {val / 1000:g} ({flag} is in m)")
    lm = LiquidModel(omega_n=omega, xi=xi)
    mf = ModelFile(model=lm, xi_is_estimate=True,
                   source=f"tank theory, upright cylinder R = {radius:g} m, h = {fill:g} m; "
                          f"xi: Mikishev-Dorozhkin estimate (+-30 %), {liquid_name}, nu = {nu_val:g} m^2/s",
                   extra={"container": {"radius": radius, "fill": fill},
                          "liquid": {"name": liquid_name, "nu_m2ps": nu_val}})
    if output is not None:
        write_model(output, mf)
        outputs.commit()
        info(f"wrote {output}")
    if as_json:
        emit_json({"omega_n": omega, "xi": xi, "frequency_hz": omega / (2 * math.pi),
                   "pendulum_length_m": lm.length, "xi_is_estimate": True, "source": mf.source})
    elif output is None:
        click.echo(model_to_yaml(mf), nl=False)
    else:
        click.echo(f"omega_n {omega:.3f} rad/s ({omega / (2 * math.pi):.3f} Hz), xi {xi:.4f} (estimate)")
    return EXIT_OK
