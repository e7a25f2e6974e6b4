"""Where a run directory goes: checked and reserved before planning, swapped in at the end.

:func:`reserve_outdir` runs before any planning: it refuses what it must not touch (a file, the
current directory or one holding it, a non-empty directory that is not an ffplan run directory,
a run directory with files ffplan did not write), creates missing parents, brings back a run
that an earlier kill left aside, and creates the hidden temporary sibling the run is written
into, which proves the location writable. It removes nothing. :meth:`OutputLocation.install`
then puts the new run in place by one atomic exchange of the two directories (``renameat2``
with ``RENAME_EXCHANGE``; two renames with SIGINT/SIGTERM blocked where the file system cannot
exchange), so at every instant OUTDIR holds either the old run or the new one, and only then
removes the siblings that killed runs left. A sibling is ffplan's only if its name is
``.OUTDIR.ffplan-new-<pid>-*`` or ``.OUTDIR.ffplan-old-<pid>-*``, it holds ffplan's marker file
naming it (``ffplan.run.owned``) and process ``<pid>`` is gone; nothing else is ever removed.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from ffplan.errors import OutputError
from ffplan.run.owned import (
    MARKER,
    drop_marker,
    is_stale,
    make_owned_dir,
    remove_stale,
    write_marker,
)

#: entries an ffplan run directory holds (``--overwrite`` replaces nothing else)
RUN_ENTRIES = frozenset({"summary.json", "trajectory.csv", "scenario.toml", "trees.npz",
                         "model.urdf", "meshes", "figures", "replay.html", ".replay.html.tmp",
                         MARKER})
_NEW, _OLD = "ffplan-new", "ffplan-old"


def is_run_directory(path: Path) -> bool:
    """Whether ``path`` holds a summary.json that an ffplan wrote (it names its version)."""
    try:
        summary = json.loads((path / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    versions = summary.get("versions") if isinstance(summary, dict) else None
    return isinstance(versions, dict) and isinstance(versions.get("ffplan"), str)


@dataclass
class OutputLocation:
    """A reserved run directory location.

    Attributes:
        outdir: where the run goes.
        tmp: the hidden sibling the run is written into.
        replace: OUTDIR holds a run directory that the new run replaces.
        created: parent folders made by the reservation (removed again by :meth:`abandon`).
    """

    outdir: Path
    tmp: Path
    replace: bool
    created: list[Path] = field(default_factory=list)

    def install(self) -> Path:
        """Put the written run in place of OUTDIR (the old run, if any, is removed after)."""
        with _signals_blocked():
            if self.replace and self.outdir.is_dir():
                if not is_run_directory(self.outdir):
                    raise OutputError(f"{self.outdir} changed during planning and is no longer "
                                      "an ffplan run directory; the new run is not installed")
                old = _exchange(self.tmp, self.outdir)
            else:
                old = None
                try:
                    self.tmp.rename(self.outdir)  # also replaces an empty OUTDIR
                except OSError as err:
                    raise OutputError(f"cannot create {self.outdir}: {err.strerror or err}"
                                      ) from err
            drop_marker(self.outdir)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        for kind in (_NEW, _OLD):  # what killed runs left, now that the new run is in place
            remove_stale(self.outdir.parent, _prefix(self.outdir.name, kind))
        return self.outdir

    def abandon(self) -> None:
        """Remove the temporary sibling and the parents the reservation created."""
        shutil.rmtree(self.tmp, ignore_errors=True)
        for folder in reversed(self.created):
            with contextlib.suppress(OSError):
                folder.rmdir()


def reserve_outdir(outdir: Path | str, overwrite: bool = False) -> OutputLocation:
    """Check OUTDIR and reserve it (see the module docstring).

    Raises:
        OutputError: OUTDIR cannot or must not be written; nothing is left behind.
    """
    given = Path(outdir)
    target = Path(os.path.abspath(given))
    if target.is_symlink():
        raise OutputError(f"output path {given} is a symbolic link; give the directory itself")
    try:
        cwd: Path | None = Path.cwd().resolve()
    except OSError:  # the current directory was removed: nothing of it can be emptied
        cwd = None
    resolved = target.resolve()
    if cwd is not None and (resolved == cwd or cwd.is_relative_to(resolved)):
        raise OutputError(f"output directory {given} is the current directory or holds it; "
                          "give a new or run directory below it (e.g. -o runs/x)")
    parent, created = _make_parents(given, target.parent)
    try:
        _restore_lost(target)
        replace = _check_existing(given, target, overwrite)
        try:
            tmp = make_owned_dir(parent, _prefix(target.name, _NEW))
        except OSError as err:
            raise OutputError(f"cannot write into {parent}: {err.strerror or err}") from err
    except BaseException:
        for folder in reversed(created):
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
    return OutputLocation(target, tmp, replace, created)


def _check_existing(given: Path, target: Path, overwrite: bool) -> bool:
    """Whether an existing OUTDIR is replaced; refuse what must not be."""
    try:
        if not target.exists():
            return False
        if not target.is_dir():
            raise OutputError(f"output path {given} exists and is not a directory")
        entries = sorted(p.name for p in target.iterdir())
    except OSError as err:
        raise OutputError(f"output path {given}: {err.strerror or err}") from err
    if not entries:
        return False
    if not overwrite:
        raise OutputError(f"output directory {given} exists and is not empty; "
                          "use --overwrite to replace it")
    if not is_run_directory(target):
        raise OutputError(f"output directory {given} is not an ffplan run directory (no "
                          "summary.json with an ffplan version); --overwrite replaces only "
                          "run directories")
    foreign = [e for e in entries if e not in RUN_ENTRIES]
    if foreign:
        shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
        raise OutputError(f"run directory {given} also holds files ffplan did not write "
                          f"({shown}); move them away or choose another directory")
    return True


def _make_parents(given: Path, parent: Path) -> tuple[Path, list[Path]]:
    """Create the missing parents of OUTDIR; returns the parent and the folders created."""
    missing: list[Path] = []
    probe = parent
    try:
        while not probe.exists():
            missing.append(probe)
            probe = probe.parent
        if not probe.is_dir():
            raise OutputError(f"cannot create {given}: {probe} is not a directory")
    except OSError as err:  # a name too long, a loop of links, ...
        raise OutputError(f"output path {given}: {err.strerror or err}") from err
    created: list[Path] = []
    try:
        for folder in reversed(missing):
            folder.mkdir()
            created.append(folder)
    except OSError as err:
        for folder in reversed(created):
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise OutputError(f"cannot create {given}: {err.strerror or err} ({err.filename})"
                          ) from err
    return parent, created


def _prefix(name: str, kind: str) -> str:
    """``.NAME.ffplan-new-`` / ``.NAME.ffplan-old-``: the names of OUTDIR's temporaries."""
    return f".{name}.{kind}-"


