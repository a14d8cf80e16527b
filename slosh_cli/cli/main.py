"""The ``slosh`` command group and its error handling (the only place that sets exit codes)."""

from __future__ import annotations

import importlib
import importlib.util
import sys
import traceback

import click

from slosh_cli import __version__
from slosh_cli.cli.common import EXIT_INPUT, EXIT_INTERNAL
from slosh_cli.errors import InternalCheckError, SloshError

# name -> module:attribute. Modules are imported only when their command runs (or for --help),
# so `slosh --help` and `slosh --version` stay fast and import no heavy library.
_COMMANDS = {
    "identify": ("slosh_cli.cli.identify_cmd", "identify", "Identify omega_n and xi from a depth recording."),
    "synth": ("slosh_cli.cli.synth_cmd", "synth", "Render a synthetic depth recording of a sloshing glass."),
    "model": ("slosh_cli.cli.model_cmd", "model", "Write a model file from tank theory (cylinder)."),
    "plan": ("slosh_cli.cli.plan_cmd", "plan", "Plan an anti-spilling joint trajectory along a path."),
    "bound": ("slosh_cli.cli.bound_cmd", "bound", "Minimum rest-to-rest time of each path segment."),
    "verify": ("slosh_cli.cli.verify_cmd", "verify", "Certify the maximum sloshing angle of a trajectory."),
    "rapid": ("slosh_cli.cli.rapid_cmd", "rapid", "Write a RAPID module: a cell-ready replay, or the EGM side."),
    "ros": ("slosh_cli.cli.ros_cmd", "ros", "Export a joint trajectory as ROS JointTrajectory (YAML, MCAP)."),
    "stream": ("slosh_cli.cli.stream_cmd", "stream", "Execute a trajectory on an IRC5 over EGM (4 ms), log it."),
    "egm-sim": ("slosh_cli.cli.egm_sim_cmd", "egm_sim", "A SIMULATED IRC5 EGM peer on 127.0.0.1 (tests, demos)."),
}


class SloshGroup(click.Group):
    """A group with lazily imported commands and one-line errors."""

    def list_commands(self, ctx):
        return [name for name, (mod, _, _) in _COMMANDS.items() if importlib.util.find_spec(mod) is not None]

    def get_command(self, ctx, name):
        if name not in _COMMANDS:
            return None
        mod, attr, _ = _COMMANDS[name]
        if importlib.util.find_spec(mod) is None:
            return None
        return getattr(importlib.import_module(mod), attr)

    def format_commands(self, ctx, formatter):
        rows = [(name, _COMMANDS[name][2]) for name in self.list_commands(ctx)]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        argv = list(sys.argv[1:] if args is None else args)
        debug = "--debug" in argv
        try:
            rv = super().main(args=argv, prog_name=prog_name or "slosh", complete_var=complete_var,
                              standalone_mode=False, **extra)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.UsageError as exc:
            if debug:
                raise
            hint = f" (see '{exc.ctx.command_path} --help')" if exc.ctx is not None else ""
            click.echo(f"error: {exc.format_message()}{hint}", err=True)
            sys.exit(EXIT_INPUT)
        except click.Abort:
            click.echo("error: aborted", err=True)
            sys.exit(130)
        except InternalCheckError as exc:  # a bug found by a check of our own results
            if debug:
                traceback.print_exc()
            click.echo(f"error: internal error: {exc} (a bug: please report it with the output "
                       "of --debug)", err=True)
            sys.exit(EXIT_INTERNAL)
        except SloshError as exc:
            if debug:
                traceback.print_exc()
            click.echo(f"error: {exc}", err=True)
            sys.exit(EXIT_INPUT)
        except click.ClickException as exc:
            click.echo(f"error: {exc.format_message()}", err=True)
            sys.exit(exc.exit_code)
        except Exception as exc:  # a bug: say so, keep the traceback for --debug
            if debug:
                raise
            click.echo(f"error: internal error: {type(exc).__name__}: {exc} "
                       "(run again with --debug for the traceback)", err=True)
            sys.exit(EXIT_INTERNAL)
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=SloshGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="slosh")
@click.option("--debug", is_flag=True, help="Show tracebacks of errors.")
def main(debug: bool) -> None:
    """slosh: carry open containers of liquid fast without spilling.

    Units are SI unless a flag or column name says otherwise (deg at the IRC5 boundary).
    Exit codes: 0 ok, 1 a limit is exceeded, 2 bad input or usage, 3 internal error.
    """
