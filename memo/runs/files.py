"""Run directories on disk: config, the robot used, atomic checkpoints, metrics (CSV + TensorBoard).

RUN/config.yaml            every setting needed to rebuild the run
RUN/robot/                 robot.xml, scene.xml, partition.json, spec.yaml (morphogen.output's files)
RUN/checkpoints/latest.pt  written atomically (temp file + os.replace); step_<N>.pt milestones
RUN/checkpoints/best.pt    imitation: the best validation NLL (what a later stage uses)
RUN/checkpoints/policy.json  the network config (PolicyConfig), beside the weights
RUN/metrics.csv, RUN/tb/   one row per update

Nothing is created until a stage has checked its inputs (`RunDir.create`), so a command that
fails on its input leaves no folder behind.
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from memo.errors import RunError

REQUIRED_KEYS = ("policy_config", "policy", "normalizer", "robot")
LATEST, BEST = "latest.pt", "best.pt"
# 2: checkpoints say their format. Format 1 (no "format" key): what runs written before 2026-12-15
# hold (tests/fixtures/format1-worm-6), read with the earlier meanings (memo.networks.config, memo.envs.stored_env_options) to
# evaluate or transfer from, never resumed (`resumable`).
CHECKPOINT_FORMAT = 2
READABLE_FORMATS = (1, CHECKPOINT_FORMAT)


def check_resumable(ckpt: dict, path: Path) -> None:
    """--resume continues only checkpoints of this format (their runs store every setting)."""
    if ckpt.get("format", 1) != CHECKPOINT_FORMAT:
        raise RunError(
            f"--resume: {path} was written by an earlier memo (checkpoint format {ckpt.get('format', 1)}); "
            "it can be evaluated and transferred from, not resumed: start a new run"
        )


def atomic_write_bytes(path: Path, write) -> None:
    """Write via a temp file in the same directory, then rename over `path` (atomic on POSIX)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, lambda f: f.write(text.encode()))


def save_torch(path: Path, state: dict[str, Any]) -> None:
    """torch.save, atomically, with the checkpoint format stamped in."""
    atomic_write_bytes(path, lambda f: torch.save({**state, "format": CHECKPOINT_FORMAT}, f))


def read_checkpoint(path: Path) -> dict[str, Any]:
    """Load a memo checkpoint; RunError with the reason if missing, corrupt or foreign."""
    if not path.is_file():
        raise RunError(f"no checkpoint at {path}")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # torch raises many types for truncated/garbage files
        raise RunError(f"{path} is corrupt or not a memo checkpoint ({type(err).__name__}: {err})") from None
    if not isinstance(ckpt, dict) or any(k not in ckpt for k in REQUIRED_KEYS):
        missing = [k for k in REQUIRED_KEYS if k not in (ckpt if isinstance(ckpt, dict) else {})]
        raise RunError(f"{path} is not a memo checkpoint (missing {missing})")
    if ckpt.get("format", 1) not in READABLE_FORMATS:
        raise RunError(
            f"{path} is a format-{ckpt['format']} checkpoint; this version of memo reads formats "
            f"{list(READABLE_FORMATS)}: upgrade memo to use it"
        )
    return ckpt


def global_rng_states() -> dict[str, Any]:
    """torch's and numpy's global generators. memo draws from its own generators, but a
    checkpoint carries these too so that a draw from them anywhere still resumes exactly."""
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state()}


def restore_global_rng_states(states: dict[str, Any] | None) -> None:
    if states:
        torch.set_rng_state(states["torch"])
        np.random.set_state(states["numpy"])


