"""One way to read a named signal out of any sampled result.

Simulations, periodic steady states, harmonic-balance and shooting solutions all carry a sample
matrix `signals` [n_samples, n_signals] and the column names `signal_names` ("<node>.angle",
"<element>.torque", ... in SI units; docs/architecture.md lists the naming). `SignalTable` is the
protocol the analyses rely on; `SignalColumns` is the shared implementation of `signal(name)`, whose
error for an unknown name lists what is there.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .errors import ParameterError


@runtime_checkable
class SignalTable(Protocol):
    """A sampled result: `signals[:, i]` is the signal called `signal_names[i]`."""

    signals: np.ndarray
    signal_names: tuple[str, ...]

    def signal(self, name: str) -> np.ndarray: ...


def signal_column(signals: np.ndarray, signal_names: tuple[str, ...], name: str) -> np.ndarray:
    """Column `name` of `signals`; ParameterError("signal") naming the available signals otherwise."""
    try:
        index = signal_names.index(name)
    except ValueError:
        shown = ", ".join(signal_names[:8])
        more = f", … ({len(signal_names)} in all)" if len(signal_names) > 8 else ""
        raise ParameterError("signal", f"unknown signal {name!r}; available: {shown}{more}", name) from None
    return np.asarray(signals)[:, index]


class SignalColumns:
    """Mixin giving a result with `signals` and `signal_names` its `signal(name)` (see `SignalTable`)."""

    signals: np.ndarray
    signal_names: tuple[str, ...]

    def signal(self, name: str) -> np.ndarray:
        return signal_column(self.signals, tuple(self.signal_names), name)
