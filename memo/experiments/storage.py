"""Where an experiment's run directories live when its jobs run on several machines.

A job works in node-local scratch; its inputs are pulled from a `Storage` before it starts and its
run directory is pushed back as it goes and when it ends. A storage is a local (or NFS) directory
or any fsspec URL (`s3://bucket/prefix` through s3fs, `gs://`, ...). Its layout:

    runs/<job>/blobs/<sha256>         file contents, named by their hash (written whole, then renamed)
    runs/<job>/checkpoint.json        the last pushed snapshot: {"files": {relpath: {sha256, size}}}
    runs/<job>/experiment-job.json    the done marker: the job's result and its final file list
    runs/<job>/running.json           while it runs: its node, process and last beat (HEARTBEAT)
    logs/<job>.log, logs/<job>.failed.json (its last attempt's error), experiment-summary.json

The protocol, so that nobody ever takes a half-pushed run for a whole one:

- a push uploads every blob the run's files need first, then writes the file list: a snapshot
  (checkpoint.json) or the done marker. Both are one small object written in one piece (a
  single PUT on an object store; a temp file renamed over it on a filesystem), so a reader sees
  the previous list or the new one, never a mix; the blobs a list names are all there before it.
- a job is done exactly when its done marker exists; it is written last, after the final push.
  A push interrupted anywhere before (a node lost mid-upload) leaves no marker: the job is not
  done, and a job that needs it refuses to start.
- a pull downloads the blobs of a list, checks each one's size and sha256, writes them into a
  folder beside the destination and renames that folder into place only when all are there.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import os
import shutil
import socket
import tempfile
import threading
import time
from pathlib import Path

from memo.errors import RunError
from memo.runs.files import atomic_write_bytes

CHECKPOINT = "checkpoint.json"
HEARTBEAT = "running.json"  # renewed every push interval while the job's process runs
DONE = "experiment-job.json"  # == runner.DONE_MARKER: the same name in a pulled run directory
LATEST = "checkpoints/latest.pt"  # a run's resumable checkpoint, relative to its run directory
PULLED = ".memo-pulled.json"  # in a pulled copy: the file list it was pulled from
SKIP_SUFFIXES = (".tmp",)  # atomic writers' temp files (memo.runs.files.atomic_write_bytes)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _digest(files: dict) -> str:
    return _sha256(json.dumps(files, sort_keys=True).encode())


def checkpoint_progress(data: bytes) -> dict[str, int]:
    """How far a run's latest.pt (its bytes) is: {"global_step": n} (PPO) and/or {"iteration": n}
    (DAgger); {} for bytes that are not a memo checkpoint."""
    import torch

    try:
        ckpt = torch.load(io.BytesIO(data), map_location="cpu", weights_only=False)
    except Exception:  # torch raises many types for bytes that are no checkpoint
        return {}
    if not isinstance(ckpt, dict):
        return {}
    return {key: int(ckpt[key]) for key in ("global_step", "iteration") if isinstance(ckpt.get(key), int)}


class Storage:
    """An experiment's storage location: a directory path or an fsspec URL."""

    def __init__(self, uri: str | os.PathLike):
        try:
            import fsspec
        except ImportError:
            raise RunError("--storage needs fsspec: pip install -e '.[ray]'") from None
        uri = str(uri)
        if "://" not in uri:
            uri = str(Path(uri).expanduser().resolve())
        self.uri = uri
        try:
            self.fs, self.base = fsspec.core.url_to_fs(uri)
        except (ImportError, ValueError) as err:
            raise RunError(f"--storage {uri}: {err} (s3:// needs s3fs: pip install -e '.[ray]')") from None
        self.base = self.base.rstrip("/")
        protocols = self.fs.protocol if isinstance(self.fs.protocol, tuple) else (self.fs.protocol,)
        self.local = "file" in protocols or "local" in protocols

    def __repr__(self) -> str:
        return f"Storage({self.uri!r})"

    # -- objects --------------------------------------------------------------------------------
    def _key(self, *parts: str) -> str:
        return "/".join([self.base, *(p.strip("/") for p in parts)])

    def _invalidate(self, key: str) -> None:
        with contextlib.suppress(Exception):
            self.fs.invalidate_cache(key)

    def put_bytes(self, key: str, data: bytes) -> None:
        """Write one object whole: readers see the old content or the new, never part of it."""
        path = self._key(key)
        if self.local:
            atomic_write_bytes(Path(path), lambda f: f.write(data))
        else:  # one PUT: an object store makes it visible only once it is complete
            self.fs.pipe_file(path, data)
            self._invalidate(path)

    def get_bytes(self, key: str) -> bytes | None:
        path = self._key(key)
        self._invalidate(path)
        try:
            return self.fs.cat_file(path)
        except FileNotFoundError:
            return None

    def exists(self, key: str) -> bool:
        path = self._key(key)
        self._invalidate(path)
        return self.fs.exists(path)

    def delete(self, key: str) -> None:
        with contextlib.suppress(FileNotFoundError):
            self.fs.rm_file(self._key(key))

    def get_json(self, key: str) -> dict | None:
        data = self.get_bytes(key)
        if data is None:
            return None
        try:
            return json.loads(data)
        except ValueError:
            return None  # cannot happen with whole-object writes; treated as absent

    def put_json(self, key: str, obj) -> None:
        self.put_bytes(key, json.dumps(obj, indent=2).encode())

    # -- runs -----------------------------------------------------------------------------------
    def done(self, name: str) -> dict | None:
        """The done marker of job `name` ({"result": ..., "files": ...}), None if not done."""
        marker = self.get_json(f"runs/{name}/{DONE}")
        return marker if marker and "files" in marker else None

    def checkpoint(self, name: str) -> dict | None:
        """The last snapshot pushed while job `name` ran ({"files": ...}), None if none."""
        snap = self.get_json(f"runs/{name}/{CHECKPOINT}")
        return snap if snap and "files" in snap else None

    def push(self, name: str, run_dir: Path, uploaded: set[str] | None = None) -> dict:
        """Upload the blobs of `run_dir`'s files that are not up yet, then its file list as job
        `name`'s snapshot. `uploaded`: hashes known to be up (updated). Returns the file list."""
        uploaded = set() if uploaded is None else uploaded
        files, progress = {}, {}
        for rel, data in _read_files(run_dir):
            sha = _sha256(data)
            if sha not in uploaded:
                self.put_bytes(f"runs/{name}/blobs/{sha}", data)
                uploaded.add(sha)
            files[rel] = {"sha256": sha, "size": len(data)}
            if rel == LATEST:  # how far the snapshot is, for `memo experiment status --storage`
                progress = checkpoint_progress(data)
        snapshot = {"files": files, "time": time.time(), "progress": progress}
        self.put_json(f"runs/{name}/{CHECKPOINT}", snapshot)
        return files

    def mark_done(self, name: str, files: dict, result: dict) -> None:
        """Job `name` is done: written only after `push` returned its final file list."""
        self.put_json(f"runs/{name}/{DONE}", {"result": result, "files": files})

    def prune(self, name: str, keep: dict) -> None:
        """Delete job `name`'s blobs that the file list `keep` does not name."""
        wanted = {f["sha256"] for f in keep.values()}
        prefix = self._key(f"runs/{name}/blobs")
        self._invalidate(prefix)
        try:
            present = self.fs.ls(prefix, detail=False)
        except FileNotFoundError:
            return
        for path in present:
            if path.rsplit("/", 1)[-1] not in wanted:
                with contextlib.suppress(FileNotFoundError):
                    self.fs.rm_file(path)

    def beat(self, name: str, every_s: float) -> None:
        """Job `name` is running here: its node, process and the time, renewed every `every_s`."""
        beat = {"host": socket.gethostname(), "pid": os.getpid(), "time": time.time(), "every_s": every_s}
        self.put_json(f"runs/{name}/{HEARTBEAT}", beat)

    def running(self, name: str, now: float | None = None) -> dict | None:
        """Job `name`'s heartbeat if it is fresh (renewed within three of its intervals and a
        minute of clock difference between nodes), else None: its process ended or its node died."""
        beat = self.get_json(f"runs/{name}/{HEARTBEAT}")
        if not beat or "time" not in beat:
            return None
        age = (time.time() if now is None else now) - float(beat["time"])
        return beat if age <= 3 * float(beat.get("every_s", 30.0)) + 60.0 else None

    def stop_beating(self, name: str) -> None:
        self.delete(f"runs/{name}/{HEARTBEAT}")

    def mark_failed(self, name: str, result: dict) -> None:
        """Job `name`'s last attempt failed: its result (the error), until an attempt clears it."""
        self.put_json(failure_key(name), result)

    def failure(self, name: str) -> dict | None:
        """The result of job `name`'s last attempt if it failed, else None."""
        return self.get_json(failure_key(name))

    def clear_failure(self, name: str) -> None:
        self.delete(failure_key(name))

    def forget(self, name: str) -> None:
        """Remove everything of job `name` (a run to start over)."""
        with contextlib.suppress(FileNotFoundError):
            self.fs.rm(self._key(f"runs/{name}"), recursive=True)

    def pull(self, name: str, files: dict, dest: Path) -> None:
        """Make `dest` hold exactly `files` of job `name`, each checked against its hash; the
        folder is swapped in whole. A `dest` already pulled from the same list is kept."""
        dest = Path(dest)
        digest = _digest(files)
        with contextlib.suppress(OSError, ValueError):
            if json.loads((dest / PULLED).read_text())["digest"] == digest:
                return
        dest.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{dest.name}.pull-", dir=dest.parent))
        try:
            for rel, meta in files.items():
                data = self.get_bytes(f"runs/{name}/blobs/{meta['sha256']}")
                if data is None or len(data) != meta["size"] or _sha256(data) != meta["sha256"]:
                    raise RunError(f"{self.uri}: runs/{name}: {rel} is missing or damaged in storage")
                target = staging / rel
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(data)
            (staging / PULLED).write_text(json.dumps({"digest": digest}))
            if dest.exists():
                shutil.rmtree(dest)
            os.replace(staging, dest)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise

    def pull_done(self, name: str, dest: Path) -> dict:
        """Pull finished job `name` into `dest` (its done marker too); RunError if not done."""
        marker = self.done(name)
        if marker is None:
            raise RunError(f"{self.uri}: {name} is not done (no complete push); it cannot be used yet")
        self.pull(name, marker["files"], dest)
        marker_path = Path(dest) / DONE
        if not marker_path.is_file():
            marker_path.write_text(json.dumps(marker["result"], indent=2))
        return marker

    def put_file(self, key: str, local: Path) -> None:
        self.put_bytes(key, Path(local).read_bytes())