class RunDir:
    """One run's directory. `open(path, resume)` refuses to clobber an existing run."""

    def __init__(self, path: Path):
        self.path = Path(path)

    @property
    def config_path(self) -> Path:
        return self.path / "config.yaml"

    @property
    def checkpoints(self) -> Path:
        return self.path / "checkpoints"

    @property
    def latest(self) -> Path:
        return self.checkpoints / LATEST

    @property
    def best(self) -> Path:
        return self.checkpoints / BEST

    def has_checkpoint(self) -> bool:
        return self.latest.is_file()

    @classmethod
    def open(cls, path: str | Path, resume: bool) -> RunDir:
        """The run directory a stage will write; checked, not created (see `create`)."""
        run = cls(Path(path))
        if run.path.exists() and not run.path.is_dir():
            raise RunError(f"--out {run.path} is a file, not a directory")
        exists = run.path.is_dir() and any(run.path.iterdir())
        if resume:
            if not run.config_path.is_file():
                raise RunError(f"--resume: {run.path} holds no run (no config.yaml)")
            check_resumable(read_checkpoint(run.latest), run.latest)  # fail now, before touching anything
        elif run.config_path.is_file() and not run.has_checkpoint():
            raise RunError(
                f"{run.path} holds a run that stopped before its first checkpoint; delete it or pick another --out"
            )
        elif run.config_path.is_file():
            raise RunError(
                f"{run.path} already holds a run; pass --resume to continue it or pick another --out"
            )
        elif exists:
            raise RunError(f"{run.path} holds files that are not a memo run; pick an empty or new --out")
        return run

    def create(self) -> None:
        """Make the directory: called once a stage has checked all its inputs."""
        self.path.mkdir(parents=True, exist_ok=True)

    @classmethod
    def existing(cls, path: str | Path) -> RunDir:
        """A finished or running run to read from (expert, pretrained modules, eval)."""
        run = cls(Path(path))
        if not run.config_path.is_file():
            raise RunError(f"{run.path} is not a memo run (no config.yaml)")
        return run

    # -- config and robot -----------------------------------------------------------------------
    def write_config(self, config: dict[str, Any]) -> None:
        atomic_write_text(self.config_path, yaml.safe_dump(config, sort_keys=False))

    def read_config(self) -> dict[str, Any]:
        try:
            cfg = yaml.safe_load(self.config_path.read_text())
        except (OSError, yaml.YAMLError) as err:
            raise RunError(f"{self.config_path}: unreadable ({err})") from None
        if not isinstance(cfg, dict):
            raise RunError(f"{self.config_path}: not a memo config")
        from memo.envs import stored_env_options

        cfg["env_options"] = stored_env_options(cfg)
        return cfg

    def write_robot(self, robot) -> None:
        """Save what was built (morphogen.output's files: robot.xml, scene.xml, partition.json,
        spec.yaml) into RUN/robot, all or nothing: written beside it, then renamed into place."""
        from morphogen.output import write_files

        target = self.path / "robot"
        staging = Path(tempfile.mkdtemp(prefix=".robot.tmp-", dir=self.path))
        try:
            staging.chmod(0o755)
            write_files(robot, staging)
            if target.exists():
                shutil.rmtree(target)
            os.replace(staging, target)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise

    def partition_dict(self) -> dict | None:
        p = self.path / "robot" / "partition.json"
        return json.loads(p.read_text()) if p.is_file() else None

    # -- checkpoints ----------------------------------------------------------------------------
    def save_checkpoint(self, state: dict[str, Any], milestone: bool = False) -> None:
        self.checkpoints.mkdir(exist_ok=True)
        save_torch(self.latest, state)
        atomic_write_text(
            self.checkpoints / "policy.json", json.dumps(state["policy_config"], indent=2) + "\n"
        )
        if milestone:
            save_torch(self.checkpoints / f"step_{state.get('global_step', 0):09d}.pt", state)

    def save_best(self, state: dict[str, Any]) -> None:
        self.checkpoints.mkdir(exist_ok=True)
        save_torch(self.best, state)

    def load_checkpoint(self) -> dict[str, Any]:
        return read_checkpoint(self.latest)

    def best_or_latest_path(self) -> Path:
        """The checkpoint a downstream stage should use: best.pt when the run kept one."""
        return self.best if self.best.is_file() else self.latest

    def best_or_latest(self) -> dict[str, Any]:
        return read_checkpoint(self.best_or_latest_path())


class Metrics:
    """metrics.csv (one row per update) + TensorBoard scalars. On resume, rows past the
    checkpoint's update are dropped so the file reads as one uninterrupted run."""

    def __init__(self, run: RunDir, resume_from_update: int | None = None, key: str = "update"):
        self.csv_path = run.path / "metrics.csv"
        self.key = key
        self.fields: list[str] | None = None
        if resume_from_update is not None and self.csv_path.is_file():
            self._truncate(resume_from_update)
        elif self.csv_path.is_file():
            self.csv_path.unlink()
        from torch.utils.tensorboard import SummaryWriter

        self.tb = SummaryWriter(str(run.path / "tb"), purge_step=resume_from_update)

    def _truncate(self, upto: int) -> None:
        with self.csv_path.open() as f:
            rows = list(csv.DictReader(f))
        if rows and not _complete(rows[-1]):
            rows = rows[:-1]  # torn by a kill mid-write
        keep = [r for r in rows if int(float(r[self.key])) <= upto]
        if rows:
            self.fields = list(rows[0].keys())
            text = (
                ",".join(self.fields)
                + "\n"
                + "".join(",".join(r[k] for k in self.fields) + "\n" for r in keep)
            )
            atomic_write_text(self.csv_path, text)

    def log(self, row: dict[str, Any]) -> None:
        new = not self.csv_path.is_file()
        if self.fields is None:
            self.fields = list(row)
        with self.csv_path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.fields, extrasaction="ignore")
            if new:
                w.writeheader()
            w.writerow(row)
        step = int(row.get("steps", row.get(self.key, 0)))
        for k, v in row.items():
            if isinstance(v, (int, float)) and not (isinstance(v, float) and math.isnan(v)) and k != self.key:
                self.tb.add_scalar(k, v, step)

    def close(self) -> None:
        self.tb.close()


def _complete(row: dict) -> bool:
    """False for the torn last line a kill mid-write can leave (missing or empty fields)."""
    return None not in row and all(v not in (None, "") for v in row.values())
