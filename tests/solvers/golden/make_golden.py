"""Regenerate the kernel's golden outputs (tests/solvers/test_kernel_golden.py).

    python tests/solvers/golden/make_golden.py

Only with a reason (a deliberate change of the physics or the integrators), and review the diff the
test reports before committing the new files: the golden files are the safety net for refactoring
the kernel, a change that moves them is a change of results.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent))

from test_kernel_golden import CASES, run_case  # noqa: E402


def main():
    for name in CASES:
        out = run_case(name)
        np.savez(HERE / f"{name}.npz", **out)
        print(f"{name}: {out['stats'][0]:.0f} steps, {out['stats'][2]:.0f} impacts")


if __name__ == "__main__":
    main()
