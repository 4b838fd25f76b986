"""Unit conversions used at the edges (CLI, API, UI). The core works in SI throughout:
angles [rad], angular speeds [rad/s], torques [N·m], inertias [kg·m²], stiffness [N·m/rad]."""

from __future__ import annotations

import math
from typing import Any, overload

import numpy as np
import numpy.typing as npt

RPM = 2.0 * math.pi / 60.0  # 1 rpm in rad/s
DEG = math.pi / 180.0  # 1 degree in rad
NM_PER_DEG = 180.0 / math.pi  # 1 N·m/° in N·m/rad


def _scalar(x: Any) -> bool:
    """np.isscalar without its type narrowing (the conversions keep a scalar's own type)."""
    return bool(np.isscalar(x))


@overload
def rpm_to_rad_s(speed_rpm: float) -> float: ...
@overload
def rpm_to_rad_s(speed_rpm: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
def rpm_to_rad_s(speed_rpm: Any) -> Any:
    """[rpm] -> [rad/s]"""
    return np.asarray(speed_rpm, dtype=float) * RPM if not _scalar(speed_rpm) else speed_rpm * RPM


@overload
def rad_s_to_rpm(speed: float) -> float: ...
@overload
def rad_s_to_rpm(speed: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
def rad_s_to_rpm(speed: Any) -> Any:
    """[rad/s] -> [rpm]"""
    return np.asarray(speed, dtype=float) / RPM if not _scalar(speed) else speed / RPM


@overload
def deg_to_rad(angle_deg: float) -> float: ...
@overload
def deg_to_rad(angle_deg: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
def deg_to_rad(angle_deg: Any) -> Any:
    """[°] -> [rad]"""
    return np.asarray(angle_deg, dtype=float) * DEG if not _scalar(angle_deg) else angle_deg * DEG


@overload
def rad_to_deg(angle: float) -> float: ...
@overload
def rad_to_deg(angle: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
def rad_to_deg(angle: Any) -> Any:
    """[rad] -> [°]"""
    return np.asarray(angle, dtype=float) / DEG if not _scalar(angle) else angle / DEG


def nm_per_deg_to_nm_per_rad(k_nm_per_deg: Any) -> Any:
    """[N·m/°] -> [N·m/rad]"""
    return k_nm_per_deg * NM_PER_DEG


def nm_per_rad_to_nm_per_deg(k: Any) -> Any:
    """[N·m/rad] -> [N·m/°]"""
    return k / NM_PER_DEG
