"""The ``slosh`` command group and its error handling (the only place that sets exit codes)."""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import os
import signal
import sys
import traceback
import warnings

import click

from slosh_cli import __version__
from slosh_cli.cli.common import EXIT_ABORTED, EXIT_INPUT, EXIT_INTERNAL, one_line_message
from slosh_cli.errors import InternalCheckError, SloshError, shown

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
        from slosh_cli.io import outputs

        argv = list(sys.argv[1:] if args is None else args)
        debug = "--debug" in argv
        if args is None:          # a real process (not a test runner): see _interrupted
            with contextlib.suppress(ValueError):
                for sig in (signal.SIGINT, signal.SIGTERM):
                    if signal.getsignal(sig) is not signal.SIG_IGN:   # nohup, background jobs
                        signal.signal(sig, _interrupted)
        real_stdout = sys.stdout
        try:
            try:
                if real_stdout is not None:   # None: started with stdout closed (>&-)
                    sys.stdout = GuardedStdout(real_stdout)
                with warnings.catch_warnings(), outputs.run() as outs:
                    outs.json_on_stdout = "--json" in argv
                    quiet_libraries(debug)
                    # every output is staged, and committed only if the command succeeds
                    rv = super().main(args=argv, prog_name=prog_name or "slosh",
                                      complete_var=complete_var, standalone_mode=False, **extra)
                if sys.stdout is not None:   # a full disk or a closed pipe, while it can be said
                    sys.stdout.flush()
            except click.exceptions.Exit as exc:
                sys.exit(exc.exit_code)
            except click.UsageError as exc:
                hint = f" (see '{exc.ctx.command_path} --help')" if exc.ctx is not None else ""
                _fail(f"{exc.format_message()}{hint}", EXIT_INPUT, debug)
            except (click.Abort, KeyboardInterrupt):
                if args is not None:       # in-process (tests): an ordinary exit
                    _fail("aborted", EXIT_ABORTED, False)
                # CPython ends a process whose Ctrl-C interrupted an import by killing itself with
                # SIGINT at exit, whatever sys.exit said; the outputs are discarded and the pool
                # stopped by now, so the process ends here, with its own code
                click.echo("error: aborted", err=True)
                with contextlib.suppress(Exception):
                    sys.stdout.flush()
                    sys.stderr.flush()
                os._exit(EXIT_ABORTED)
            except InternalCheckError as exc:  # a bug found by a check of our own results
                _fail(f"internal error: {exc} (a bug: please report it with the output of "
                      "--debug)", EXIT_INTERNAL, debug)
            except SloshError as exc:
                _fail(str(exc), EXIT_INPUT, debug)
            except click.ClickException as exc:
                _fail(exc.format_message(), exc.exit_code, debug)
            except OSError as exc:
                if exc.filename is None:   # not about a path the user gave: a bug
                    _fail(f"internal error: {type(exc).__name__}: {exc} (run again with --debug for "
                          "the traceback)", EXIT_INTERNAL, debug)
                # a path the system refuses before any reader opens it (a name too long, a
                # component that is not a folder, no permission): the user's input, exit 2
                _fail(f"{shown(str(exc.filename), 80)}: {exc.strerror or exc}", EXIT_INPUT, debug)
            except RecursionError as exc:   # a nesting no reader expected: still a bug, but say so
                _fail(f"internal error: RecursionError: {exc} (run again with --debug for the "
                      "traceback)", EXIT_INTERNAL, debug)
            except Exception as exc:  # a bug: say so, keep the traceback for --debug
                _fail(f"internal error: {type(exc).__name__}: {exc} (run again with --debug for the "
                      "traceback)", EXIT_INTERNAL, debug)
            sys.exit(rv if isinstance(rv, int) else 0)
        finally:
            sys.stdout = real_stdout
            if args is None:
                _run_over()


class StdoutError(SloshError):
    """Standard output could not be written (a full disk, a pipe whose reader has gone)."""


