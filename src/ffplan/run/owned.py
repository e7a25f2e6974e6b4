"""What ffplan may remove or replace: its own marked temporaries, files it writes without links.

A temporary folder is ffplan's own only when both hold: its name is ``PREFIX<pid>-...`` and it
holds the marker file ``.ffplan-tmp`` (a regular file, not a link) whose text names that very
folder. A name pattern alone proves nothing (a user's ``.run.20240101`` or
``/tmp/ffplan-2025-notes``), and a copied folder carries a marker naming another folder. Stale
ones (their writer is gone) are removed; nothing else ever is.

Files are written into a directory by :func:`write_atomic`: a new temporary created with
``O_EXCL`` beside the target (``tempfile.mkstemp``), then renamed over it, so no link in the
directory is followed; a target, or a folder ffplan writes into, that is a link or not what it
should be is refused with an :class:`OutputError` naming it.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from ffplan.errors import OutputError

#: the marker file inside every temporary folder ffplan makes
MARKER = ".ffplan-tmp"
_MARKER_MAX_BYTES = 4096


def umask() -> int:
    """The process's umask (read without changing it for long)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _marker_text(name: str) -> bytes:
    return f"ffplan temporary folder {name}\n".encode()


def write_marker(folder: Path, name: str | None = None) -> None:
    """Write the marker into ``folder``, naming ``name`` (default: the folder's own name)."""
    path = folder / MARKER
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)  # a folder being replaced or made by ffplan: the entry is its own
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
    with os.fdopen(fd, "wb") as fh:
        fh.write(_marker_text(name or folder.name))


def drop_marker(folder: Path) -> None:
    """Remove the marker of a folder that became a finished run (it is ffplan's file)."""
    with contextlib.suppress(FileNotFoundError, NotADirectoryError):
        os.unlink(folder / MARKER)


def make_owned_dir(parent: Path, prefix: str, tag: str = "") -> Path:
    """A new folder ``PREFIX<pid>-TAG<random>`` in ``parent`` with its marker; umask modes.

    Raises:
        OSError: the folder cannot be made.
    """
    path = Path(tempfile.mkdtemp(prefix=f"{prefix}{os.getpid()}-{tag}", dir=parent))
    try:
        os.chmod(path, 0o777 & ~umask())
        write_marker(path)
    except BaseException:
        shutil.rmtree(path, ignore_errors=True)
        raise
    return path


def owner_pid(path: Path, prefix: str) -> int | None:
    """The pid of the ffplan process that made ``path``, or None if it is not ffplan's own."""
    match = re.fullmatch(re.escape(prefix) + r"(\d{1,10})-.*", path.name, re.S)
    if match is None:
        return None
    try:
        if not stat.S_ISDIR(os.lstat(path).st_mode):
            return None
        fd = os.open(path / MARKER, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return None
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            return None
        text = fh.read(_MARKER_MAX_BYTES + 1)
    return int(match.group(1)) if text == _marker_text(path.name) else None


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists (another user's counts as alive)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def is_stale(path: Path, prefix: str) -> bool:
    """Whether ``path`` is ffplan's own temporary folder and the process that made it is gone."""
    pid = owner_pid(path, prefix)
    return pid is not None and pid != os.getpid() and not pid_alive(pid)


def remove_stale(parent: Path, prefix: str) -> list[Path]:
    """Remove the stale temporary folders ``PREFIX<pid>-*`` of ``parent``; returns them."""
    removed = []
    with contextlib.suppress(OSError):
        for entry in sorted(parent.iterdir()):
            if entry.name.startswith(prefix) and is_stale(entry, prefix):
                shutil.rmtree(entry, ignore_errors=True)
                removed.append(entry)
    return removed


def _mode(path: Path) -> int | None:
    """The mode of ``path`` itself (a link is not followed); None when missing.

    Raises:
        OutputError: it cannot be looked at (a name too long, a loop, no permission).
    """
    try:
        return os.lstat(path).st_mode
    except FileNotFoundError:
        return None
    except OSError as err:
        raise OutputError(f"cannot write {path}: {err.strerror or err}") from err


def real_dir(path: Path, create: bool = False) -> Path:
    """``path`` if it is a directory and not a link (made when missing and ``create``).

    Raises:
        OutputError: a link, not a directory, or it cannot be made.
    """
    if create and _mode(path) is None:
        try:
            path.mkdir()
        except OSError as err:
            raise OutputError(f"cannot write into {path}: {err.strerror or err}") from err
    mode = _mode(path)
    if mode is None:
        raise OutputError(f"cannot write into {path}: no such directory")
    if stat.S_ISLNK(mode):
        raise OutputError(f"{path} is a symbolic link; ffplan writes into no linked folder "
                          "(replace it by a directory)")
    if not stat.S_ISDIR(mode):
        raise OutputError(f"{path} exists and is not a directory")
    return path


def check_replaceable(path: Path) -> None:
    """Refuse a target that is a link or not a regular file (``write_atomic`` replaces files).

    Raises:
        OutputError: naming the path.
    """
    mode = _mode(path)
    if mode is None:
        return
    if stat.S_ISLNK(mode):
        raise OutputError(f"{path} is a symbolic link; ffplan writes through no link "
                          "(remove it)")
    if not stat.S_ISREG(mode):
        raise OutputError(f"{path} exists and is not a regular file; ffplan replaces only "
                          "the files it writes (move it away)")


def write_atomic(path: Path, write: Callable[[BinaryIO], object] | bytes) -> Path:
    """Write ``path`` whole or not at all, never through a link (see the module docstring).

    Args:
        path: the file; its folder must exist.
        write: the content, or a function that writes it into a binary file object.

    Raises:
        OutputError: the target is a link or not a regular file, or the write failed.
    """
    check_replaceable(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:
        raise OutputError(f"cannot write {path}: {err.strerror or err}") from err
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), 0o666 & ~umask())
            if isinstance(write, bytes):
                fh.write(write)
            else:
                write(fh)
        check_replaceable(path)  # not made a link or a folder meanwhile
        os.replace(tmp, path)
    except BaseException as err:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(err, OSError):
            raise OutputError(f"cannot write {path}: {err.strerror or err}") from err
        raise
    return path