def log_name(name: str) -> str:
    """Job `name`'s log file name, under a root's (or storage's) logs/."""
    return f"{name.replace('/', '__')}.log"


def failure_name(name: str) -> str:
    """Beside its log: the record of job `name`'s last attempt, if it failed."""
    return log_name(name).replace(".log", ".failed.json")


def log_key(name: str) -> str:
    return f"logs/{log_name(name)}"


def failure_key(name: str) -> str:
    return f"logs/{failure_name(name)}"


def _read_files(run_dir: Path):
    """(relative path, bytes) of every file of a run directory. checkpoints/latest.pt first: what
    is read after it is as new or newer (the metrics rows past it, which a resume cuts; the
    DAgger data it needs), so a snapshot taken while the run writes still resumes."""
    run_dir = Path(run_dir)
    paths = sorted(p for p in run_dir.rglob("*") if p.is_file())
    latest = run_dir / LATEST
    paths.sort(key=lambda p: p != latest)
    for p in paths:
        rel = p.relative_to(run_dir).as_posix()
        if rel in (DONE, PULLED) or p.name.endswith(SKIP_SUFFIXES):
            continue
        try:
            data = p.read_bytes()
        except FileNotFoundError:  # replaced or removed while listing
            continue
        yield rel, data


class CheckpointPusher:
    """While a job runs, push its run directory whenever its latest checkpoint changes (a
    background thread), so that a job whose node dies resumes elsewhere from the last push."""

    def __init__(self, storage: Storage, name: str, run_dir: Path, every_s: float = 5.0):
        self.storage, self.name, self.run_dir, self.every_s = storage, name, Path(run_dir), every_s
        self.uploaded: set[str] = set()
        self.files: dict | None = None
        self.pushes = 0
        self._stamp = None
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._loop, name=f"push {name}", daemon=True)
        self.error: BaseException | None = None

    def __enter__(self):
        self._beat()
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        with contextlib.suppress(Exception):  # a stale beat goes out of date by itself
            self.storage.stop_beating(self.name)

    def _beat(self) -> None:
        try:
            self.storage.beat(self.name, self.every_s)
        except Exception as err:  # retried on the next tick; until then status may not see it running
            self.error = err

    def _loop(self) -> None:
        while not self._stop.wait(self.every_s):
            self._beat()
            try:
                self.push_if_changed()
            except Exception as err:  # a failed periodic push is retried on the next tick
                self.error = err

    def push_if_changed(self) -> bool:
        latest = self.run_dir / LATEST
        try:
            st = latest.stat()
        except FileNotFoundError:
            return False
        stamp = (st.st_mtime_ns, st.st_size, st.st_ino)
        if stamp == self._stamp:
            return False
        with self._lock:
            previous = self.files
            self.files = self.storage.push(self.name, self.run_dir, self.uploaded)
            self._stamp = stamp
            self.pushes += 1
            if previous is not None:  # blobs only the snapshot before last named
                self._drop({f["sha256"] for f in previous.values()})
        return True

    def _drop(self, candidates: set[str]) -> None:
        keep = {f["sha256"] for f in (self.files or {}).values()}
        for sha in candidates - keep:
            self.storage.delete(f"runs/{self.name}/blobs/{sha}")
            self.uploaded.discard(sha)


@contextlib.contextmanager
def file_lock(path: Path):
    """An exclusive lock on `path` (created), for jobs of one node that pull the same input."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def storage_apart(storage: str | os.PathLike | None, root: Path) -> Storage | None:
    """The `--storage` given, unless there is none or it is the root itself (where every job
    then works directly, as on one machine)."""
    if storage is None or ("://" not in str(storage) and Path(storage).resolve() == Path(root).resolve()):
        return None
    return Storage(storage)


def scratch_root(storage: Storage, experiment: str, scale: str) -> Path:
    """This node's working folder for an experiment: under $MEMO_SCRATCH (default: the temp
    folder's memo-scratch), one per (experiment, scale, storage)."""
    base = Path(os.environ.get("MEMO_SCRATCH") or Path(tempfile.gettempdir()) / "memo-scratch")
    tag = _sha256(storage.uri.encode())[:10]
    return base / f"{experiment}-{scale}-{tag}"