def _restore_lost(outdir: Path) -> None:
    """Bring back the run a kill between the two renames of a swap left aside (removes nothing)."""
    if os.path.lexists(outdir):
        return
    prefix = _prefix(outdir.name, _OLD)
    with contextlib.suppress(OSError):
        for sibling in sorted(outdir.parent.iterdir()):
            if (sibling.name.startswith(prefix) and is_stale(sibling, prefix)
                    and is_run_directory(sibling)):
                sibling.rename(outdir)
                drop_marker(outdir)
                return


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(new: Path, outdir: Path) -> Path:
    """Swap ``new`` into ``outdir``; returns the path that now holds the old run (marked)."""
    write_marker(outdir, new.name)  # the old run becomes the marked temporary, and the new
    drop_marker(new)  # run loses its marker
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
        renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                              ctypes.c_uint]
        if renameat2(_AT_FDCWD, os.fsencode(new), _AT_FDCWD, os.fsencode(outdir),
                     _RENAME_EXCHANGE) == 0:
            return new
        code = ctypes.get_errno()
    except (AttributeError, OSError):  # not glibc / not Linux
        code = errno.ENOSYS
    if code not in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        drop_marker(outdir)
        raise OutputError(f"cannot replace {outdir}: {os.strerror(code)}")
    # two renames; an interrupt in between is blocked, a kill is undone by _restore_lost
    old = Path(tempfile.mkdtemp(prefix=f"{_prefix(outdir.name, _OLD)}{os.getpid()}-",
                                dir=outdir.parent))
    old.rmdir()
    try:
        write_marker(outdir, old.name)
        outdir.rename(old)
        new.rename(outdir)
    except OSError as err:
        if old.exists() and not outdir.exists():
            old.rename(outdir)
        drop_marker(outdir)
        raise OutputError(f"cannot replace {outdir}: {err.strerror or err}") from err
    return old


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the directories are swapped (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    blocked = {signal.SIGINT, signal.SIGTERM}
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
