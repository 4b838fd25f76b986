"""Calibration: objective functions (003 eqs 1–8, 002 eq 27, weighted least squares), identification
with uncertainty (global search + least squares), calibration/validation split, and parameter
studies (fractional factorial designs with main effects, one-at-a-time, grids).

    from dmflab.calibration import identify, TrackObjective, fractional_factorial
"""

from .design import Design, fractional_factorial, grid, main_effects, one_at_a_time
from .identification import Identification, identify
from .objectives import (
    Track,
    TrackObjective,
    loop_residuals,
    model_error_002,
    objective_002,
    relative_residuals_002,
    weighted_residuals,
)

__all__ = [
    "identify",
    "Identification",
    "Track",
    "TrackObjective",
    "objective_002",
    "relative_residuals_002",
    "model_error_002",
    "weighted_residuals",
    "loop_residuals",
    "Design",
    "fractional_factorial",
    "one_at_a_time",
    "grid",
    "main_effects",
]
