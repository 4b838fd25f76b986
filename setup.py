"""Build step of the wheel: the dashboard (frontend/) ships inside it as dmflab_api/frontend/.

Everything else is declared in pyproject.toml. The repository keeps frontend/ at the top level (the
dashboard is edited and tested there); the build copies it into the package so that an installed
wheel serves the real dashboard from package data (dmflab_api/static.py finds either place).
Editable installs skip the copy: they serve ./frontend of the checkout.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
FRONTEND = ROOT / "frontend"
# what the dashboard needs at run time (node's package.json and tests stay out)
SHIPPED = ("index.html", "css", "js", "vendor", "gallery")


class BuildPyWithDashboard(build_py):
    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        if not (FRONTEND / "index.html").is_file():
            raise SystemExit(f"setup.py: {FRONTEND / 'index.html'} is missing: the wheel must ship the dashboard")
        target = Path(self.build_lib) / "dmflab_api" / "frontend"
        if target.exists():
            shutil.rmtree(target)
        target.mkdir(parents=True)
        for name in SHIPPED:
            src = FRONTEND / name
            if src.is_dir():
                shutil.copytree(src, target / name, ignore=shutil.ignore_patterns("*.map", ".*", "__pycache__"))
            elif src.is_file():
                shutil.copy2(src, target / name)


setup(cmdclass={"build_py": BuildPyWithDashboard})
