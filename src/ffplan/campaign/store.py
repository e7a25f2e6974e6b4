"""The campaign directory: DIR/runs/<run-id>/ (normal run directories), the manifest, errors.

A run is finished exactly when DIR/runs/<run-id>/summary.json is an ffplan summary (a JSON
object with the ffplan version). Runs are installed atomically: written into a hidden temporary
sibling, then renamed into place, so a campaign killed at any moment leaves finished runs and
at most some hidden temporary folders (removed on the next start). A run directory whose
summary.json is not a summary (truncated, edited, ``[]``) is moved to DIR/corrupt/ on the next
start, said so, and planned again. DIR/campaign.json maps every run ever planned here to the
fingerprint of its resolved scenario, so a rerun with a changed scenario refuses to mix old and
new results. DIR/.lock keeps a second campaign from running in the same DIR at the same time.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ffplan.campaign.spec import CampaignSpec
from ffplan.errors import OutputError, ScenarioError
from ffplan.run.outdir import honour_umask, is_run_directory
from ffplan.run.summary import RunSummary

MANIFEST = "campaign.json"
LOCK = ".lock"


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
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            fh = open(self.root / LOCK, "a+", encoding="utf-8")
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

    def prepare(self, spec: CampaignSpec) -> list[str]:
        """Create the folders, drop stale temporaries, set corrupt runs aside, check the manifest.

        Returns:
            One message per run directory that was set aside to be planned again.

        Raises:
            ScenarioError: a finished run in DIR was planned from a different scenario.
            OutputError: DIR holds something that is not a campaign.
        """
        entries = [p.name for p in self.root.iterdir()] if self.root.is_dir() else []
        if set(entries) - {LOCK} and not (
            (self.root / MANIFEST).is_file() or self.runs_dir.is_dir()
        ):
            raise OutputError(f"{self.root} exists, is not empty and is not a campaign directory")
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        for stale in self.runs_dir.glob(".*"):
            shutil.rmtree(stale, ignore_errors=True)
        notes = self._set_aside_corrupt(spec)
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
                         "scenario": str(spec.scenario_path), "runs": known})
        self._write_json(self.root / MANIFEST, manifest)
        return notes

    def _set_aside_corrupt(self, spec: CampaignSpec) -> list[str]:
        """Move run directories whose summary.json is not a summary to DIR/corrupt/."""
        notes = []
        for run in spec.runs:
            path = self.run_dir(run.run_id)
            if not path.exists() or self.is_finished(run.run_id):
                continue
            if not (path / "summary.json").exists():
                continue  # an incomplete directory from elsewhere: install() replaces it
            self.corrupt_dir.mkdir(exist_ok=True)
            aside = self.corrupt_dir / f"{run.run_id}-{time.strftime('%Y%m%d-%H%M%S')}"
            path.rename(aside)
            notes.append(f"run {run.run_id}: summary.json is not an ffplan summary (truncated "
                         f"or edited); moved to {aside} and planned again")
        return notes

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
        tmp = Path(tempfile.mkdtemp(prefix=f".{run_id}.", dir=self.runs_dir))
        try:
            honour_umask(tmp)
            for rel, content in files.items():
                target = tmp / rel
                target.parent.mkdir(parents=True, exist_ok=True)
                with open(target, "wb") as fh:
                    fh.write(content)
                    fh.flush()
                    os.fsync(fh.fileno())
            if dest.exists():  # an incomplete directory from elsewhere: replace it
                shutil.rmtree(dest)
            tmp.rename(dest)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        self.error_path(run_id).unlink(missing_ok=True)
        return dest

    def error_path(self, run_id: str) -> Path:
        """DIR/errors/<run-id>.txt."""
        return self.errors_dir / f"{run_id}.txt"

    def record_error(self, run_id: str, message: str) -> None:
        """Keep the message of a failed run (it is retried on the next start)."""
        self.errors_dir.mkdir(parents=True, exist_ok=True)
        self.error_path(run_id).write_text(message.rstrip() + "\n")

    def errors(self) -> dict[str, str]:
        """Messages of failed runs that have not succeeded since."""
        if not self.errors_dir.is_dir():
            return {}
        return {p.stem: p.read_text().strip() for p in sorted(self.errors_dir.glob("*.txt"))
                if not self.is_finished(p.stem)}

    @staticmethod
    def _write_json(path: Path, data: dict[str, Any]) -> None:
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text(json.dumps(data, indent=2) + "\n")
        os.replace(tmp, path)

    def write_text(self, name: str, text: str) -> Path:
        """Write a report file atomically."""
        path = self.root / name
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
        return path