class GuardedStdout:
    """``sys.stdout`` during a run: a write that fails is a StdoutError (exit 2, one line), not
    an internal error; after a closed pipe the rest goes to /dev/null, so that the exit does
    not print Python's own 'Exception ignored' chatter."""

    def __init__(self, stream) -> None:
        self._stream = stream

    def _guard(self, call, *a):
        try:
            return call(*a)
        except OSError as exc:
            if isinstance(exc, BrokenPipeError):
                with contextlib.suppress(OSError, ValueError, AttributeError):
                    devnull = os.open(os.devnull, os.O_WRONLY)
                    os.dup2(devnull, self._stream.fileno())
                raise StdoutError("standard output closed before the output was written "
                                  "(its reader has gone)") from exc
            raise StdoutError(f"cannot write to standard output: {exc.strerror or exc}") from exc

    def write(self, text):
        return self._guard(self._stream.write, text)

    def flush(self):
        return self._guard(self._stream.flush)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _run_over() -> None:
    """The run is over (its outputs committed or discarded, its lines written): a Ctrl-C from
    here to the exit changes nothing, so it is ignored. CPython's finalization puts the default
    handler back for the signals that have a Python one, and a Ctrl-C in its last milliseconds
    killed the finished process by the signal (exit -2, not 0); an ignored signal it leaves
    alone. SIGTERM keeps its handler: what would hang the exit can still be ended."""
    with contextlib.suppress(ValueError, OSError):
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _fail(message: str, code: int, debug: bool) -> None:
    """The one ``error:`` line (after the traceback with ``--debug``) and the exit code, which
    ``--debug`` never changes."""
    if debug:
        traceback.print_exc()
    click.echo(f"error: {one_line_message(message)}", err=True)
    sys.exit(code)


def quiet_libraries(debug: bool) -> None:
    """No library chatter on stderr: Python warnings (scipy, numpy RuntimeWarnings) are shown
    only with --debug; OpenCV's own log is off (set before cv2 is imported; the readers report
    unreadable images themselves)."""
    if debug:
        os.environ["SLOSH_DEBUG"] = "1"   # child processes keep stderr (io/surface_process.py)
    else:
        warnings.simplefilter("ignore")
        # the same in the processes multiprocessing starts (resource tracker, workers)
        os.environ.setdefault("PYTHONWARNINGS", "ignore")
    os.environ.setdefault("OPENCV_LOG_LEVEL", "OFF")
    if not debug:
        # matplotlib logs a warning when it finds no writable config or cache folder (a
        # read-only HOME) and makes a temporary one, which is all a plot needs
        import logging

        logging.getLogger("matplotlib").setLevel(logging.ERROR)


def _interrupted(signum, frame):
    """Ctrl-C or SIGTERM in a real process: the run ends here and now, without unwinding.

    A KeyboardInterrupt raised into arbitrary code can leave an import half done and a module
    lock held (identify decodes frames in threads meanwhile: the main thread may then wait for
    ever), and is swallowed by any ``except BaseException``. Instead the staged outputs are
    removed (the targets stay as they were), identify's helper process is terminated, one line
    is written and the process exits 130. While the outputs are being committed the signal
    waits for the renames (``KeyboardInterrupt`` after them)."""
    from slosh_cli.io import outputs

    run = outputs.current()
    if run is not None and run.committing:
        outputs.interrupt_after_commit()
        return
    if run is not None:
        run.discard()
    helpers = sys.modules.get("slosh_cli.io.surface_process")
    if helpers is not None:
        with contextlib.suppress(Exception):
            helpers.abort_all()
    with contextlib.suppress(OSError):
        os.write(2, b"error: aborted\n")
    os._exit(EXIT_ABORTED)

@click.group(cls=SloshGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="slosh")
@click.option("--debug", is_flag=True, help="Show tracebacks of errors.")
def main(debug: bool) -> None:
    """slosh: carry open containers of liquid fast without spilling.

    Units are SI unless a flag or column name says otherwise (deg at the IRC5 boundary).
    Exit codes: 0 ok, 1 a limit is exceeded, 2 bad input or usage, 3 internal error.
    """
