"""DMF Lab HTTP layer: the FastAPI app, its schemas, the one mapping layer to the core, jobs and storage.

The physics lives in `dmflab`; nothing here computes physics. `create_app()` builds the app;
`dmflab serve` runs it (see docs/api.md for the contract).
"""

__all__ = ["create_app"]


def __getattr__(name):  # lazy so `import dmflab_api.jobs.worker` in a worker does not pull in FastAPI
    if name == "create_app":
        from .app import create_app
        return create_app
    raise AttributeError(name)
