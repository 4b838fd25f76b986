"""Calibration against measured targets of a preset: torsion-rig loops and dynamic-stiffness tables
(the residuals behind the API's `calibration` job and `identify`).

A target is a dict:
  kind "loop":              twist_deg, torque_Nm (one measured loop, arrays), frequency [Hz],
                            speed_rpm, weight, name
  kind "dynamic_stiffness": frequency_Hz, amplitude_deg, pretwist_deg, k_dyn_Nm_per_deg, lag_deg
                            (arrays, one row per point), speed_rpm, weight, name
Loop residuals compare the torque of the loading and the unloading branch on a fixed grid of the
measured loop's twist range (`loop_branches`), so they do not depend on where a period starts;
dynamic-stiffness residuals are 002's relative residuals of k_d and ψ (eq 27).
"""

from __future__ import annotations

import math

import numpy as np

from ..analyses.hysteresis import hysteresis_loop

#: where the branches are compared, as fractions of the half range about the centre: clustered
#: towards the reversals (cosine spacing), the ends themselves left out (the reversal is a corner)
LOOP_GRID = np.cos(np.linspace(np.pi * 0.95, np.pi * 0.05, 32))


def loop_branches(twist_deg, torque_Nm, centre: float, amplitude: float) -> np.ndarray:
    """Torque on the loading then the unloading branch at centre + LOOP_GRID·amplitude [°, N·m]
    (nan when a branch has fewer than two samples)."""
    tw, tq = np.asarray(twist_deg, float), np.asarray(torque_Nm, float)
    d = np.gradient(tw)
    out = []
    for sel in (d > 0, d < 0):
        x, y = tw[sel], tq[sel]
        if x.size < 2:
            return np.full(2 * LOOP_GRID.size, np.nan)
        o = np.argsort(x)
        out.append(np.interp(centre + LOOP_GRID * amplitude, x[o], y[o]))
    return np.concatenate(out)


class PresetResiduals:
    """r(values) of every target for `preset` built with `base` and the values being identified (the
    parameters' own units), and each target's simulation (for before/after comparisons)."""

    def __init__(self, preset, base, targets):
        self.preset, self.base, self.targets = preset, base, targets

    def simulate(self, values):
        from ..analyses.dynamic_stiffness import dynamic_stiffness_sweep

        model = self.preset.build({**self.base, **values})
        out = []
        for t in self.targets:
            if t["kind"] == "loop":
                tw = t["twist_deg"]
                amp, centre = (tw.max() - tw.min()) / 2, (tw.max() + tw.min()) / 2
                loop = hysteresis_loop(
                    model,
                    amplitude=math.radians(amp),
                    frequency=t["frequency"],
                    pretwist=math.radians(centre),
                    speed=t["speed_rpm"] * math.pi / 30,
                    samples=256,
                )
                out.append(
                    {
                        "twist_deg": np.degrees(loop.twist),
                        "torque_Nm": np.asarray(loop.torque),
                        "centre": centre,
                        "amplitude": amp,
                    }
                )
            else:
                k = np.full(t["frequency_Hz"].size, np.nan)
                lag = np.full_like(k, np.nan)
                for a, p in sorted({(float(a), float(p)) for a, p in zip(t["amplitude_deg"], t["pretwist_deg"])}):
                    sel = (t["amplitude_deg"] == a) & (t["pretwist_deg"] == p)
                    sw = dynamic_stiffness_sweep(
                        model,
                        frequencies=np.unique(t["frequency_Hz"][sel]),
                        amplitudes=[math.radians(a)],
                        pretwists=[math.radians(p)],
                        speed=t["speed_rpm"] * math.pi / 30,
                        # an objective evaluation: the reverse-path check adds work and no residual
                        path_check=False,
                    )
                    k[sel] = np.interp(
                        t["frequency_Hz"][sel], sw.frequencies, sw.dynamic_stiffness[0, 0] * math.pi / 180
                    )
                    lag[sel] = np.interp(t["frequency_Hz"][sel], sw.frequencies, np.degrees(sw.lag_angle[0, 0]))
                out.append({"k_dyn_Nm_per_deg": k, "lag_deg": lag})
        return out

    def residuals_of(self, sims):
        from .objectives import relative_residuals_002

        parts = []
        for t, s in zip(self.targets, sims):
            if t["kind"] == "loop":
                meas = loop_branches(t["twist_deg"], t["torque_Nm"], s["centre"], s["amplitude"])
                sim = loop_branches(s["twist_deg"], s["torque_Nm"], s["centre"], s["amplitude"])
                r = (sim - meas) / max(float(np.ptp(t["torque_Nm"])), 1e-12)
            else:
                r = relative_residuals_002(t["k_dyn_Nm_per_deg"], t["lag_deg"], s["k_dyn_Nm_per_deg"], s["lag_deg"])
            # a branch the simulation does not reach counts as a full-range miss, not as no error
            parts.append(t["weight"] * np.nan_to_num(r, nan=1.0))
        return np.concatenate(parts)

    def __call__(self, values):
        return self.residuals_of(self.simulate(values))


def comparison(t, before, after) -> dict:
    """Measured, before and after curves of one target."""
    if t["kind"] == "loop":
        curve = lambda tw, tq: {"twist_deg": tw, "torque_Nm": tq}  # noqa: E731
        return {
            "name": t["name"],
            "measured": curve(t["twist_deg"], t["torque_Nm"]),
            "before": curve(before["twist_deg"], before["torque_Nm"]),
            "after": curve(after["twist_deg"], after["torque_Nm"]),
        }
    o = np.argsort(t["frequency_Hz"], kind="stable")
    curve = lambda k: {"frequency_Hz": t["frequency_Hz"][o], "k_dyn_Nm_per_deg": np.asarray(k)[o]}  # noqa: E731
    return {
        "name": t["name"],
        "measured": curve(t["k_dyn_Nm_per_deg"]),
        "before": curve(before["k_dyn_Nm_per_deg"]),
        "after": curve(after["k_dyn_Nm_per_deg"]),
    }
