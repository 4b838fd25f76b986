"""Jobs: the kinds registry, the worker-side runner (progress and cancel through the job's
directory), executors (process pool or Dask) and the asyncio manager that owns the queue."""
