"""Every output of a command run: checked first, staged, committed together.

A run that writes its outputs one after the other and then fails has already replaced some of
them. Here each output is first written in full to a temporary file beside its target (a full
disc or a missing permission shows there, before anything is replaced); only when the command
has finished do the temporary files replace their targets, all together (:meth:`OutputSet.commit`).
A failed or interrupted run removes its temporary files and leaves every target as it was.

Rules for a target, checked when it is claimed (when the command line is parsed, before any work):

* not empty, not a folder, not ending in ``/``, in an existing folder the user may write in;
* not the same file as an input of the run (:func:`note_input`) nor as another output: compared
  by resolved path and by device and inode, so symlinks and hard links count;
* a symlink is followed: the file it points to is replaced, the link stays;
* a character device (``/dev/null``, a terminal) or a FIFO is written directly, at commit (a
  rename would replace the device node by a regular file); other special files are refused;
* a replaced file keeps its permission bits (and, for root, its owner); a new file gets
  ``0666`` minus the umask, as ``open()`` would give it.

Using it in a command: the group (``cli/main.py``) runs every command inside :func:`run`; an
output option takes ``type=OutputFile()`` (``cli/options.py``), which claims the path while the
command line is parsed; writers call :func:`write_bytes` / :func:`write_text` (or
``io.atomic``); a command that prints "wrote ..." calls :func:`commit` first. Outside a run (a
library call) each write is its own run: claimed, staged and committed at once.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import shutil
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from slosh_cli.errors import InputError


@dataclass
class _Target:
    path: str                      # as given
    flag: str                      # the option that named it, for messages
    dest: str                      # the file replaced (symlinks resolved) or the special file
    special: bool                  # character device or FIFO: written directly at commit
    folder: bool = False           # a folder output (written whole, renamed at commit)
    ident: tuple[int, int] | None = None   # (st_dev, st_ino) of an existing target
    mode: int = 0o644
    owner: tuple[int, int] | None = None
    tmp: str | None = None         # the staged temporary file or folder
    data: bytes | None = None      # what a special target receives at commit


def _umask() -> int:
    old = os.umask(0o022)
    os.umask(old)
    return old


def _is_stdout(st: os.stat_result) -> bool:
    """Whether ``st`` is the file this process's standard output writes to."""
    import sys

    try:
        return os.path.samestat(st, os.fstat(sys.stdout.fileno()))
    except (AttributeError, OSError, ValueError):   # no file behind it (a test runner's buffer)
        return False


def _is_devnull(st: os.stat_result) -> bool:
    try:
        return os.path.samestat(st, os.stat(os.devnull))
    except OSError:
        return False


def _ident(st: os.stat_result) -> tuple[int, int]:
    return (st.st_dev, st.st_ino)


_UNKEPT = object()
"""What :func:`_keep` gives for an existing file it could not keep (no hard link allowed)."""


def _keep(t: _Target):
    """The existing file a rename will replace, kept as a hard link beside it (its path); None
    if there is none (a new file, or a folder target: it is empty); _UNKEPT if the link fails."""
    if t.folder or not os.path.lexists(t.dest) or os.path.isdir(t.dest):
        return None
    folder = os.path.dirname(t.dest) or "."
    try:
        st, fst = os.stat(t.dest), os.stat(folder)
    except OSError:
        return _UNKEPT
    if fst.st_mode & stat.S_ISVTX and os.geteuid() not in (st.st_uid, fst.st_uid):
        # a sticky folder (/tmp): a link to another user's file could not be removed again
        return _UNKEPT
    for _ in range(8):
        keep = os.path.join(folder, f".{os.path.basename(t.dest)}.{os.urandom(4).hex()}.kept")
        try:
            os.link(t.dest, keep, follow_symlinks=False)
            return keep
        except FileExistsError:
            continue
        except OSError:
            return _UNKEPT
    return _UNKEPT


def _put_back(t: _Target, kept) -> None:
    """Undo the rename of ``t``: its old file back (``kept``), or the new one removed."""
    with contextlib.suppress(OSError):
        if isinstance(kept, str):
            os.replace(kept, t.dest)
        elif t.folder:
            shutil.rmtree(t.dest)
            if t.ident is not None:      # it was an empty folder
                os.mkdir(t.dest, t.mode)
        elif kept is None:
            os.unlink(t.dest)


FIFO_WAIT_S = 10.0
"""How long a FIFO given as an output may take to get a reader, s: then it is an error, not a
wait for ever (Ctrl-C ends the wait too)."""


