"""Options and loaders shared by several commands (liquid model, robot, tool)."""

from __future__ import annotations

from collections.abc import Callable

import click

from slosh_cli.errors import InputError, shown


class Number(click.ParamType):
    """A number flag: digits, optional sign, point and exponent, finite (``nan``, ``inf`` and
    Python-only spellings such as ``1_000`` are refused, as in the files); ``inf`` only where
    it means "no limit" (``allow_inf``, which also takes ``none``); ``minimum`` refuses a value
    below it, or equal to it where ``open_min`` (a time step of 0 s)."""

    name = "number"

    def __init__(self, allow_inf: bool = False, minimum: float | None = None,
                 open_min: bool = False, maximum: float | None = None) -> None:
        self.allow_inf = allow_inf
        self.minimum = minimum
        self.open_min = open_min
        self.maximum = maximum

    def convert(self, value, param, ctx):
        import math

        from slosh_cli.io.csv_table import parse_number

        if isinstance(value, (int, float)) and not isinstance(value, bool):
            val = float(value)
        else:
            text = str(value).strip()
            val = parse_number(text)
            if val is not None and math.isnan(val) and text.lower().lstrip("+") in ("inf", "infinity"):
                val = math.inf
            if val is None and self.allow_inf and text.lower() == "none":
                val = math.inf   # "no limit", as 'inf'
            if val is None:
                self.fail(f"'{shown(text, 30)}' is not a number", param, ctx)
        if math.isnan(val) or (math.isinf(val) and not (self.allow_inf and val > 0)):
            self.fail(f"'{shown(str(value), 30)}' is not a finite number"
                      + (" (inf: no limit)" if self.allow_inf else ""), param, ctx)
        if self.minimum is not None and (val < self.minimum or (self.open_min and val == self.minimum)):
            self.fail(f"{val:g} is out of range: it must be {'>' if self.open_min else '>='} "
                      f"{self.minimum:g}", param, ctx)
        if self.maximum is not None and val > self.maximum:
            self.fail(f"{val:g} is out of range: it must be <= {self.maximum:g}", param, ctx)
        return val


NUMBER = Number()
NUMBER_OR_INF = Number(allow_inf=True)
POSITIVE = Number(minimum=0.0, open_min=True)
NON_NEGATIVE = Number(minimum=0.0)
MAX_WAIT_S = 86400.0
"""The longest time a flag may ask a command to run, hold or wait (a day): beyond it a value is
a typo (and 1e300 s overflows the clocks it is added to)."""
SECONDS = Number(minimum=0.0, open_min=True, maximum=MAX_WAIT_S)
SECONDS_OR_ZERO = Number(minimum=0.0, maximum=MAX_WAIT_S)
SEED = click.IntRange(0, 2**32 - 1)
"""A random seed: numpy's generators take 0 .. 2^32 - 1 here."""


def liquid_options(f):
    """--model / --omega-n / --xi."""
    f = click.option("--xi", type=NUMBER, default=None, help="Damping ratio (0 <= xi < 1).")(f)
    f = click.option("--omega-n", "omega_n", type=NUMBER, default=None,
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


def resolve_liquid(model_path, omega_n, xi, meta_omega=None, meta_xi=None, where="",
                   meta_lines=None):
    """The liquid model from flags, else from metadata. Returns (ModelFile, description).

    A range error names the flag, or the file, line and key of the metadata (``meta_lines``:
    key -> line)."""
    from slosh_cli.core.liquid.model import LiquidModel
    from slosh_cli.io.model_file import ModelFile, liquid_problem, read_model

    if model_path is not None and (omega_n is not None or xi is not None):
        raise InputError("give either --model or --omega-n/--xi, not both", field="--model")
    if model_path is not None:
        return read_model(model_path), f"from {model_path}"
    if (omega_n is None) != (xi is None):
        # one flag overrides one metadata value (a sensitivity check); without it, both are due
        given, other, meta_other = (("omega-n", "xi", meta_xi) if xi is None
                                    else ("xi", "omega-n", meta_omega))
        if meta_other is None:
            raise InputError(f"--{given} needs --{other} too (the file gives no "
                             f"'{other.replace('-', '_')}'): give both (rad/s, and the damping "
                             "ratio), or a model file", field=f"--{other}")
        omega_n = meta_omega if omega_n is None else omega_n
        xi = meta_xi if xi is None else xi
        source = (f"--{given} from the flag, {other.replace('-', '_')} from the metadata of "
                  f"{where}")
        from_flags = True
    elif omega_n is not None:
        source, from_flags = "from flags", True
    else:
        omega_n, xi, source, from_flags = meta_omega, meta_xi, f"from the metadata of {where}", False
    if omega_n is None or xi is None:
        raise InputError("no liquid model: give --model M.yaml or --omega-n W --xi Z "
                         "(or put '# omega_n:' and '# xi:' lines in the file)", path=where or None)
    problem = liquid_problem(omega_n, xi)
    if problem is not None:
        param, message = problem
        if from_flags:
            raise InputError(message, field="--" + param.replace("_", "-"))
        raise InputError(message, path=where or None, line=(meta_lines or {}).get(param),
                         field=param)
    return ModelFile(model=LiquidModel(omega_n=omega_n, xi=xi), source=source), source

class OutputFile(click.ParamType):
    """An output file option: the path is claimed for the run while the command line is parsed
    (io/outputs.py checks it at once: not empty, not a folder, not an input, not another output;
    the file is written only when the whole command has succeeded)."""

    name = "file"

    def __init__(self, folder: bool | Callable[[str], bool] = False) -> None:
        self.folder = folder   # or a function of the path: synth writes a folder or a .db3 file

    def convert(self, value, param, ctx):
        from slosh_cli.io import outputs

        if value is None:
            return None
        flag = _flag_name(param)
        folder = self.folder(str(value)) if callable(self.folder) else self.folder
        outputs.claim(value, flag, folder=folder)
        return value


def _flag_name(param) -> str:
    """The name a user typed for an option (its longest flag) or an argument's metavar."""
    if param is None:
        return "output"
    opts = [o for o in getattr(param, "opts", []) if o.startswith("-")]
    if opts:
        return max(opts, key=len)
    return (param.metavar or param.name or "output").upper()
