"""Where a dashboard Hysteresis move spends its time: the default two rig loops of arc-spring-5-mass
(±40°, 0.5 Hz, 0 and 2000 rpm) with and without the energy balance (analyses/energy.py integrates one
more period at rtol <= 1e-6 and samples it densely). Medians of 5 after one warm-up call.

    .venv/bin/python benchmarks/bench_loop_energy_share.py
"""

import statistics
import time

from dmflab.analyses.hysteresis import hysteresis_loop
from dmflab.models.presets import build_preset
from dmflab.units import DEG, RPM


def main() -> None:
    model = build_preset("arc-spring-5-mass")
    for energy in (True, False):

        def two(energy=energy):
            return [hysteresis_loop(model, amplitude=40 * DEG, frequency=0.5, speed=s * RPM, energy=energy)
                    for s in (0.0, 2000.0)]

        two()
        times = []
        for _ in range(5):
            t = time.perf_counter()
            two()
            times.append(time.perf_counter() - t)
        print(f"energy balance {'on ' if energy else 'off'}: two loops, median {statistics.median(times):.3f} s")


if __name__ == "__main__":
    main()
