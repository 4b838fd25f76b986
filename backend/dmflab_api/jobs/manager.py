"""The job manager: a bounded queue in front of the executor, owned by the event loop.

The SQL store holds every job record (the truth after a restart); while a job is queued or running
the manager also keeps it in memory with its live progress. CPU work happens only in the executor's
workers. A monitor task reads progress files, enforces the hard timeout and hard-kills a worker that
did not stop within a grace period after its cancel flag was set.
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
import shutil
import time
import uuid
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from ..problems import ApiProblem
from ..storage.db import FINISHED_STATES, utcnow
from ..storage.files import write_json_atomic
from . import worker
from .executors import BrokenProcessPool

log = logging.getLogger("dmflab_api.jobs")

RESTART_REASON = "server restarted while the job was running"
SHUTDOWN_REASON = "server shut down while the job was running"
CANCEL_WAIT_S = 1.5      # DELETE waits this long for the worker to acknowledge
KILL_GRACE_S = 2.0       # then (or past the timeout) the worker is killed
MONITOR_S = 0.1
DB_PROGRESS_S = 1.0      # live progress is persisted at most this often
MAX_ATTEMPTS = 2         # a job whose worker was lost through no fault of its own runs again once
DB_RETRIES = (0.05, 0.2, 0.5)   # a record write that fails is tried again after these pauses [s]
REPAIR_S = 1.0           # the monitor retries pending final writes and repairs stale records this often
CLEANUP_S = 600.0        # results older than the retention are deleted this often
FINAL_FILE = "final.json"  # a job's final record, kept in its directory until the database has it


def _db_error(exc: BaseException) -> bool:
    """A database that failed (locked, unreachable, restarted), not a bug in the statement."""
    try:
        from sqlalchemy.exc import DBAPIError, OperationalError, TimeoutError as PoolTimeout
    except ImportError:  # pragma: no cover
        return False
    return isinstance(exc, (OperationalError, PoolTimeout)) or (isinstance(exc, DBAPIError) and exc.connection_invalidated)


def db_unavailable(exc: BaseException | None = None) -> ApiProblem:
    return ApiProblem(503, "database-unavailable", "Database unavailable",
                      "the database did not answer; retry shortly", headers={"Retry-After": "2"})


def problem(slug: str, title: str, detail: str, status: int) -> dict:
    return ApiProblem(status, slug, title, detail).to_dict()


@dataclass
class Active:
    id: str
    kind: str
    payload: dict
    dir: Path
    status: str = "queued"           # queued | running | cancelled (cancelled while its worker winds down)
    progress: float = 0.0
    message: str = "queued"
    started: object = None
    started_mono: float = 0.0
    attempts: int = 0
    kill_at: float | None = None     # monotonic time after which the worker is killed
    kill_reason: str | None = None
    killed: bool = False
    progress_mtime: float = 0.0
    db_progress_at: float = 0.0
    progress_writing: bool = False
    changed: asyncio.Event = field(default_factory=asyncio.Event)
    done: asyncio.Event = field(default_factory=asyncio.Event)


class JobManager:
    def __init__(self, settings, store, executor):
        self.settings = settings
        self.store = store
        self.executor = executor
        self.jobs_dir = Path(settings.data_dir) / "jobs"
        self.active: dict[str, Active] = {}
        self.queue: deque[str] = deque()
        self.closing = False
        self._db_lock = asyncio.Lock()
        self._monitor: asyncio.Task | None = None
        self._tasks: set[asyncio.Task] = set()
        self._mean_s = 5.0
        #: final writes the database refused: job id → (fields, result (path, bytes) or None)
        self.pending: dict[str, tuple[dict, tuple | None]] = {}
        self._finishing: set[str] = set()   # popped from `active`, final write under way
        self.deleted: set[str] = set()      # deleted while their worker winds down: nothing more is written
        self.repaired = 0                   # stale records repaired by the monitor
        self.db_ok = True                   # the last record write's outcome
        self._next_repair = 0.0
        self._next_cleanup = 0.0
        self._repair_task: asyncio.Task | None = None
        self._cleanup_task: asyncio.Task | None = None

    # ------------------------------------------------------------------------ life cycle
    async def start(self) -> list[str]:
        self.jobs_dir.mkdir(parents=True, exist_ok=True)
        await asyncio.to_thread(self._replay_final_files)
        stale = await asyncio.to_thread(self.store.fail_stale_jobs,
                                        problem("server-restarted", "Job lost", RESTART_REASON, 503))
        if stale:
            log.warning("marked %d job(s) failed: %s", len(stale), RESTART_REASON)
        self._monitor = asyncio.create_task(self._monitor_loop())
        return stale

    async def stop(self) -> None:
        self.closing = True
        for jid in list(self.queue):
            await self._finish(jid, "failed", problem("server-shutdown", "Job lost", SHUTDOWN_REASON, 503),
                               SHUTDOWN_REASON)
        self.queue.clear()
        running = [a for a in self.active.values()]
        for a in running:
            self._flag(a, "server shutting down")
        if running:
            await asyncio.wait([asyncio.create_task(a.done.wait()) for a in running], timeout=KILL_GRACE_S)
        for a in list(self.active.values()):
            await self._finish(a.id, "failed", problem("server-shutdown", "Job lost", SHUTDOWN_REASON, 503),
                               SHUTDOWN_REASON)
        if self._monitor:
            self._monitor.cancel()
        for t in (self._repair_task, self._cleanup_task):
            if t is not None:
                t.cancel()
        if self._tasks:
            await asyncio.wait(list(self._tasks), timeout=5)

    # ---------------------------------------------------------------------------- counts
    @property
    def n_queued(self) -> int:
        return len(self.queue)

    @property
    def n_running(self) -> int:
        return sum(1 for a in self.active.values() if a.status != "queued")

    @property
    def capacity(self) -> int:
        return self.settings.max_queued

    def _retry_after(self) -> int:
        return int(min(60, max(1, math.ceil(self._mean_s))))

    # -------------------------------------------------------------------------------- API
    async def submit(self, kind: str, payload: dict, *, owner: str | None = None):
        if self.closing:
            raise ApiProblem(503, "shutting-down", "Server shutting down", "no new jobs are accepted",
                             headers={"Retry-After": "5"})
        if len(self.active) >= self.capacity:
            ra = self._retry_after()
            raise ApiProblem(429, "queue-full", "Job queue full",
                             f"{len(self.active)} jobs are queued or running (capacity {self.capacity}); "
                             f"retry in about {ra} s", headers={"Retry-After": str(ra)})
        jid = uuid.uuid4().hex
        a = Active(id=jid, kind=kind, payload=payload, dir=self.jobs_dir / jid)
        self.active[jid] = a  # reserve the slot before the first await
        try:
            await asyncio.to_thread(write_json_atomic, a.dir / "params.json", {"kind": kind, "params": payload})
            row = await self._db(self.store.insert_job, _retry=False, id=jid, kind=kind, status="queued",
                                 progress=0.0, message="queued", params=payload, created=utcnow(), attempts=0,
                                 owner=owner)
        except BaseException as exc:
            self.active.pop(jid, None)
            if _db_error(exc):
                self.db_ok = False
                raise db_unavailable(exc) from None
            raise
        self.queue.append(jid)
        self._dispatch()
        return row

    async def record(self, jid: str):
        """The job's record: the stored row with the live status and progress of an active job (and the
        final state of a job whose final write the database has not taken yet)."""
        if jid in self.deleted:
            return None
        row = await asyncio.to_thread(self.store.get_job, jid)
        if row is None:
            return None
        self._overlay_pending(row)
        a = self.active.get(jid)
        if a is not None and a.status in ("queued", "running") and row.status not in FINISHED_STATES:
            row.status, row.progress, row.message = a.status, a.progress, a.message
            row.started = a.started or row.started
        return row

    async def list(self, *, owner: str | None = None):
        rows = await asyncio.to_thread(self.store.list_jobs, owner=owner)
        for row in rows:
            self._overlay_pending(row)
            a = self.active.get(row.id)
            if a is not None and a.status in ("queued", "running") and row.status not in FINISHED_STATES:
                row.status, row.progress, row.message = a.status, a.progress, a.message
        return rows

    async def page(self, *, limit: int, offset: int, owner: str | None = None):
        """(rows newest first, total) with the live state of active jobs."""
        rows, total = await asyncio.to_thread(self.store.page, "jobs", limit=limit, offset=offset, owner=owner)
        for row in rows:
            self._overlay_pending(row)
            a = self.active.get(row.id)
            if a is not None and a.status in ("queued", "running") and row.status not in FINISHED_STATES:
                row.status, row.progress, row.message = a.status, a.progress, a.message
        return rows, total

    def _overlay_pending(self, row) -> None:
        p = self.pending.get(row.id)
        if p is not None:
            for k, v in p[0].items():
                setattr(row, k, v)

    async def cancel_job(self, jid: str):
        """POST /api/jobs/{id}/cancel: cancel a queued or running job; a finished one is left as it is.
        Idempotent: the answer is the job's record every time (None: no such job)."""
        a = self.active.get(jid)
        if a is None or a.status == "cancelled":
            return await self.record(jid)
        if a.status == "queued":
            try:
                self.queue.remove(jid)
            except ValueError:
                pass
            await self._finish(jid, "cancelled", None, "cancelled by request")
        elif a.status == "running":
            self._flag(a, "cancelled by request")
            try:
                await asyncio.wait_for(asyncio.shield(a.done.wait()), CANCEL_WAIT_S)
            except asyncio.TimeoutError:
                # the worker winds down (or is killed) in the background; the job is cancelled now
                a.status = "cancelled"
                await self._soft_db(self.store.update_job, jid, status="cancelled", finished=utcnow(),
                                    message="cancelled by request")
                self._notify(a)
        return await self.record(jid)

    async def delete_job(self, jid: str) -> bool:
        """DELETE /api/jobs/{id}: a queued or running job is cancelled first, then the record and the
        result go. True when it existed; a repeated DELETE finds nothing (404, docs/api.md)."""
        if jid in self.deleted:
            return False
        a = self.active.get(jid)
        if a is None:
            row = await asyncio.to_thread(self.store.get_job, jid)
            if row is None:
                return False
        else:
            await self.cancel_job(jid)
        self.deleted.add(jid)          # whatever its worker still reports is dropped (_on_done, _finish)
        self.pending.pop(jid, None)
        await self._db(self.store.delete_job, jid)
        if jid not in self.active:     # a running worker's directory goes when the worker is done
            await asyncio.to_thread(shutil.rmtree, self.jobs_dir / jid, True)
            self.deleted.discard(jid)
        return True

    async def changes(self, jid: str, timeout: float) -> bool:
        """Wait until the active job changes; False on timeout or when it is not active."""
        a = self.active.get(jid)
        if a is None:
            return False
        ev = a.changed
        try:
            await asyncio.wait_for(ev.wait(), timeout)
            return True
        except asyncio.TimeoutError:
            return False

    def live(self, jid: str) -> Active | None:
        a = self.active.get(jid)
        return a if a is not None and a.status in ("queued", "running") else None

    async def result(self, jid: str):
        return await asyncio.to_thread(self.store.get_result, jid)

    # ------------------------------------------------------------------------- internals
    async def _db(self, fn, *args, _retry: bool = True, **kw):
        """One store call, tried again after short pauses when the database fails (DB_RETRIES; not
        with _retry=False: a submit answers 503 at once, a lost progress write does not matter)."""
        async with self._db_lock:  # FIFO: record updates land in the order they were made
            for pause in (*(DB_RETRIES if _retry else ()), None):
                try:
                    out = await asyncio.to_thread(fn, *args, **kw)
                    self.db_ok = True
                    return out
                except Exception as exc:  # noqa: BLE001
                    if not _db_error(exc) or pause is None:
                        if _db_error(exc):
                            self.db_ok = False
                        raise
                    await asyncio.sleep(pause)

    async def _soft_db(self, fn, *args, **kw) -> bool:
        """A record write that may be lost (progress, "running"): logged, never raised."""
        try:
            await self._db(fn, *args, _retry=False, **kw)
            return True
        except Exception as exc:  # noqa: BLE001
            log.warning("record write %s failed: %s", getattr(fn, "__name__", fn), type(exc).__name__)
            return False

    def _spawn(self, coro) -> None:
        t = asyncio.create_task(coro)
        self._tasks.add(t)
        t.add_done_callback(self._tasks.discard)

    def _notify(self, a: Active) -> None:
        ev, a.changed = a.changed, asyncio.Event()
        ev.set()

    def _flag(self, a: Active, reason: str) -> None:
        try:
            (a.dir / "cancel").write_text(reason)
        except OSError:
            pass
        if a.kill_at is None:
            a.kill_at = time.monotonic() + KILL_GRACE_S
            a.kill_reason = reason

    def _dispatch(self) -> None:
        slots = getattr(self.executor, "max_workers", 1)
        while self.queue and self.n_running < slots and not self.closing:
            jid = self.queue.popleft()
            a = self.active[jid]
            a.status, a.progress, a.message = "running", 0.0, "starting"
            a.started, a.started_mono = utcnow(), time.monotonic()
            a.attempts += 1
            a.kill_at = a.kill_reason = None
            a.killed = False
            for name in ("cancel", "progress.json", "worker.pid"):
                try:
                    (a.dir / name).unlink()
                except OSError:
                    pass
            deadline = time.time() + self.settings.job_timeout_s
            try:
                fut = asyncio.wrap_future(self.executor.submit(worker.run_job, a.kind, a.payload, str(a.dir), deadline))
            except Exception as exc:  # noqa: BLE001
                # the executor's text may name a scheduler address or a path: the log has it
                log.error("job %s: the executor refused it", jid, exc_info=exc)
                self._spawn(self._finish(jid, "failed", problem("executor-error", "Job could not start",
                                                                "the executor refused the job; the server log "
                                                                f"has the details (job {jid})", 503),
                                         "could not start"))
                continue
            fut.add_done_callback(lambda f, jid=jid: self._spawn(self._on_done(jid, f)))
            self._spawn(self._soft_db(self.store.update_job, jid, status="running", started=a.started, progress=0.0,
                                      message="starting", attempts=a.attempts))
            self._notify(a)

    async def _on_done(self, jid: str, fut: asyncio.Future) -> None:
        a = self.active.get(jid)
        if a is None:
            return
        if jid in self.deleted:   # deleted while it ran: drop whatever it produced
            self.active.pop(jid, None)
            a.done.set()
            self._notify(a)
            await asyncio.to_thread(shutil.rmtree, a.dir, True)
            self.deleted.discard(jid)
            self._dispatch()
            return
        exc = fut.exception() if not fut.cancelled() else asyncio.CancelledError()
        if exc is None:
            out = fut.result()
        elif a.killed or a.kill_reason:
            out = {"status": "cancelled", "reason": a.kill_reason or "cancelled"}
        elif isinstance(exc, BrokenProcessPool) and a.attempts < MAX_ATTEMPTS and not self.closing:
            # another job's worker was killed and took the pool down: run this one again
            a.status, a.progress, a.message = "queued", 0.0, "requeued: its worker process was lost"
            self.queue.appendleft(jid)
            await self._soft_db(self.store.update_job, jid, status="queued", progress=0.0, message=a.message)
            self._notify(a)
            self._dispatch()
            return
        else:
            log.error("job %s: its worker failed", jid, exc_info=exc)
            out = {"status": "failed", "problem": problem("worker-lost", "Job failed",
                                                          f"the worker process failed ({type(exc).__name__}); the "
                                                          f"server log has the details (job {jid})", 500)}
        self._mean_s = 0.7 * self._mean_s + 0.3 * (time.monotonic() - a.started_mono)
        status = out["status"]
        if status == "succeeded":
            await self._finish(jid, "succeeded", None, "done", result=(str(a.dir / "result.json"), int(out.get("bytes", 0))))
        elif status == "cancelled":
            reason = out.get("reason") or "cancelled"
            if reason == "timeout":
                await self._finish(jid, "failed", problem("job-timeout", "Job timed out",
                                                          f"the job exceeded its time limit of "
                                                          f"{self.settings.job_timeout_s:g} s", 408), "timed out")
            elif reason in ("server gone", "server shutting down"):
                await self._finish(jid, "failed", problem("server-shutdown", "Job lost", SHUTDOWN_REASON, 503),
                                   SHUTDOWN_REASON)
            else:
                await self._finish(jid, "cancelled", None, reason)
        else:
            p = out.get("problem") or problem("job-failed", "Job failed", "unknown failure", 500)
            await self._finish(jid, "failed", p, p.get("detail", "failed"))
        self._dispatch()

    async def _finish(self, jid: str, status: str, error: dict | None, message: str, *, result=None) -> None:
        """The job's final state: its worker slot is free at once; the record write is retried, and
        when the database stays down it waits in `pending` (and in the job's final.json, for a
        restart) until the monitor gets it through — no job stays "running" without a worker."""
        a = self.active.pop(jid, None)
        if a is not None and a.status == "cancelled":
            status, error, message = "cancelled", None, "cancelled by request"  # already reported to the client
        fields = dict(status=status, error=error, message=message, finished=utcnow())
        if status == "succeeded":
            fields["progress"] = 1.0
        elif a is not None:
            fields["progress"] = a.progress
        self._finishing.add(jid)
        try:
            if not await self._write_final(jid, fields, result):
                self.pending[jid] = (fields, result)
                await asyncio.to_thread(self._save_final_file, jid, fields, result)
                log.warning("job %s: final record (%s) kept until the database answers", jid, status)
        finally:
            self._finishing.discard(jid)
        if a is not None:
            a.status = status
            a.done.set()
            self._notify(a)

    async def _write_final(self, jid: str, fields: dict, result) -> bool:
        if jid in self.deleted:
            return True
        try:
            if result is not None:
                await self._db(self.store.put_result, jid, result[0], result[1])
            await self._db(self.store.update_job, jid, **fields)
            return True
        except Exception as exc:  # noqa: BLE001
            if not _db_error(exc):
                log.exception("job %s: final record write", jid)
            return False

    def _save_final_file(self, jid: str, fields: dict, result) -> None:
        doc = {"fields": {k: (v.isoformat() if hasattr(v, "isoformat") else v) for k, v in fields.items()},
               "result": list(result) if result else None}
        try:
            write_json_atomic(self.jobs_dir / jid / FINAL_FILE, doc)
        except (OSError, ValueError):
            pass

    def _replay_final_files(self) -> int:
        """At start: final records a previous server could not write (database down) are written now."""
        import datetime as dt

        n = 0
        for f in self.jobs_dir.glob(f"*/{FINAL_FILE}"):
            jid = f.parent.name
            try:
                doc = json.loads(f.read_text())
                fields = dict(doc["fields"])
                if fields.get("finished"):
                    fields["finished"] = dt.datetime.fromisoformat(fields["finished"])
                row = self.store.get_job(jid)
                if row is not None and row.status not in FINISHED_STATES:
                    if doc.get("result"):
                        self.store.put_result(jid, doc["result"][0], int(doc["result"][1]))
                    self.store.update_job(jid, **fields)
                    n += 1
                f.unlink()
            except Exception:  # noqa: BLE001 - the stale-job pass below marks it failed instead
                log.exception("job %s: final record could not be replayed", jid)
        return n

    async def _flush_pending(self) -> None:
        for jid, (fields, result) in list(self.pending.items()):
            if await self._write_final(jid, fields, result):
                self.pending.pop(jid, None)
                try:
                    (self.jobs_dir / jid / FINAL_FILE).unlink()
                except OSError:
                    pass
                log.info("job %s: final record written after the database returned", jid)
            else:
                return  # still down: try again at the next round

    async def repair(self) -> list[str]:
        """Records left queued/running with no worker here (a write lost in an outage, a crash between
        two writes) are marked failed; returns their ids."""
        if self.pending:
            await self._flush_pending()
        live = set(self.active) | self._finishing | set(self.pending) | self.deleted
        ids = await self._db(self.store.running_job_ids)
        stale = [j for j in ids if j not in live]
        # a job that became active while the ids were read is left alone
        stale = [j for j in stale if j not in self.active and j not in self._finishing]
        if stale:
            p = problem("worker-lost", "Job lost", "the job's record said it was running, but no worker ran it "
                        "(repaired by the monitor)", 500)
            await self._db(self.store.fail_jobs, stale, p)
            self.repaired += len(stale)
            log.warning("repaired %d stale job record(s): %s", len(stale), ", ".join(stale))
        return stale

    async def cleanup(self, now=None) -> int:
        """Retention: finished jobs (record, result, directory) older than result_retention_days go."""
        import datetime as dt

        days = getattr(self.settings, "result_retention_days", 0) or 0
        if days <= 0:
            return 0
        cutoff = (now or utcnow()) - dt.timedelta(days=days)
        ids = await self._db(self.store.finished_job_ids_before, cutoff)
        for jid in ids:
            if jid in self.active:
                continue
            await self._db(self.store.delete_job, jid)
            await asyncio.to_thread(shutil.rmtree, self.jobs_dir / jid, True)
        if ids:
            log.info("retention: %d job(s) older than %g days deleted", len(ids), days)
        return len(ids)

    async def _monitor_loop(self) -> None:
        while True:
            try:
                await asyncio.sleep(MONITOR_S)
                now = time.monotonic()
                for a in list(self.active.values()):
                    if a.status not in ("running", "cancelled"):
                        continue
                    self._read_progress(a, now)
                    if now - a.started_mono > self.settings.job_timeout_s and a.kill_reason is None:
                        self._flag(a, "timeout")
                    if a.kill_at is not None and now > a.kill_at and not a.killed:
                        self._kill(a)
                # in tasks of their own: a database that hangs must not stall progress, timeouts and kills
                if now >= self._next_repair and (self._repair_task is None or self._repair_task.done()):
                    self._next_repair = now + REPAIR_S
                    self._repair_task = asyncio.create_task(self._guarded(self.repair))
                if now >= self._next_cleanup and (self._cleanup_task is None or self._cleanup_task.done()):
                    self._next_cleanup = now + CLEANUP_S
                    self._cleanup_task = asyncio.create_task(self._guarded(self.cleanup))
            except asyncio.CancelledError:
                raise
            except Exception:  # noqa: BLE001 - the monitor must survive anything
                log.exception("job monitor")

    async def _progress_write(self, a: Active) -> None:
        try:
            await self._soft_db(self.store.update_job, a.id, progress=a.progress, message=a.message)
        finally:
            a.progress_writing = False

    async def _guarded(self, fn) -> None:
        try:
            await fn()
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # noqa: BLE001 - the database is down: the next round tries again
            if not _db_error(exc):
                log.exception("job monitor: %s", getattr(fn, "__name__", fn))

    def _read_progress(self, a: Active, now: float) -> None:
        p = a.dir / "progress.json"
        try:
            mtime = p.stat().st_mtime
            if mtime == a.progress_mtime:
                return
            data = json.loads(p.read_text())
        except (OSError, ValueError):
            return
        a.progress_mtime = mtime
        a.progress = min(1.0, max(0.0, float(data.get("progress", 0.0))))
        a.message = str(data.get("message", ""))
        self._notify(a)
        # one progress write per job in flight: in an outage a write per second would pile up behind the lock
        if now - a.db_progress_at > DB_PROGRESS_S and a.status == "running" and not a.progress_writing:
            a.db_progress_at = now
            a.progress_writing = True
            self._spawn(self._progress_write(a))

    def _kill(self, a: Active) -> None:
        a.killed = True
        try:
            pid = int((a.dir / "worker.pid").read_text())
        except (OSError, ValueError):
            return
        if self.executor.kill(pid):
            log.warning("job %s: worker %d killed (%s)", a.id, pid, a.kill_reason)
