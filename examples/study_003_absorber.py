"""003 re-examined with the nonlinear centrifugal pendulum absorber.

2nd-order tracks of `driveline-4cyl` at 20 % and 40 % throttle for the stiff-stage scale factors
1, 1.5, 2, 2.5 and 3.4, with the preset's nonlinear absorber (absorber = 2) and with its pendulums
locked to the secondary (absorber = 0), at the three pickups of 003 Table 1, plus the pendulum's
2nd-order swing. Cold steady states as calibration.driveline.driveline_tracks; resonance test as
resonance_near (largest interior peak of the regular points, ≥ 2× the median; irregular and period-2
points flagged and left out) in 1000–1500 rpm.

    .venv/bin/python examples/study_003_absorber.py [--fast] [--workers 2] [--out artifacts/gallery/003_absorber_study.json]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from dmflab.analyses.order_tracking import order_track
from dmflab.calibration.driveline import LOADS, PICKUPS, resonance_near
from dmflab.calibration.objectives import Track
from dmflab.models import get_preset

RPM = math.pi / 30
SCALES = (1.0, 1.5, 2.0, 2.5, 3.4)
ABSORBER = {"nonlinear": 2, "locked": 0}
WINDOW = (1000.0, 1500.0)


def run(speeds_rpm, executor, scales=SCALES, loads=LOADS, absorbers=ABSORBER):
    preset = get_preset("driveline-4cyl")
    rows = []
    for ab_name, ab in absorbers.items():
        for sc in scales:
            for load, throttle in loads.items():
                t0 = time.time()
                model = preset.build({"stiff_scale": sc, "absorber": ab, "throttle": throttle})
                sig = [PICKUPS[p] for p in PICKUPS] + (["cpva.twist"] if ab == 2 else [])
                tr = order_track(
                    model,
                    speeds=np.asarray(speeds_rpm) * RPM,
                    orders=(2.0,),
                    signals=sig,
                    tol=1e-4,
                    warm_start=False,
                    executor=executor,
                    max_periods=200,
                )
                kinds = [str(k) for k in tr.kinds]
                row = dict(
                    absorber=ab_name,
                    stiff_scale=sc,
                    load=load,
                    throttle=throttle,
                    kinds=kinds,
                    speeds_rpm=list(map(float, speeds_rpm)),
                    seconds=round(time.time() - t0, 1),
                    pickups={},
                )
                for p, name in PICKUPS.items():
                    a = tr.amplitude(name, 2.0) / RPM
                    res = resonance_near(Track.of(speeds_rpm, a / np.nanmax(a), kinds), window=WINDOW)
                    k = int(np.nanargmax(a))
                    row["pickups"][p] = dict(
                        amplitude_rpm=[float(x) for x in a],
                        max_rpm=float(speeds_rpm[k]),
                        max_amplitude_rpm=float(a[k]),
                        **res,
                    )
                if ab == 2:
                    row["swing_deg"] = [float(x) for x in np.degrees(tr.amplitude("cpva.twist", 2.0))]
                rows.append(row)
                print(
                    f"{ab_name:9s} scale {sc:3.1f} {load:4s}: "
                    + "  ".join(
                        f"{p} {'RES @ %4.0f' % row['pickups'][p]['peak_speed_rpm'] if row['pickups'][p]['resonance'] else 'none      '}"
                        for p in PICKUPS
                    )
                    + f"  irregular {sum(k != 'periodic' for k in kinds)}/{len(kinds)}"
                    + (f"  swing max {max(row['swing_deg']):.1f}°" if ab == 2 else "")
                    + f"  [{row['seconds']} s]",
                    flush=True,
                )
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="artifacts/gallery/003_absorber_study.json")
    a = ap.parse_args()
    speeds = np.arange(800.0, 1601.0, 100.0) if a.fast else np.arange(800.0, 2001.0, 50.0)
    with ProcessPoolExecutor(a.workers) as pool:
        rows = run(speeds, pool)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(dict(window_rpm=list(WINDOW), rows=rows), indent=1))
    print("wrote", out)


if __name__ == "__main__":
    main()
