"""Silencing the C++ parsers (urdfdom, assimp, coal) that print to the process's stderr.

``contextlib.redirect_stderr`` only catches Python writes; urdfdom writes its "Error: ... at
line 103 in model.cpp" lines straight to file descriptor 2, before ffplan's own one-line
message. :func:`quiet_stderr` points descriptor 2 at a temporary file for the duration of a
parse; what was written there is kept (``.text``) for a better message.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import threading
from collections.abc import Iterator

_LOCK = threading.Lock()


class Captured:
    """What the C++ code wrote to stderr inside :func:`quiet_stderr`."""

    text: str = ""

    def first_error(self) -> str | None:
        """The first ``Error:`` line of urdfdom (or the first line), without its prefix."""
        lines = [line.strip() for line in self.text.splitlines() if line.strip()]
        errors = [line for line in lines if line.startswith("Error:")]
        if not (errors or lines):
            return None
        return (errors or lines)[0].removeprefix("Error:").strip()


@contextlib.contextmanager
def quiet_stderr() -> Iterator[Captured]:
    """Capture everything written to stderr (file descriptor 2 and ``sys.stderr``) inside."""
    captured = Captured()
    with _LOCK, tempfile.TemporaryFile() as sink, contextlib.redirect_stderr(io.StringIO()):
        try:
            sys.__stderr__.flush() if sys.__stderr__ is not None else None
        except (OSError, ValueError):  # a closed or detached stream: nothing to flush
            pass
        try:
            saved = os.dup(2)
        except OSError:  # no descriptor 2 (a daemon): nothing can reach a terminal anyway
            yield captured
            return
        try:
            os.dup2(sink.fileno(), 2)
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.text = sink.read(64_000).decode("utf-8", "replace")
