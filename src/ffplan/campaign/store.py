"""The campaign directory: DIR/runs/<run-id>/ (normal run directories), the manifest, errors.

DIR is a campaign directory exactly when it holds ffplan's campaign record DIR/campaign.json;
anything else that is not empty (a folder with ``runs/`` and a user's report.html, say) is
refused before anything is written. A run is finished exactly when
DIR/runs/<run-id>/summary.json is an ffplan summary (a JSON object with the ffplan version).
Runs are installed atomically: written into a marked temporary folder
``DIR/runs/.ffplan-run-<pid>-<run-id>-*`` (``ffplan.run.owned``), then renamed into place, so a
campaign killed at any moment leaves finished runs and at most some marked temporary folders
(removed on the next start; other dot-folders under DIR/runs/ are never touched). A run
directory that is not a finished run (a summary.json truncated, edited, ``[]``, or none) is
moved to DIR/corrupt/ on the next start, said so, and planned again. DIR/campaign.json maps
every run ever planned here to the fingerprint of its resolved scenario, so a rerun with a
changed scenario refuses to mix old and new results. DIR/.lock keeps a second campaign from
running in the same DIR at the same time. Nothing is written through a link: the lock, the
reports and the folders ffplan writes into must not be links (refused, naming the path).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from ffplan.campaign.spec import CampaignSpec
from ffplan.errors import OutputError, ScenarioError
from ffplan.run.outdir import is_run_directory
from ffplan.run.owned import (
    check_replaceable,
    drop_marker,
    make_owned_dir,
    real_dir,
    remove_stale,
    write_atomic,
)
from ffplan.run.summary import RunSummary
from ffplan.versions import versions

MANIFEST = "campaign.json"
LOCK = ".lock"
#: the files a start rewrites in DIR (checked before anything is planned)
REPORT_FILES = (MANIFEST, "results.csv", "report.md", "report.html")
_TMP_PREFIX = ".ffplan-run-"


class CampaignStore:
    """Reads and writes one campaign directory.

    Args:
        root: the campaign directory DIR (created if missing).
    """

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        if self.root.exists() and not self.root.is_dir():
            raise OutputError(f"campaign output {self.root} exists and is not a directory")
        self.runs_dir = self.root / "runs"
        self.errors_dir = self.root / "errors"
        self.corrupt_dir = self.root / "corrupt"

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Hold DIR/.lock (created with DIR) while a campaign runs in DIR.

        Raises:
            OutputError: another campaign holds it, or DIR cannot be created.
        """
        created = not self.root.exists()
        if not created:
            self.check_campaign_dir()
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            fh = self._open_lock()
        except OSError as err:
            raise OutputError(f"cannot create the campaign directory {self.root}: "
                              f"{err.strerror or err}") from err
        try:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as err:
                fh.seek(0)
                holder = fh.read().strip() or "?"
                raise OutputError(f"another campaign (pid {holder}) is running in {self.root}; "
                                  "wait for it or use another directory") from err
            fh.seek(0)
            fh.truncate()
            fh.write(f"{os.getpid()}\n")
            fh.flush()
            yield
        finally:
            if created and [p.name for p in self.root.iterdir()] == [LOCK]:
                shutil.rmtree(self.root, ignore_errors=True)  # nothing came of it: no DIR
            fh.close()  # releases the lock

    def _open_lock(self) -> IO[str]:
        """DIR/.lock opened for reading and writing, never through a link."""
        path = self.root / LOCK
        check_replaceable(path)
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o666)
        return os.fdopen(fd, "r+", encoding="utf-8")

    def is_campaign_dir(self) -> bool:
        """Whether DIR holds ffplan's campaign record (campaign.json with its runs)."""
        try:
            check_replaceable(self.root / MANIFEST)
            data = json.loads((self.root / MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError, OutputError):
            return False
        return (isinstance(data, dict) and isinstance(data.get("runs"), dict)
                and isinstance(data.get("campaign_file"), str))

    def check_campaign_dir(self) -> None:
        """Refuse a DIR that is neither missing, empty, nor an ffplan campaign directory.

        Raises:
            OutputError: naming DIR (or the entry of it that ffplan cannot replace).
        """
        try:
            entries = set(os.listdir(self.root)) - {LOCK} if self.root.is_dir() else set()
        except OSError as err:
            raise OutputError(f"campaign output {self.root}: {err.strerror or err}") from err
        if entries and not self.is_campaign_dir():
            raise OutputError(f"{self.root} exists, is not empty and is not an ffplan campaign "
                              f"directory (no {MANIFEST} written by ffplan campaign); give a "
                              "new or empty directory")
        for name in REPORT_FILES:
            check_replaceable(self.root / name)
        for folder in (self.runs_dir, self.errors_dir, self.corrupt_dir, self.root / "figures"):
            if os.path.lexists(folder):
                real_dir(folder)

    def prepare(self, spec: CampaignSpec) -> list[str]:
        """Check DIR, write the manifest, drop stale temporaries, set unfinished runs aside.

        Returns:
            One message per run directory that was set aside to be planned again.

        Raises:
            ScenarioError: a finished run in DIR was planned from a different scenario.
            OutputError: DIR holds something that is not a campaign, or a link.
        """
        self.check_campaign_dir()
        manifest = self.read_manifest()
        known: dict[str, str] = manifest.get("runs", {})
        for run in spec.runs:
            old = known.get(run.run_id)
            if old is not None and old != run.fingerprint and self.is_finished(run.run_id):
                raise ScenarioError(
                    f"{self.root}: run {run.run_id} was planned with a different scenario "
                    f"(the scenario or [overrides] changed); use another output directory")
            known[run.run_id] = run.fingerprint
        manifest.update({"name": spec.name, "campaign_file": str(spec.path),
                         "scenario": str(spec.scenario_path), "runs": known,
                         "ffplan": versions()["ffplan"]})
        self.root.mkdir(parents=True, exist_ok=True)
        self.write_text(MANIFEST, json.dumps(manifest, indent=2) + "\n")
        real_dir(self.runs_dir, create=True)
        remove_stale(self.runs_dir, _TMP_PREFIX)
        return self._set_aside_unfinished(spec)

    def _set_aside_unfinished(self, spec: CampaignSpec) -> list[str]:
        """Move what is in the place of a run but not a finished run to DIR/corrupt/."""
        notes = []
        for run in spec.runs:
            path = self.run_dir(run.run_id)
            if not os.path.lexists(path) or self.is_finished(run.run_id):
                continue
            aside = self._set_aside(path)
            why = ("summary.json is not an ffplan summary (truncated or edited)"
                   if os.path.lexists(aside / "summary.json") else "not a finished run")
            notes.append(f"run {run.run_id}: {why}; moved to {aside} and planned again")
        return notes

    def _set_aside(self, path: Path) -> Path:
        """Move ``path`` to DIR/corrupt/<name>-<time>[-k] (nothing of it is removed)."""
        real_dir(self.corrupt_dir, create=True)
        stem = f"{path.name}-{time.strftime('%Y%m%d-%H%M%S')}"
        aside, k = self.corrupt_dir / stem, 1
        while os.path.lexists(aside):
            aside, k = self.corrupt_dir / f"{stem}-{k}", k + 1
        path.rename(aside)
        return aside

    def read_manifest(self) -> dict[str, Any]:
        """DIR/campaign.json, or an empty dict."""
        path = self.root / MANIFEST
        if not path.is_file():
            return {}
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as err:
            raise OutputError(f"{path} is not readable: {err}") from err
        return data if isinstance(data, dict) else {}

    def run_dir(self, run_id: str) -> Path:
        """DIR/runs/<run-id>."""
        return self.runs_dir / run_id

    def is_finished(self, run_id: str) -> bool:
        """Whether the run's directory is in place with a readable ffplan summary."""
        if not is_run_directory(self.run_dir(run_id)):
            return False
        try:
            self.summary(run_id)
        except OutputError:
            return False
        return True

    def summary(self, run_id: str) -> RunSummary:
        """summary.json of a finished run.

        Raises:
            OutputError: unreadable, or not an ffplan summary.
        """
        path = self.run_dir(run_id) / "summary.json"
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as err:
            raise OutputError(f"{path} is not readable: {err}") from err
        return RunSummary.from_json(data, str(path))

    def install(self, run_id: str, files: dict[str, bytes]) -> Path:
        """Write a run directory atomically (temporary sibling, then one rename)."""
        dest = self.run_dir(run_id)
        if self.is_finished(run_id):
            return dest
        tmp = make_owned_dir(real_dir(self.runs_dir, create=True), _TMP_PREFIX, f"{run_id}-")
        try:
            for rel, content in files.items():
                target = tmp / rel
                target.parent.mkdir(parents=True, exist_ok=True)
                with open(target, "xb") as fh:
                    fh.write(content)
                    fh.flush()
                    os.fsync(fh.fileno())
            if os.path.lexists(dest):  # something else came in its place meanwhile
                self._set_aside(dest)
            tmp.rename(dest)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        drop_marker(dest)
        with contextlib.suppress(FileNotFoundError, NotADirectoryError):
            os.unlink(self.error_path(run_id))
        return dest

    def error_path(self, run_id: str) -> Path:
        """DIR/errors/<run-id>.txt."""
        return self.errors_dir / f"{run_id}.txt"

    def record_error(self, run_id: str, message: str) -> None:
        """Keep the message of a failed run (it is retried on the next start)."""
        real_dir(self.errors_dir, create=True)
        write_atomic(self.error_path(run_id), (message.rstrip() + "\n").encode())

    def errors(self) -> dict[str, str]:
        """Messages of failed runs that have not succeeded since."""
        if not self.errors_dir.is_dir():
            return {}
        return {p.stem: p.read_text().strip() for p in sorted(self.errors_dir.glob("*.txt"))
                if not self.is_finished(p.stem)}

    def write_text(self, name: str, text: str) -> Path:
        """Write a file of DIR atomically, never through a link.

        Raises:
            OutputError: DIR/name is a link or not a regular file, or cannot be written.
        """
        return write_atomic(self.root / name, text.encode())