def _open_special(path: str) -> int:
    """A device or FIFO opened for writing; no O_CREAT: never turn it into a file. A FIFO
    without a reader (ENXIO with O_NONBLOCK) is retried up to FIFO_WAIT_S."""
    import time

    deadline = time.monotonic() + FIFO_WAIT_S
    while True:
        try:
            fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
        except OSError as exc:
            if exc.errno != errno.ENXIO or time.monotonic() > deadline:
                raise
            time.sleep(0.05)
            continue
        os.set_blocking(fd, True)
        return fd


class OutputSet:
    """The outputs of one run and the inputs they must not replace."""

    def __init__(self) -> None:
        self.committing = False                 # the renames are under way (see commit)
        self.json_on_stdout = False             # --json: no output may be standard output
        self._targets: list[_Target] = []
        self._inputs: list[tuple[str, str, tuple[int, int]]] = []   # (path, realpath, ident)
        self._umask = _umask()

    # ------------------------------------------------------------------ inputs
    def note_input(self, path: str, st: os.stat_result | None = None) -> None:
        """Record a file the run reads; InputError if an output already claims it."""
        try:
            st = st or os.stat(path)
        except OSError:
            return                               # the reader reports a missing file itself
        if not stat.S_ISREG(st.st_mode):
            return                               # devices and pipes are not destroyed by writing
        entry = (path, os.path.realpath(path), _ident(st))
        for t in self._targets:
            if self._same(t, entry[1], entry[2]):
                raise self._clash_with_input(t, path)
        self._inputs.append(entry)

    @staticmethod
    def _same(t: _Target, real: str, ident: tuple[int, int] | None) -> bool:
        if t.special:
            return False
        return t.dest == real or (ident is not None and t.ident == ident)

    @staticmethod
    def _clash_with_input(t: _Target, path: str) -> InputError:
        return InputError(f"'{t.path}' is also an input of this run ('{path}'); writing it would "
                          "destroy the input: give another file", field=t.flag)

    # ------------------------------------------------------------------ claims
    def claim(self, path: str | os.PathLike, flag: str | None = None) -> _Target:
        """Check an output target now (see the module docstring); returns its record. Without
        ``flag`` (a writer making sure of its target) a target already claimed is returned."""
        return self._claim(os.fspath(path), flag, folder=False)

    def claim_folder(self, path: str | os.PathLike, flag: str | None = None) -> _Target:
        """Check a folder output: it must not exist or be an empty folder."""
        return self._claim(os.fspath(path), flag, folder=True)

    def _claim(self, path: str, flag: str | None, folder: bool) -> _Target:
        if flag is None:
            known = self._lookup(path)
            if known is not None:
                return known
        return self._register(self._resolve(path, flag or "output", folder=folder))

    def _lookup(self, path: str) -> _Target | None:
        real = os.path.realpath(path) if path else path
        for t in self._targets:
            if t.path == path or (not t.special and t.dest == real):
                return t
        return None

    def _register(self, t: _Target) -> _Target:
        for other in self._targets:
            if other.special or t.special:
                continue
            if other.dest == t.dest or (t.ident is not None and other.ident == t.ident):
                if other.flag == t.flag and other.path == t.path:
                    return other                 # the same claim again
                raise InputError(f"{other.flag} and {t.flag} name the same file '{t.path}'; "
                                 "give each output its own file", field=t.flag)
        for path, real, ident in self._inputs:
            if self._same(t, real, ident):
                raise self._clash_with_input(t, path)
        self._targets.append(t)
        return t

    def _resolve(self, path: str, flag: str, folder: bool) -> _Target:
        def err(msg: str) -> InputError:
            return InputError(msg, path=path or None, field=flag)

        kind = "folder" if folder else "file"
        if not path or not path.strip():
            raise err(f"empty output path: give a {kind} name")
        if not folder and path.endswith(os.sep):
            raise err("ends with '/': give a file name")
        try:
            st = os.stat(path)
        except FileNotFoundError:
            st = None
        except NotADirectoryError:
            raise err(f"'{os.path.dirname(path)}' is not a folder") from None
        except OSError as exc:
            raise err(f"cannot use as output: {exc.strerror}") from None
        dest = os.path.realpath(path)
        if st is not None:
            if stat.S_ISDIR(st.st_mode) and not folder:
                raise err("is a folder: give a file name (e.g. a file inside it)")
            if folder:
                if not stat.S_ISDIR(st.st_mode):
                    raise err("exists and is not a folder: give a new folder")
                if any(os.scandir(dest)):
                    raise err("exists and is not an empty folder: give a new folder or an empty one")
                return _Target(path, flag, dest, False, folder=True, ident=_ident(st),
                               mode=stat.S_IMODE(st.st_mode))
            if self.json_on_stdout and _is_stdout(st) and not _is_devnull(st):
                raise err("is the standard output, where --json prints its one JSON object: "
                          "give another file (or leave --json out)")
            if stat.S_ISCHR(st.st_mode) or stat.S_ISFIFO(st.st_mode):
                return _Target(path, flag, path, True)
            if not stat.S_ISREG(st.st_mode):
                raise err("is a special file (socket or block device); outputs are regular "
                          "files, character devices or FIFOs")
        parent = os.path.dirname(dest) or "."
        if not os.path.isdir(parent):
            raise err(f"output folder '{os.path.dirname(path) or '.'}' does not exist")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise err(f"no permission to write in the folder '{os.path.dirname(path) or '.'}'")
        default_mode = (0o777 if folder else 0o666) & ~self._umask
        if st is None:
            return _Target(path, flag, dest, False, folder=folder, mode=default_mode)
        return _Target(path, flag, dest, False, ident=_ident(st), mode=stat.S_IMODE(st.st_mode),
                       owner=(st.st_uid, st.st_gid))

    def _find(self, path: str, flag: str | None, folder: bool) -> _Target:
        return self._lookup(path) or self._claim(path, flag, folder)

    # ------------------------------------------------------------------ staging
    def stage(self, path: str | os.PathLike, data: bytes, flag: str | None = None) -> None:
        """Write ``data`` for the target ``path`` into its temporary file (or keep it in memory
        for a device or FIFO); InputError on a write failure."""
        t = self._find(os.fspath(path), flag, folder=False)
        self._drop(t)
        if t.special:
            t.data = bytes(data)
            return
        folder = os.path.dirname(t.dest) or "."
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(t.dest)}.", suffix=".tmp",
                                       dir=folder)
        except OSError as exc:
            raise InputError(f"cannot write in '{folder}': {exc.strerror}", path=t.path,
                             field=t.flag) from exc
        t.tmp = tmp
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fchmod(fh.fileno(), t.mode)
                os.fsync(fh.fileno())
        except OSError as exc:
            self._drop(t)
            raise InputError(f"cannot write: {exc.strerror or exc}", path=t.path,
                             field=t.flag) from exc

    def stage_folder(self, path: str | os.PathLike, flag: str | None = None) -> Path:
        """A new temporary folder beside the folder target ``path``, to be filled by the caller;
        it replaces the target at commit."""
        t = self._find(os.fspath(path), flag, folder=True)
        self._drop(t)
        parent = os.path.dirname(t.dest) or "."
        try:
            t.tmp = tempfile.mkdtemp(prefix=f".{os.path.basename(t.dest)}.", suffix=".tmp",
                                     dir=parent)
            os.chmod(t.tmp, t.mode)
        except OSError as exc:
            raise InputError(f"cannot write in '{parent}': {exc.strerror}", path=t.path,
                             field=t.flag) from exc
        return Path(t.tmp)

    # ------------------------------------------------------------------ commit
    def commit(self) -> None:
        """Replace every staged target: devices and FIFOs first (they may still fail, a full
        device, a FIFO nobody reads), then the renames, all or none: each existing file is kept
        as a hard link until every rename is done, and put back if one fails (a file another
        user owns in a sticky folder, a target that became a folder meanwhile). Everything not
        committed is discarded on a failure. A Ctrl-C during the renames (cli/main.py) waits
        for them, puts every target back as it was (if each could be kept), then raises
        KeyboardInterrupt."""
        try:
            for t in self._targets:
                if t.special and t.data is not None:
                    self._write_special(t)
                    t.data = None
            self.committing = True
            self._rename_all([t for t in self._targets if t.tmp is not None])
        finally:
            self.committing = False
            self.discard()
        if _INTERRUPT["pending"]:
            _INTERRUPT["pending"] = False
            raise KeyboardInterrupt

    def _rename_all(self, targets: list[_Target]) -> None:
        kept = {id(t): _keep(t) for t in targets}
        # a target whose old file could not be kept goes last: nothing after it can fail
        order = sorted(targets, key=lambda t: kept[id(t)] is _UNKEPT)
        done: list[_Target] = []
        try:
            for t in order:
                try:
                    if t.folder and os.path.isdir(t.dest):
                        os.rmdir(t.dest)         # empty (checked at the claim)
                    os.replace(t.tmp, t.dest)
                except OSError as exc:
                    for d in reversed(done):
                        _put_back(d, kept[id(d)])
                    lost = [d.path for d in done if kept[id(d)] is _UNKEPT]
                    said = ("no file output was changed" if not lost else
                            "already replaced, and not put back: " + ", ".join(lost))
                    raise InputError(f"cannot replace the file: {exc.strerror or exc}; {said}",
                                     path=t.path, field=t.flag) from exc
                t.tmp = None
                done.append(t)
                if t.owner is not None and os.geteuid() == 0:   # root keeps the file's owner
                    with contextlib.suppress(OSError):          # (after the rename: a temporary
                        os.chown(t.dest, *t.owner)              # file stays ours to remove)
            if _INTERRUPT["pending"] and all(kept[id(d)] is not _UNKEPT for d in done):
                # a Ctrl-C during the renames aborts the run: every target as it was, then
                # KeyboardInterrupt (commit), as a Ctrl-C before them does
                for d in reversed(done):
                    _put_back(d, kept[id(d)])
                done = []
        finally:
            for k in kept.values():
                if isinstance(k, str):
                    with contextlib.suppress(OSError):
                        os.unlink(k)
        for folder in {os.path.dirname(t.dest) or "." for t in done}:   # make them durable
            with contextlib.suppress(OSError):
                fd = os.open(folder, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)

    @staticmethod
    def _write_special(t: _Target) -> None:
        try:
            fd = _open_special(t.dest)
            try:
                view = memoryview(t.data)
                while view:
                    n = os.write(fd, view)
                    view = view[n:]
            finally:
                os.close(fd)
        except OSError as exc:
            why = (f"no program reads from this FIFO (waited {FIFO_WAIT_S:g} s)"
                   if exc.errno == errno.ENXIO
                   else exc.strerror or str(exc))
            raise InputError(f"cannot write: {why}", path=t.path, field=t.flag) from exc

    @staticmethod
    def _drop(t: _Target) -> None:
        if t.tmp is not None:
            if t.folder:
                shutil.rmtree(t.tmp, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    os.unlink(t.tmp)
            t.tmp = None
        t.data = None

    def discard(self) -> None:
        """Remove every staged temporary file; targets stay as they were."""
        for t in self._targets:
            self._drop(t)


_CURRENT: contextvars.ContextVar[OutputSet | None] = contextvars.ContextVar("slosh_outputs",
                                                                            default=None)


@contextlib.contextmanager
def run() -> Iterator[OutputSet]:
    """The outputs of one command run: committed when the block ends normally, discarded
    (targets untouched) when it raises or is interrupted."""
    outs = OutputSet()
    token = _CURRENT.set(outs)
    try:
        yield outs
        outs.commit()
    except BaseException:
        outs.discard()
        raise
    finally:
        _CURRENT.reset(token)


_INTERRUPT = {"pending": False}


def interrupt_after_commit() -> None:
    """A Ctrl-C arrived during a commit: raise KeyboardInterrupt once the renames are done."""
    _INTERRUPT["pending"] = True


def current() -> OutputSet | None:
    """The run in progress, if any."""
    return _CURRENT.get()


def claim(path: str | os.PathLike, flag: str | None = None, folder: bool = False) -> None:
    """Claim an output of the current run (checked now; a check only outside a run). Writers
    call it without ``flag`` to check their target before the work (a no-op if the command
    line claimed it already)."""
    outs = _CURRENT.get() or OutputSet()
    (outs.claim_folder if folder else outs.claim)(path, flag)


def note_input(path: str | os.PathLike, st: os.stat_result | None = None) -> None:
    """Record an input of the current run (no output may replace it)."""
    outs = _CURRENT.get()
    if outs is not None:
        outs.note_input(os.fspath(path), st)


def write_bytes(path: str | os.PathLike, data: bytes, flag: str | None = None) -> None:
    """Stage ``data`` for ``path`` in the current run, or write it at once outside a run."""
    outs = _CURRENT.get()
    if outs is not None:
        outs.stage(path, data, flag)
        return
    with run() as single:
        single.stage(path, data, flag)


def write_text(path: str | os.PathLike, text: str, flag: str | None = None) -> None:
    """UTF-8 text with ``\\n`` line ends (see :func:`write_bytes`)."""
    write_bytes(path, text.encode("utf-8"), flag)


def commit() -> None:
    """Commit the current run's outputs now (before printing that they were written)."""
    outs = _CURRENT.get()
    if outs is not None:
        outs.commit()
