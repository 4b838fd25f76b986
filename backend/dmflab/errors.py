"""Errors raised by the DMF Lab core.

Every error a user can cause names the offending parameter (or row/column) and the rule it broke,
so the CLI, the API and the dashboard can show it next to the input that caused it.
"""

from __future__ import annotations

from typing import Any


class DMFLabError(Exception):
    """Base class of all DMF Lab errors."""


class ParameterError(DMFLabError, ValueError):
    """A parameter value breaks a rule (non-positive inertia, NaN, unknown name, ...).

    `parameter` is the dotted name of the offending input (``"inertia.primary.J"``,
    ``"k2a"``), `rule` a short human sentence of what is required.
    """

    def __init__(self, parameter: str, rule: str, value: object = None):
        self.parameter = parameter
        self.rule = rule
        self.value = value
        shown = "" if value is None else f" (got {value!r})"
        super().__init__(f"{parameter}: {rule}{shown}")

    def __reduce__(self) -> tuple[Any, ...]:  # errors cross process boundaries (executors): rebuild from the fields
        return (type(self), (self.parameter, self.rule, self.value))


class ModelError(DMFLabError, ValueError):
    """The model as a whole is inconsistent (unknown node, duplicate names, gear loop, ...)."""


class SimulationError(DMFLabError, RuntimeError):
    """A simulation could not be completed."""


class SimulationDiverged(SimulationError):
    """The state left the finite/physical range: the result is not returned as numbers.

    `time` is the simulated time [s] at which it happened and `detail` names the state.
    """

    def __init__(self, time: float, detail: str):
        self.time = time
        self.detail = detail
        super().__init__(f"simulation diverged at t = {time:.6g} s: {detail}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.time, self.detail))


class StepSizeTooSmall(SimulationError):
    """The adaptive integrator could not meet the tolerance with a usable step."""


class Cancelled(DMFLabError):
    """The computation was cancelled by its caller (progress callback or cancel token)."""


def is_cancelled(cancel: Any) -> bool:
    """True when `cancel` asks to stop: None (never), a callable returning truthy, or an object with
    `is_set()` (threading.Event, multiprocessing.Event)."""
    if cancel is None:
        return False
    if callable(cancel):
        return bool(cancel())
    is_set = getattr(cancel, "is_set", None)
    return bool(is_set()) if callable(is_set) else False


def check_cancel(cancel: Any, what: str) -> None:
    """Raise `Cancelled("<what> cancelled")` when `cancel` asks to stop (see `is_cancelled`).

    Long loops poll this once per unit of work (a sweep point, a period, an evaluation) so a cancelled
    job stops within one unit.
    """
    if is_cancelled(cancel):
        raise Cancelled(f"{what} cancelled")


class MeasurementError(DMFLabError, ValueError):
    """A measurement file is malformed; names the row and column where possible."""

    def __init__(self, message: str, *, row: int | None = None, column: str | None = None):
        self.row = row
        self.column = column
        where = []
        if row is not None:
            where.append(f"row {row}")
        if column is not None:
            where.append(f"column {column!r}")
        prefix = (", ".join(where) + ": ") if where else ""
        self.message = message
        super().__init__(prefix + message)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild_measurement_error, (self.message, self.row, self.column))


def _rebuild_measurement_error(message: str, row: int | None, column: str | None) -> MeasurementError:
    return MeasurementError(message, row=row, column=column)
