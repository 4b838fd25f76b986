"""What runs inside a worker process (process pool or Dask worker).

Cross-process signals go through the job's directory, so they work for any executor whose workers
see the data directory:
    cancel        flag file; its text is the reason ("cancelled by request", "timeout")
    progress.json {"progress": f, "message": m}, rewritten atomically at most every 0.1 s
    worker.pid    the worker's pid, so the server can hard-kill a computation that ignores cancel
    result.json   the result, written atomically before the function returns
Errors come back as problem dicts (the core's exceptions do not survive pickling).
"""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

from ..problems import from_exception, too_much_work
from ..storage.files import write_bytes_atomic, write_json_atomic

PROGRESS_INTERVAL_S = 0.1
#: scheduling niceness added to every worker process
WORKER_NICE = 5
#: the running job's directory (<data dir>/jobs/<id>): operations find the data dir's datasets from it
CURRENT_JOB_DIR: Path | None = None
CANCEL_POLL_S = 0.02


def init_worker() -> None:
    """Pool initializer: Ctrl-C belongs to the server; exit when the server dies; load the kernels."""
    import sys

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        # computations yield the CPU to the server's event loop: health and cheap answers stay fast
        # while every core computes
        os.nice(WORKER_NICE)
    except OSError:
        pass
    _watch_parent()
    if "dmflab_api.jobs.preload" in sys.modules:
        return  # forked from the fork server that loaded them already (executors._forkserver)
    import dmflab

    dmflab.warmup()


#: pid of the server this worker computes for; set by executors._isolated_worker, whose processes are
#: children of a fork server that may outlive a killed server (so the parent pid says nothing)
SERVER_PID: int | None = None


def server_alive(parent: int) -> bool:
    """False once the server is gone: SERVER_PID (when known) has exited or is a zombie, or this
    process has been re-parented away from `parent`."""
    if SERVER_PID is None:
        return os.getppid() == parent
    try:
        os.kill(SERVER_PID, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{SERVER_PID}/stat") as f:
            return f.read().rsplit(")", 1)[-1].split()[0] != "Z"
    except OSError:
        return True   # no /proc: existence is all we can tell


def _watch_parent(interval_s: float = 0.5) -> None:
    """An idle pool worker waits on a queue whose pipe it holds open itself, so it would outlive a
    killed server forever; this thread ends the process once the server is gone (the compiled
    kernels release the GIL, so it also runs while a computation is under way)."""
    import threading

    parent = os.getppid()

    def watch():
        while True:
            time.sleep(interval_s)
            if not server_alive(parent):
                os._exit(0)

    threading.Thread(target=watch, name="dmflab-parent-watch", daemon=True).start()


def ping() -> int:
    return os.getpid()


class CancelSignal:
    """cancel() for the core: True once the flag file exists, the deadline passed or the server died."""

    def __init__(self, job_dir: Path | None, deadline: float):
        self.flag = None if job_dir is None else Path(job_dir) / "cancel"
        self.deadline = deadline
        self.parent = os.getppid()
        self.reason: str | None = None
        self._next_poll = 0.0

    def __call__(self) -> bool:
        if self.reason is not None:
            return True
        now = time.time()
        if now > self.deadline:
            self.reason = "timeout"
            return True
        if now < self._next_poll:
            return False
        self._next_poll = now + CANCEL_POLL_S
        if self.flag is not None and self.flag.exists():
            try:
                self.reason = self.flag.read_text().strip() or "cancelled by request"
            except OSError:
                self.reason = "cancelled by request"
            return True
        if not server_alive(self.parent):  # the server is gone: nobody wants the result
            self.reason = "server gone"
            return True
        return False


class ProgressFile:
    def __init__(self, job_dir: Path):
        self.path = Path(job_dir) / "progress.json"
        self._last = 0.0

    def __call__(self, fraction: float, message: str = "") -> None:
        now = time.monotonic()
        if now - self._last < PROGRESS_INTERVAL_S and fraction < 1.0:
            return
        self._last = now
        f = min(1.0, max(0.0, float(fraction)))
        try:
            write_json_atomic(self.path, {"progress": f, "message": str(message)[:500]})
        except (OSError, ValueError):
            pass  # progress is advisory; never fail a job because it could not be reported


def run_sync(name: str, payload: dict, limit_s: float, mark: str | None = None) -> tuple[str, object]:
    """A synchronous analysis: ("ok", JSON bytes) or ("problem", problem dict). `mark`: a file that
    receives "<pid>" when the computation starts, so the server times it from then, not from when
    it was queued, and can stop this worker alone."""
    from .kinds import SYNC

    if mark is not None:
        try:
            Path(mark).write_text(str(os.getpid()))
        except OSError:
            pass
    op = SYNC[name]
    cancel = CancelSignal(None, time.time() + limit_s)
    try:
        req = op.request.model_validate(payload)
        out = op.run(req, progress=None, cancel=cancel)
        return "ok", json.dumps(out, allow_nan=False, separators=(",", ":")).encode()
    except BaseException as exc:  # noqa: BLE001 - every failure must reach the client as a problem
        from dmflab.errors import Cancelled

        if isinstance(exc, Cancelled) and cancel.reason == "timeout":
            return "problem", too_much_work(limit_s).to_dict()
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        return "problem", from_exception(exc).to_dict()


def run_job(kind: str, payload: dict, job_dir: str, deadline: float) -> dict:
    """One job: {"status": "succeeded", "bytes": n} | {"status": "cancelled", "reason": r}
    | {"status": "failed", "problem": {...}}."""
    from dmflab.errors import Cancelled

    from .kinds import KINDS

    global CURRENT_JOB_DIR
    jd = Path(job_dir)
    jd.mkdir(parents=True, exist_ok=True)
    CURRENT_JOB_DIR = jd
    (jd / "worker.pid").write_text(str(os.getpid()))
    cancel = CancelSignal(jd, deadline)
    progress = ProgressFile(jd)
    try:
        op = KINDS[kind]
        req = op.request.model_validate(payload)
        progress(0.0, "started")
        out = op.run(req, progress=progress, cancel=cancel)
        data = json.dumps(out, allow_nan=False, separators=(",", ":")).encode()
        n = write_bytes_atomic(jd / "result.json", data)
        progress(1.0, "done")
        return {"status": "succeeded", "bytes": n}
    except Cancelled:
        return {"status": "cancelled", "reason": cancel.reason or "cancelled"}
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as exc:  # noqa: BLE001
        if cancel.reason is not None:
            return {"status": "cancelled", "reason": cancel.reason}
        return {"status": "failed", "problem": from_exception(exc).to_dict()}
    finally:
        try:
            (jd / "worker.pid").unlink()
        except OSError:
            pass
