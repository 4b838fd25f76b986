"""Unit conversions used at the edges (CLI, API, UI). The core works in SI throughout:
angles [rad], angular speeds [rad/s], torques [N·m], inertias [kg·m²], stiffness [N·m/rad]."""

from __future__ import annotations

import math

import numpy as np

RPM = 2.0 * math.pi / 60.0  # 1 rpm in rad/s
DEG = math.pi / 180.0  # 1 degree in rad
NM_PER_DEG = 180.0 / math.pi  # 1 N·m/° in N·m/rad


def rpm_to_rad_s(speed_rpm):
    """[rpm] -> [rad/s]"""
    return np.asarray(speed_rpm, dtype=float) * RPM if not np.isscalar(speed_rpm) else speed_rpm * RPM


def rad_s_to_rpm(speed):
    """[rad/s] -> [rpm]"""
    return np.asarray(speed, dtype=float) / RPM if not np.isscalar(speed) else speed / RPM


def deg_to_rad(angle_deg):
    """[°] -> [rad]"""
    return np.asarray(angle_deg, dtype=float) * DEG if not np.isscalar(angle_deg) else angle_deg * DEG


def rad_to_deg(angle):
    """[rad] -> [°]"""
    return np.asarray(angle, dtype=float) / DEG if not np.isscalar(angle) else angle / DEG


def nm_per_deg_to_nm_per_rad(k_nm_per_deg):
    """[N·m/°] -> [N·m/rad]"""
    return k_nm_per_deg * NM_PER_DEG


def nm_per_rad_to_nm_per_deg(k):
    """[N·m/rad] -> [N·m/°]"""
    return k / NM_PER_DEG
