"""Executors behind one interface: `submit(fn, *args) -> concurrent.futures.Future`.

IsolatedPool — the default for jobs and synchronous analyses: worker processes forked from a fork
server that loaded the kernels once; each worker is killed and replaced alone (by pid), so a hard
stop fails only the computation it was running.
DaskPool — a dask.distributed Client's executor (DMFLAB_DASK_SCHEDULER); cooperative cancel only.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import signal
import threading
from concurrent.futures.process import BrokenProcessPool

from . import worker


def _isolated_worker(conn, initializer, server_pid=None) -> None:
    """Loop of an IsolatedPool process: (fn, args, kwargs) in, ("ok", result) | ("error", exc) out.
    `server_pid`: the process that owns the pool — the fork server is this process's parent."""
    worker.SERVER_PID = server_pid
    if initializer is not None:
        initializer()
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        fn, args, kwargs = task
        try:
            out = ("ok", fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - the caller's future gets it
            out = ("error", exc)
        try:
            conn.send(out)
        except Exception as exc:  # noqa: BLE001 - an unpicklable result
            conn.send(("error", RuntimeError(f"result could not be sent: {type(exc).__name__}: {exc}")))


_FORKSERVER = None


def _forkserver():
    """The multiprocessing context of the analysis workers: forked by a single-threaded fork server
    that has imported dmflab and loaded its kernels once (jobs/preload.py), so a worker starts in
    milliseconds instead of seconds — what makes replacing a killed worker cheap. Spawn where fork
    servers are not available."""
    global _FORKSERVER
    if _FORKSERVER is None:
        try:
            ctx = mp.get_context("forkserver")
            ctx.set_forkserver_preload(["dmflab_api.jobs.preload"])
        except ValueError:
            ctx = mp.get_context("spawn")
        _FORKSERVER = ctx
    return _FORKSERVER


class _Slot:
    """One worker process and the thread that feeds it; a dead process is replaced, alone."""

    def __init__(self, pool: "IsolatedPool", index: int):
        self.pool = pool
        self.proc = None
        self.conn = None
        self.thread = threading.Thread(target=self._run, name=f"dmflab-analysis-{index}", daemon=True)

    def _spawn(self) -> None:
        ctx = _forkserver()
        parent, child = ctx.Pipe()
        proc = ctx.Process(target=_isolated_worker, args=(child, self.pool._initializer, os.getpid()), daemon=True)
        proc.start()
        child.close()
        self.proc, self.conn = proc, parent

    def _run(self) -> None:
        while True:
            item = self.pool._tasks.get()
            if item is None:
                return
            fut, fn, args, kwargs = item
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                if self.proc is None or not self.proc.is_alive():
                    self._spawn()
                self.conn.send((fn, args, kwargs))
                while not self.conn.poll(0.05):
                    if not self.proc.is_alive():
                        raise EOFError
                kind, value = self.conn.recv()
            except (EOFError, OSError, BrokenPipeError):
                self._reap()
                fut.set_exception(BrokenProcessPool("the analysis worker running this task died"))
                continue
            except Exception as exc:  # noqa: BLE001 - e.g. arguments that cannot be pickled
                fut.set_exception(exc)
                continue
            if kind == "ok":
                fut.set_result(value)
            else:
                fut.set_exception(value)

    def _reap(self) -> None:
        proc, self.proc = self.proc, None
        if proc is not None:
            proc.join(timeout=5)
        if self.conn is not None:
            self.conn.close()
            self.conn = None


class IsolatedPool:
    """Process pool for the synchronous analyses whose workers die alone: killing the worker of an
    overdue computation (routes/common.run_sync) fails only that computation, and only its process
    is replaced — concurrent.futures' pool would break and restart every worker, and a stream of
    overdue requests would keep the whole pool restarting."""

    kind = "process"

    def __init__(self, max_workers: int, *, initializer=worker.init_worker):
        import queue

        self.max_workers = max_workers
        self._initializer = initializer
        self._tasks: "queue.SimpleQueue" = queue.SimpleQueue()
        self._closed = False
        self._slots = [_Slot(self, i) for i in range(max_workers)]
        for sl in self._slots:
            sl.thread.start()

    def submit(self, fn, *args, **kwargs) -> cf.Future:
        if self._closed:
            raise RuntimeError("executor shut down")
        fut: cf.Future = cf.Future()
        self._tasks.put((fut, fn, args, kwargs))
        return fut

    def pids(self) -> set[int]:
        return {sl.proc.pid for sl in self._slots if sl.proc is not None and sl.proc.pid is not None}

    def kill(self, pid: int) -> bool:
        """SIGKILL one of this pool's workers (never any other process)."""
        if pid not in self.pids():
            return False
        try:
            os.kill(pid, signal.SIGKILL)
            return True
        except ProcessLookupError:
            return False

    def kill_all(self) -> None:
        for pid in self.pids():
            self.kill(pid)

    def warm(self) -> list[cf.Future]:
        return [self.submit(worker.ping) for _ in range(self.max_workers)]

    def shutdown(self) -> None:
        self._closed = True
        for _ in self._slots:
            self._tasks.put(None)
        for sl in self._slots:
            proc = sl.proc
            if proc is not None and proc.is_alive():
                try:
                    os.kill(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass


class DaskPool:
    kind = "dask"

    def __init__(self, address: str, *, client=None):
        from distributed import Client

        self.client = client if client is not None else Client(address, set_as_default=False, timeout=10)
        self._own_client = client is None
        # pure=False: every job runs, even when its arguments equal an earlier one's
        self._executor = self.client.get_executor(pure=False)
        try:
            self.max_workers = max(1, sum(w.get("nthreads", 1) for w in self.client.scheduler_info()["workers"].values()))
        except Exception:  # noqa: BLE001 - the count is only reported by /api/health
            self.max_workers = 1

    def submit(self, fn, *args, **kwargs) -> cf.Future:
        return self._executor.submit(fn, *args, **kwargs)

    def pids(self) -> set[int]:
        return set()

    def kill(self, pid: int) -> bool:
        return False

    def kill_all(self) -> None:
        pass

    def warm(self) -> list[cf.Future]:
        return []

    def shutdown(self) -> None:
        try:
            self._executor.shutdown(wait=False)
        finally:
            if self._own_client:
                self.client.close()


def make_job_executor(settings):
    """Dask when a scheduler is configured; else local workers that die alone, so that the hard
    kill of a job that ignores its cancel flag does not take the other running jobs down with it
    (with concurrent.futures' pool they were requeued and started over)."""
    if settings.dask_scheduler:
        return DaskPool(settings.dask_scheduler)
    return IsolatedPool(settings.workers)


__all__ = ["IsolatedPool", "DaskPool", "make_job_executor", "BrokenProcessPool"]
