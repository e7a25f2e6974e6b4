"""The campaign directory: DIR/runs/<run-id>/ (normal run directories), the manifest, errors.

A run is finished exactly when DIR/runs/<run-id>/summary.json exists. Runs are installed
atomically: written into a hidden temporary sibling, then renamed into place, so a campaign
killed at any moment leaves finished runs and at most some hidden temporary folders (removed
on the next start). DIR/campaign.json maps every run ever planned here to the fingerprint of
its resolved scenario, so a rerun with a changed scenario refuses to mix old and new results.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from ffplan.campaign.spec import CampaignSpec
from ffplan.errors import OutputError, ScenarioError

MANIFEST = "campaign.json"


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

    def prepare(self, spec: CampaignSpec) -> None:
        """Create the folders, drop stale temporaries, check and update the manifest.

        Raises:
            ScenarioError: a finished run in DIR was planned from a different scenario.
            OutputError: DIR holds something that is not a campaign.
        """
        if self.root.is_dir() and any(self.root.iterdir()) and not (
            (self.root / MANIFEST).is_file() or self.runs_dir.is_dir()
        ):
            raise OutputError(f"{self.root} exists, is not empty and is not a campaign directory")
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        for stale in self.runs_dir.glob(".*"):
            shutil.rmtree(stale, ignore_errors=True)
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
        """Whether the run's directory is in place."""
        return (self.run_dir(run_id) / "summary.json").is_file()

    def summary(self, run_id: str) -> dict[str, Any]:
        """summary.json of a finished run."""
        path = self.run_dir(run_id) / "summary.json"
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as err:
            raise OutputError(f"{path} is not readable: {err}") from err
        return data if isinstance(data, dict) else {}

    def install(self, run_id: str, files: dict[str, bytes]) -> Path:
        """Write a run directory atomically (temporary sibling, then one rename)."""
        dest = self.run_dir(run_id)
        if self.is_finished(run_id):
            return dest
        tmp = Path(tempfile.mkdtemp(prefix=f".{run_id}.", dir=self.runs_dir))
        try:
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
