"""Executors behind one interface: `submit(fn, *args) -> concurrent.futures.Future`.

ProcessPool — a spawn-context ProcessPoolExecutor that is rebuilt when a worker died (a hard kill
breaks the whole pool in concurrent.futures) and whose workers can be killed by pid.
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


class ProcessPool:
    kind = "process"

    def __init__(self, max_workers: int, *, initializer=worker.init_worker):
        self.max_workers = max_workers
        self._initializer = initializer
        self._lock = threading.Lock()
        self._pool: cf.ProcessPoolExecutor | None = None
        self._closed = False

    def _make(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(self.max_workers, mp_context=mp.get_context("spawn"),
                                      initializer=self._initializer)

    def submit(self, fn, *args, **kwargs) -> cf.Future:
        with self._lock:
            if self._closed:
                raise RuntimeError("executor shut down")
            if self._pool is None or getattr(self._pool, "_broken", False):
                if self._pool is not None:
                    self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = self._make()
            try:
                return self._pool.submit(fn, *args, **kwargs)
            except (BrokenProcessPool, ValueError, OSError):
                # a pool whose worker was just killed may not know it is broken yet: spawning a
                # replacement then fails on its closed pipes ("bad value(s) in fds_to_keep")
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = self._make()
                return self._pool.submit(fn, *args, **kwargs)

    def pids(self) -> set[int]:
        pool = self._pool
        procs = getattr(pool, "_processes", None) or {}
        return {int(p) for p in list(procs)}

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
        with self._lock:
            self._closed = True
            pool, self._pool = self._pool, None
        if pool is not None:
            pids = {int(p) for p in list(getattr(pool, "_processes", None) or {})}
            pool.shutdown(wait=False, cancel_futures=True)
            for pid in pids:  # a job that ignores its cancel flag must not outlive the server
                try:
                    os.kill(pid, signal.SIGKILL)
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
    if settings.dask_scheduler:
        return DaskPool(settings.dask_scheduler)
    return ProcessPool(settings.workers)


__all__ = ["ProcessPool", "DaskPool", "make_job_executor", "BrokenProcessPool"]
