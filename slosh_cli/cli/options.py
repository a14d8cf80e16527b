"""Options and loaders shared by several commands (liquid model, robot, tool)."""

from __future__ import annotations

import click

from slosh_cli.errors import InputError


def liquid_options(f):
    """--model / --omega-n / --xi."""
    f = click.option("--xi", type=float, default=None, help="Damping ratio (0 <= xi < 1).")(f)
    f = click.option("--omega-n", "omega_n", type=float, default=None,
                     help="Natural frequency of the first sloshing mode, rad/s.")(f)
    f = click.option("--model", "model_path", type=click.Path(dir_okay=False), default=None,
                     help="Model file (model.yaml) with omega_n and xi.")(f)
    return f


def robot_options(f):
    """--robot / --flange / --tool."""
    f = click.option("--tool", default=None, metavar="X,Y,Z[,R,P,Y]",
                     help="Container frame w.r.t. the flange: m, and URDF roll,pitch,yaw in deg.")(f)
    f = click.option("--flange", default=None, help="Flange frame name (for a URDF robot).")(f)
    f = click.option("--robot", default=None, metavar="irb140|FILE.urdf",
                     help="Robot for joint trajectories (default: the file's metadata).")(f)
    return f


def resolve_liquid(model_path, omega_n, xi, meta_omega=None, meta_xi=None, where=""):
    """The liquid model from flags, else from metadata. Returns (ModelFile, description)."""
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.errors import ModelError
    from slosh_cli.io.model_file import ModelFile, read_model

    if model_path is not None and (omega_n is not None or xi is not None):
        raise click.UsageError("give either --model or --omega-n/--xi, not both")
    if model_path is not None:
        return read_model(model_path), f"from {model_path}"
    if (omega_n is None) != (xi is None):
        raise click.UsageError("--omega-n and --xi go together")
    source = "from flags"
    if omega_n is None:
        omega_n, xi, source = meta_omega, meta_xi, f"from the metadata of {where}"
    if omega_n is None or xi is None:
        raise InputError("no liquid model: give --model M.yaml or --omega-n W --xi Z "
                         "(or put '# omega_n:' and '# xi:' lines in the file)", path=where or None)
    try:
        return ModelFile(model=LiquidModel(omega_n=omega_n, xi=xi), source=source), source
    except ModelError as exc:
        raise InputError(str(exc), field="omega_n/xi") from exc
