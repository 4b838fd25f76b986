"""Solvers: assembly of a model into flat arrays, the compiled kernel and integrators, simulate().

numba's on-disk cache checks only the source file of each compiled function, not the files of the
functions it calls; an edited kernel.py would leave integrators.py's cached machine code stale. We
therefore key the cache directory on a hash of all compiled sources (unless NUMBA_CACHE_DIR is set).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def _configure_numba_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    here = Path(__file__).parent
    h = hashlib.sha256()
    for name in ("layout.py", "kernel.py", "integrators.py"):
        h.update((here / name).read_bytes())
    base = Path(os.environ.get("DMFLAB_CACHE_DIR", Path.home() / ".cache" / "dmflab"))
    target = base / f"numba-{h.hexdigest()[:16]}"
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError:
        return  # read-only home: numba falls back to its default locations
    import numba

    numba.config.CACHE_DIR = str(target)


_configure_numba_cache()
