"""Print the requirements of the project (its dependencies and the named extras), one per line.

Used by the Dockerfile to install the dependencies in a layer of their own, before the source is
copied, so that editing the code does not re-download numpy, scipy and numba:

    python requirements_from_pyproject.py pyproject.toml server,dask > requirements.txt
"""

from __future__ import annotations

import sys
import tomllib


def requirements(pyproject: str, extras: str) -> list[str]:
    with open(pyproject, "rb") as f:
        project = tomllib.load(f)["project"]
    reqs = list(project.get("dependencies", []))
    optional = project.get("optional-dependencies", {})
    for extra in filter(None, (e.strip() for e in extras.split(","))):
        if extra not in optional:
            raise SystemExit(f"unknown extra {extra!r}; pyproject.toml defines {sorted(optional)}")
        reqs.extend(optional[extra])
    return reqs


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    print("\n".join(requirements(sys.argv[1], sys.argv[2])))
