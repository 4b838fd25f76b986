"""The core library never depends on the web service above it (docs/architecture.md, layers).

The CLI's `serve` and `token` commands reach it through the `dmflab.cli` entry-point group only.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

CORE = Path(__file__).resolve().parents[1] / "backend" / "dmflab"


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value.startswith("dmflab_api"):
            # importlib.import_module("dmflab_api....") is an import by name too
            names.add(node.value)
    return names


def test_no_core_module_imports_the_web_service():
    offenders = {
        str(path.relative_to(CORE)): sorted(m for m in _imported_modules(path) if m.split(".")[0] == "dmflab_api")
        for path in sorted(CORE.rglob("*.py"))
    }
    offenders = {k: v for k, v in offenders.items() if v}
    assert offenders == {}, f"core modules naming dmflab_api: {offenders}"


def test_the_service_commands_come_through_the_entry_point_group():
    group = {ep.name: ep.value for ep in entry_points(group="dmflab.cli")}
    assert group.get("serve") == "dmflab_api.cli_commands"
    out = subprocess.run(
        [sys.executable, "-m", "dmflab", "--help"], capture_output=True, text=True, check=True, timeout=120
    ).stdout
    for command in ("serve", "token", "hysteresis", "diagnose", "frequency-response"):
        assert command in out, f"`dmflab {command}` missing from the CLI"


def test_one_cancel_check_accepts_every_token_kind():
    import threading

    import pytest

    from dmflab.errors import Cancelled, check_cancel, is_cancelled

    event = threading.Event()
    assert not is_cancelled(None) and not is_cancelled(lambda: False) and not is_cancelled(event)
    check_cancel(event, "sweep")  # not set: no error
    event.set()
    assert is_cancelled(event) and is_cancelled(lambda: True)
    with pytest.raises(Cancelled, match="^sweep cancelled$"):
        check_cancel(event, "sweep")


def test_every_sampled_result_reads_signals_the_same_way():
    """A steady state and a simulation of one model answer `signal(name)` alike, and an unknown name is
    refused naming the signals that exist."""
    import math

    import numpy as np
    import pytest

    from dmflab.analyses.steady_state import periodic_steady_state
    from dmflab.errors import ParameterError
    from dmflab.models import Harmonic, Inertia, Model, PrescribedMotion, Spring, ViscousDamper
    from dmflab.signals import SignalTable
    from dmflab.solvers.assembly import assemble
    from dmflab.solvers.simulate import simulate

    model = Model(
        name="sdof",
        inertias=(Inertia(name="base", inertia=1.0), Inertia(name="m", inertia=0.01)),
        elements=(
            Spring(name="k", a="base", b="m", stiffness=4.0 * math.pi**2 * 0.01 * 25.0),
            ViscousDamper(name="c", a="base", b="m", damping=0.05),
        ),
        motions=(PrescribedMotion(node="base", components=(Harmonic(amplitude=0.01, frequency=2.0),)),),
    )
    asm = assemble(model)
    ss = periodic_steady_state(asm, 0.5, tol=1e-6, samples=64)
    run = simulate(asm, duration=0.5, output_step=0.5 / 64)
    for result in (ss, run):
        assert isinstance(result, SignalTable)
        assert np.array_equal(result.signal("m.angle"), result.signals[:, result.signal_names.index("m.angle")])
        with pytest.raises(ParameterError, match=r"unknown signal 'm\.angel'; available: .*m\.angle"):
            result.signal("m.angel")
