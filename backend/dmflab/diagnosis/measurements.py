"""Measurements the discrepancy workflow accepts, reduced for the fits (docs/diagnosis.md, "Measurements").

(i)   torsion-rig tests, one long CSV, one row per sample:
          test_id,speed_rpm,pretwist_deg,amplitude_deg,frequency_Hz,time_s,angle_deg,torque_Nm
      Each test is reduced to its phase-averaged loop: the measured angle is fitted with
      Θ + A·sin(2π·f·t + p) (least squares at the test's frequency), every sample gets the cycle phase
      φ = frac(f·t + p/2π), and the torque is averaged in `bins` phase bins. The sample noise σ of
      torque and angle is estimated from the samples themselves: a Fourier series of the phase (up to
      `noise_harmonics`) is removed and σ = 1.4826·MAD(second differences)/√6 in time order — robust to
      the few samples at the friction jumps, blind to the (smooth) loop itself.
(ii)  dynamic stiffness tables: frequency_Hz,pretwist_deg,amplitude_deg,k_dyn_Nm_per_deg,lag_deg
      (002 eqs 25–26). Rows with the same (frequency, pretwist, amplitude) are replicates: their pooled
      scatter is the noise; without replicates the optional columns k_dyn_std_Nm_per_deg, lag_std_deg
      or the defaults (1 % of k_dyn, 0.5°) are used.
(iii) order tracks: load,signal,order,speed_rpm,amplitude — read and validated here.

Errors name the row (1-based, the header is row 1) and the column (MeasurementError).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MeasurementError
from ..measurements.csv import read_table
from ..measurements.reader import source_text
from .effects import DEG, RPM, RigGrid

RIG_COLUMNS = [
    "test_id",
    "speed_rpm",
    "pretwist_deg",
    "amplitude_deg",
    "frequency_Hz",
    "time_s",
    "angle_deg",
    "torque_Nm",
]
RIG_NUMERIC = RIG_COLUMNS[1:]
DYN_COLUMNS = ["frequency_Hz", "pretwist_deg", "amplitude_deg", "k_dyn_Nm_per_deg", "lag_deg"]
ORDER_COLUMNS = ["load", "signal", "order", "speed_rpm", "amplitude"]


def detect_kind(source, *, delimiter: str = ",") -> str:
    """'torsion_rig', 'dynamic_stiffness' or 'order_tracks' from the header of a CSV."""
    text = _text(source)
    header = {h.strip() for h in text.splitlines()[0].split(delimiter)} if text.strip() else set()
    if {"time_s", "torque_Nm", "test_id"} <= header:
        return "torsion_rig"
    if {"k_dyn_Nm_per_deg", "lag_deg"} <= header:
        return "dynamic_stiffness"
    if {"order", "signal", "amplitude"} <= header:
        return "order_tracks"
    raise MeasurementError(
        "cannot tell the measurement type from the header: expected the columns of torsion-rig "
        f"tests ({','.join(RIG_COLUMNS)}), a dynamic stiffness table ({','.join(DYN_COLUMNS)}) "
        f"or order tracks ({','.join(ORDER_COLUMNS)})",
        row=1,
    )


def _text(source) -> str:
    """The text of a path, text, bytes or file object (the one reader's decoding)."""
    return source_text(source)


def _lsq(A, y):
    """Least squares by the normal equations (well conditioned here: sines and cosines over whole
    cycles); numpy's SVD-based lstsq is ~100× slower for these shapes on a loaded machine."""
    return np.linalg.solve(A.T @ A, A.T @ y)


def robust_noise(y: np.ndarray) -> float:
    """σ of white noise on a smooth signal: 1.4826·MAD(Δ²y)/√6 (Δ² of white noise has variance 6σ²)."""
    d2 = np.diff(y, 2)
    if d2.size < 3:
        return 0.0
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6.0))


#: a sample is a spike when its residual about the fitted periodic part is isolated — further than
#: this many σ (the residual's robust_noise) from the median of its five neighbours in time, and more
#: than twice each adjacent sample's residual: white noise stays within ~7σ of that median in 10^12
#: samples (the median of five scatters by ~0.5σ); a friction jump, and the ringing a Fourier fit
#: leaves at it, span several samples of like size, so they are never taken for spikes
SPIKE_SIGMAS = 8.0
#: ... and further than this fraction of the signal's range: on data with little noise σ is the
#: rounding; a spike below it moves a bin mean by less than the noise of a bin mean at σ ≥ 0.1 %
SPIKE_FLOOR = 0.005


def _median5(y):
    n = y.size
    pad = np.concatenate([y[:1].repeat(2), y, y[-1:].repeat(2)])
    return np.median(np.stack([pad[i : i + n] for i in range(5)]), axis=0)


#: samples on each side that predict a sample in phase order (`phase_spikes`): on the independent
#: generator's noise-free loops (all 32 datasets: every effect, presliding 0.05–0.3°) the best of the
#: three predictions is off by at most 0.66 N·m with 4 (the lines alone with 6: 1.1 N·m), against
#: 8σ = 2 N·m at σ = 0.25 N·m; more neighbours would cut the noise of the lines but curve more
PHASE_NEIGHBOURS = 4


#: phases closer than this [cycles] are one point of the loop: samples of different cycles at the
#: same phase (whole samples per cycle), apart only by the time stamps' rounding
PHASE_SAME = 1e-4


def _one_sided_deviation(y: np.ndarray, x: np.ndarray, w: int) -> np.ndarray:
    """For a periodic sequence y(x), x sorted in [0, 1): y_i minus the straight line fitted to its w
    predecessors, minus the one fitted to its w successors, and minus the cubic through its two
    neighbours on each side (ends wrap); the smallest in size.
    A side whose w samples share one phase (other cycles' samples at one point of the loop) predicts
    their mean at that phase only, and nothing elsewhere; a sample no side predicts deviates by 0."""
    n = y.size
    yp = np.concatenate([y[-w:], y, y[:w]])
    xp = np.concatenate([x[-w:] - 1.0, x, x[:w] + 1.0])
    best = np.full(n, np.inf)
    for side in (-1, 1):
        X = np.stack([xp[w + side * k : w + side * k + n] for k in range(1, w + 1)])
        Y = np.stack([yp[w + side * k : w + side * k + n] for k in range(1, w + 1)])
        xm, ym = X.mean(axis=0), Y.mean(axis=0)
        one = np.ptp(X, axis=0) < PHASE_SAME
        sxx = np.sum((X - xm) ** 2, axis=0)
        slope = np.where(one, 0.0, np.sum((X - xm) * (Y - ym), axis=0) / np.where(one, 1.0, sxx))
        d = y - (ym + slope * (x - xm))
        d = np.where(one & (np.abs(x - xm) >= PHASE_SAME), np.inf, d)
        best = np.where(np.abs(d) < np.abs(best), d, best)
    # and the cubic through the two samples on each side (exact for a cubic; noise weights
    # (−1, 4, 4, −1)/6): a steep smooth stretch — a stiff presliding transition sampled by a few
    # phases — curves too much for either side's line; steps and kinks are left to the lines
    x2 = np.concatenate([x[-2:] - 1.0, x, x[:2] + 1.0])
    y2 = np.concatenate([y[-2:], y, y[:2]])
    xs = [x2[k : k + n] for k in (0, 1, 3, 4)]
    ys = [y2[k : k + n] for k in (0, 1, 3, 4)]
    distinct = np.min(np.diff(np.stack(xs[:2] + [x] + xs[2:]), axis=0), axis=0) >= PHASE_SAME
    pred = np.zeros(n)
    for a in range(4):  # Lagrange interpolation at x through the four neighbours
        L = np.ones(n)
        for b in range(4):
            if b != a:
                L = L * (x - xs[b]) / np.where(distinct, xs[a] - xs[b], 1.0)
        pred = pred + L * ys[a]
    d = np.where(distinct, y - pred, np.inf)
    best = np.where(np.abs(d) < np.abs(best), d, best)
    return np.where(np.isfinite(best), best, 0.0)


def phase_spikes(torque: np.ndarray, phase: np.ndarray, sigma: float, floor: float = 0.0) -> np.ndarray:
    """Mask of single-sample outliers judged against their neighbours in cycle phase.

    The samples of all recorded cycles are sorted by phase φ ∈ [0, 1): a steady loop is then one
    periodic function of φ sampled densely (other cycles fill in between a cycle's own samples). Each
    sample is compared with the straight line through its PHASE_NEIGHBOURS predecessors in phase and
    with the one through its successors, and the smaller deviation counts. A step (a rigid friction
    jump at a reversal) or a kink (the end of presliding, a clearance or a stage) has one side on
    the sample's own smooth piece, so it leaves no deviation; a spike deviates from both sides. A
    sample is a spike when that deviation exceeds max(SPIKE_SIGMAS·σ, floor). The deviation of a
    noise-only sample has σ·√(1 + 1/w + ((w+1)/2)²/Σ(k − (w+1)/2)²) = 1.58σ for w = 4.
    Unlike `spikes` on the residual of a Fourier fit in time order, this judge is not confused next
    to a jump, where the truncated series' ringing makes the neighbours' residuals as large as a spike.

    torque: drift-free torque [N·m]; phase: cycle phase of each sample [-]; sigma: the torque noise
    [N·m]. Returns the mask in the samples' own (time) order."""
    y = np.asarray(torque, float)
    w = PHASE_NEIGHBOURS
    if y.size < 2 * w + 1:
        return np.zeros(y.size, bool)
    order = np.argsort(np.asarray(phase, float), kind="stable")
    ys, xs = y[order], np.asarray(phase, float)[order]
    lim = max(SPIKE_SIGMAS * float(sigma), floor)
    cand = np.flatnonzero(np.abs(_one_sided_deviation(ys, xs, w)) > lim)
    out = np.zeros(y.size, bool)
    if cand.size == 0 or ys.size - cand.size < 2 * w + 1:
        return out
    # a spike inside a neighbour's window moves that neighbour's line by up to the spike itself (the
    # nearest point's weight in a 4-point extrapolation is 1): each candidate is judged again among
    # the samples that are not candidates, so only the spike stays
    rest = np.ones(ys.size, bool)
    rest[cand] = False
    yr, xr = ys[rest], xs[rest]
    hit = np.zeros(ys.size, bool)
    for c in cand:
        at = int(np.searchsorted(xr, xs[c], side="right"))
        d = _one_sided_deviation(np.insert(yr, at, ys[c]), np.insert(xr, at, xs[c]), w)[at]
        hit[c] = abs(d) > lim
    out[order] = hit
    return out


def spikes(residual: np.ndarray, floor: float = 0.0) -> np.ndarray:
    """Mask of single-sample outliers in time order, from a signal's residual about its fitted periodic
    part; σ is the residual's robust_noise; deviations under `floor` never count."""
    r = np.asarray(residual, float)
    if r.size < 5:
        return np.zeros(r.size, bool)
    lim = max(SPIKE_SIGMAS * robust_noise(r), floor)
    a = np.abs(r)
    prev = np.concatenate([[0.0], a[:-1]])
    nxt = np.concatenate([a[1:], [0.0]])
    return (np.abs(r - _median5(r)) > lim) & (a > lim) & (prev < 0.5 * a) & (nxt < 0.5 * a)


@dataclass(frozen=True)
class RigTest:
    """One steady torsion-rig test reduced to its phase-averaged loop."""

    test_id: str
    speed_rpm: float
    pretwist_deg: float  # fitted offset Θ of the measured angle
    amplitude_deg: float  # fitted amplitude A
    frequency_Hz: float
    nominal: dict  # the test's own columns (pretwist_deg, amplitude_deg)
    phase_shift: float  # p [rad]: angle = Θ + A·sin(2πft + p)
    cycles: float
    n_samples: int
    first_row: int
    torque_bins: np.ndarray  # (bins,) mean torque per phase bin [N·m]
    angle_bins: np.ndarray  # (bins,) mean measured angle per phase bin [°]
    phase_bins: np.ndarray  # (bins,) mean cycle phase of the samples in each bin [-]
    counts: np.ndarray  # (bins,) samples per bin
    torque_noise: float  # σ of one torque sample [N·m]
    angle_noise: float  # σ of one angle sample [°]
    sample_phases: np.ndarray = None  # cycle phase of every sample in the bin means [-]
    drift: float = 0.0  # linear torque-sensor drift removed before binning [N·m/s]
    outliers: int = 0  # samples left out as spikes (torque or angle)

    @property
    def torque_half_range(self) -> float:
        ok = self.counts > 0
        return 0.5 * float(np.ptp(self.torque_bins[ok]))

    def conditions(self):
        return dict(
            test_id=self.test_id,
            speed_rpm=self.speed_rpm,
            pretwist_deg=self.pretwist_deg,
            amplitude_deg=self.amplitude_deg,
            frequency_Hz=self.frequency_Hz,
            cycles=self.cycles,
            samples=self.n_samples,
            torque_noise_Nm=self.torque_noise,
            angle_noise_deg=self.angle_noise,
        )


@dataclass(frozen=True)
class RigDataset:
    tests: tuple[RigTest, ...]
    bins: int

    def __len__(self):
        return len(self.tests)

    @property
    def n_bins_total(self) -> int:
        return int(sum(int(np.count_nonzero(t.counts)) for t in self.tests))

    def grid(self, oversample: int) -> RigGrid:
        ts = self.tests
        return RigGrid.build(
            pretwist=[t.pretwist_deg * DEG for t in ts],
            amplitude=[t.amplitude_deg * DEG for t in ts],
            frequency=[t.frequency_Hz for t in ts],
            speed=[t.speed_rpm * RPM for t in ts],
            m=self.bins * oversample,
        )

    def arrays(self):
        """(torque bins (n, M), counts (n, M), σ per test (n,), half range per test (n,))."""
        T = np.array([t.torque_bins for t in self.tests])
        c = np.array([t.counts for t in self.tests], dtype=float)
        sig = np.array([t.torque_noise for t in self.tests])
        # a test whose noise estimate is implausibly small would dominate the weighted fit
        floor = 0.2 * float(np.median(sig)) if np.median(sig) > 0 else 0.0
        half = np.array([t.torque_half_range for t in self.tests])
        floor = max(floor, 1e-6 * float(np.max(half)))
        return T, c, np.maximum(sig, floor), half

    def summary(self):
        ts = self.tests
        return dict(
            tests=len(ts),
            bins=self.bins,
            speeds_rpm=sorted({round(t.speed_rpm, 6) for t in ts}),
            frequencies_Hz=sorted({round(t.frequency_Hz, 6) for t in ts}),
            amplitudes_deg=sorted({round(t.amplitude_deg, 2) for t in ts}),
            pretwists_deg=sorted({round(t.pretwist_deg, 2) for t in ts}),
        )


def read_rig_tests(
    source, *, bins: int = 64, noise_harmonics: int = 25, delimiter: str = ",", decimal: str = "."
) -> RigDataset:
    """Read and reduce torsion-rig tests (format (i)); errors name row and column. `bins` is a
    multiple of 4 so that the twist extremes (the friction reversals) fall on bin edges."""
    if bins % 4 or bins < 16:
        from ..errors import ParameterError

        raise ParameterError("bins", "must be a multiple of 4 and at least 16", bins)
    cols, _ = read_table(source, required=RIG_COLUMNS, numeric=RIG_NUMERIC, delimiter=delimiter, decimal=decimal)
    ids = np.asarray(cols["test_id"], dtype=object)
    rows = np.arange(ids.size) + 2  # data rows follow the header (blank lines are not counted)
    for j, tid in enumerate(ids):
        if not str(tid).strip():
            raise MeasurementError("empty test_id", row=int(rows[j]), column="test_id")
    order = {}
    for j, tid in enumerate(ids):
        order.setdefault(tid, []).append(j)
    tests = []
    for tid, idx in order.items():
        idx = np.asarray(idx)
        tests.append(_reduce_test(str(tid), {c: cols[c][idx] for c in RIG_NUMERIC}, rows[idx], bins, noise_harmonics))
    return RigDataset(tests=tuple(tests), bins=bins)


def _reduce_test(tid, c, rows, bins, noise_harmonics) -> RigTest:
    first = int(rows[0])
    for name in ("speed_rpm", "pretwist_deg", "amplitude_deg", "frequency_Hz"):
        v = c[name]
        bad = np.nonzero(np.abs(v - v[0]) > 1e-9 * max(1.0, abs(v[0])))[0]
        if bad.size:
            raise MeasurementError(
                f"test {tid!r} changes {name} from {v[0]:g} to {v[bad[0]]:g}: one test is one steady condition",
                row=int(rows[bad[0]]),
                column=name,
            )
    f = float(c["frequency_Hz"][0])
    if f <= 0:
        raise MeasurementError(f"test {tid!r}: frequency must be > 0", row=first, column="frequency_Hz")
    if c["amplitude_deg"][0] <= 0:
        raise MeasurementError(f"test {tid!r}: amplitude must be > 0", row=first, column="amplitude_deg")
    if c["speed_rpm"][0] < 0:
        raise MeasurementError(f"test {tid!r}: speed must be >= 0", row=first, column="speed_rpm")
    t = c["time_s"]
    dt = np.diff(t)
    bad = np.nonzero(dt <= 0)[0]
    if bad.size:
        raise MeasurementError(
            f"test {tid!r}: time must increase within a test", row=int(rows[bad[0] + 1]), column="time_s"
        )
    # the samples cover their span plus one sampling interval (n samples of a whole cycle)
    cycles = (t[-1] - t[0] + float(np.median(dt))) * f if t.size > 1 else 0.0
    if cycles < 1.0:
        raise MeasurementError(
            f"test {tid!r} covers {cycles:.3g} cycles at {f:g} Hz; at least one cycle is needed",
            row=first,
            column="time_s",
        )
    if t.size < 4 * bins:
        raise MeasurementError(
            f"test {tid!r} has {t.size} samples; at least {4 * bins} are needed for {bins} phase bins",
            row=first,
            column="time_s",
        )
    ang = c["angle_deg"]
    tq = c["torque_Nm"]
    w = 2 * math.pi * f
    A = np.column_stack([np.ones_like(t), np.sin(w * t), np.cos(w * t)])
    off, a_s, a_c = _lsq(A, ang)
    # spikes (a sensor glitch, a dropped bit) would move the fits and the bin means: found on the
    # residuals of the angle's sinusoid and (below) of the torque's periodic part, and left out
    bad = spikes(ang - A @ np.array([off, a_s, a_c]), floor=SPIKE_FLOOR * math.hypot(a_s, a_c))
    if bad.any():
        t, ang, tq, A = t[~bad], ang[~bad], tq[~bad], A[~bad]
        off, a_s, a_c = _lsq(A, ang)
    n_out = int(bad.sum())
    amp = math.hypot(a_s, a_c)
    if not amp > 0.05 * c["amplitude_deg"][0]:
        raise MeasurementError(
            f"test {tid!r}: the angle does not oscillate at {f:g} Hz (fitted amplitude {amp:.3g}° for "
            f"{c['amplitude_deg'][0]:g}° stated)",
            row=first,
            column="angle_deg",
        )
    shift = math.atan2(a_c, a_s)
    phase = np.mod(f * t + shift / (2 * math.pi), 1.0)
    # samples closer to a twist extreme than the phase is known carry a friction torque of unknown
    # sign (it flips there): left out of the bin means. σ_φ of the fitted phase [cycles] from the
    # angle residual: σ_a/(A·√(N/2))/(2π)
    res_a = ang - A @ np.array([off, a_s, a_c])
    sig_phi = float(np.std(res_a)) / (amp * math.sqrt(0.5 * t.size)) / (2 * math.pi)
    guard = max(5.0 * sig_phi, 1e-4)
    keep = np.minimum(np.abs(phase - 0.25), np.abs(phase - 0.75)) > guard
    # torque-sensor drift: a linear trend in time fitted with the loop's periodic part (a Fourier series
    # of the phase, which a trend over whole cycles is nearly orthogonal to) and removed before binning
    H = int(min(noise_harmonics, max(1, t.size // 8)))
    basis = [np.ones_like(phase)]
    for h in range(1, H + 1):
        basis += [np.cos(2 * math.pi * h * phase), np.sin(2 * math.pi * h * phase)]
    tc = t - 0.5 * (t[0] + t[-1])
    B = np.column_stack(basis + [tc])
    coef = _lsq(B, tq)
    res_t = tq - B @ coef
    # a torque spike is judged against the drift-free torque of its neighbours in phase (other cycles
    # at the same point of the loop), not against the Fourier residual in time order: next to a
    # friction jump that residual rings as much as a spike, so a spike beside the jump stayed in and
    # the jump's own sample was taken out instead (`phase_spikes`)
    floor_t = SPIKE_FLOOR * float(np.ptp(tq))
    sig_t = robust_noise(res_t[np.argsort(phase, kind="stable")])
    spike = phase_spikes(tq - coef[-1] * tc, phase, sig_t, floor=floor_t)
    if spike.any():
        n_out += int(spike.sum())
        ok = ~spike
        t, tq, ang, phase, B, tc, res_a = t[ok], tq[ok], ang[ok], phase[ok], B[ok], tc[ok], res_a[ok]
        keep = keep[ok]
        coef = _lsq(B, tq)
        res_t = tq - B @ coef
    drift = float(coef[-1])
    tq = tq - drift * tc
    k = np.minimum((phase * bins).astype(int), bins - 1)
    kk = k[keep]
    counts = np.bincount(kk, minlength=bins)
    if np.count_nonzero(counts) < bins:
        raise MeasurementError(
            f"test {tid!r}: {bins - np.count_nonzero(counts)} of {bins} phase bins have no sample "
            "(too few samples per cycle)",
            row=first,
            column="time_s",
        )
    tb = np.bincount(kk, weights=tq[keep], minlength=bins) / counts
    ab = np.bincount(kk, weights=ang[keep], minlength=bins) / counts
    pb = np.bincount(kk, weights=phase[keep], minlength=bins) / counts
    # noise: the residual of the periodic part and the drift, by robust second differences in phase
    # order — neighbours in phase come from other cycles, so what the 25 harmonics leave of the loop's
    # corners changes between them several times less than between neighbours in time (at 5 Hz the
    # time-order estimate read 0.31–0.35 N·m for σ = 0.25)
    return RigTest(
        test_id=tid,
        speed_rpm=float(c["speed_rpm"][0]),
        pretwist_deg=float(off),
        amplitude_deg=float(amp),
        frequency_Hz=f,
        nominal=dict(pretwist_deg=float(c["pretwist_deg"][0]), amplitude_deg=float(c["amplitude_deg"][0])),
        phase_shift=float(shift),
        cycles=float(cycles),
        n_samples=int(t.size),
        first_row=first,
        torque_bins=tb,
        angle_bins=ab,
        phase_bins=pb,
        counts=counts,
        sample_phases=phase[keep],
        torque_noise=robust_noise(res_t[np.argsort(phase, kind="stable")]),
        angle_noise=robust_noise(res_a),
        drift=drift,
        outliers=n_out,
    )


# --------------------------------------------------------------------------------- (ii) dynamic stiffness
@dataclass(frozen=True)
class DynStiffnessTable:
    frequency_Hz: np.ndarray
    pretwist_deg: np.ndarray
    amplitude_deg: np.ndarray
    k_dyn: np.ndarray  # [N·m/°]
    lag_deg: np.ndarray
    k_std: np.ndarray  # σ of one k_dyn value [N·m/°]
    lag_std: np.ndarray  # σ of one lag value [°]
    groups: np.ndarray  # condition index per row (replicates share one)
    noise_source: str
    rows: np.ndarray

    def __len__(self):
        return int(self.k_dyn.size)


def read_dynamic_stiffness(
    source, *, k_rel_noise: float = 0.01, lag_noise_deg: float = 0.5, delimiter: str = ",", decimal: str = "."
) -> DynStiffnessTable:
    """Read a dynamic stiffness table (format (ii)); errors name row and column."""
    text = _text(source)
    header = [h.strip() for h in text.splitlines()[0].split(delimiter)] if text.strip() else []
    opt = [c for c in ("k_dyn_std_Nm_per_deg", "lag_std_deg") if c in header]
    cols, _ = read_table(text, required=DYN_COLUMNS, numeric=DYN_COLUMNS + opt, delimiter=delimiter, decimal=decimal)
    n = cols["k_dyn_Nm_per_deg"].size
    rows = np.arange(n) + 2
    for name, rule in (("frequency_Hz", "> 0"), ("amplitude_deg", "> 0"), ("k_dyn_Nm_per_deg", "> 0")):
        bad = np.nonzero(cols[name] <= 0)[0]
        if bad.size:
            raise MeasurementError(f"must be {rule}", row=int(rows[bad[0]]), column=name)
    bad = np.nonzero((cols["lag_deg"] < 0) | (cols["lag_deg"] > 90))[0]
    if bad.size:
        raise MeasurementError("the lag angle (002 eq 26) lies in [0, 90]°", row=int(rows[bad[0]]), column="lag_deg")
    keys = list(
        zip(np.round(cols["frequency_Hz"], 9), np.round(cols["pretwist_deg"], 9), np.round(cols["amplitude_deg"], 9))
    )
    uniq = {}
    groups = np.array([uniq.setdefault(k, len(uniq)) for k in keys])
    k, lag = cols["k_dyn_Nm_per_deg"], cols["lag_deg"]
    if "k_dyn_std_Nm_per_deg" in cols and "lag_std_deg" in cols:
        ks, ls, src = cols["k_dyn_std_Nm_per_deg"], cols["lag_std_deg"], "columns k_dyn_std_Nm_per_deg, lag_std_deg"
        for name, arr in (("k_dyn_std_Nm_per_deg", ks), ("lag_std_deg", ls)):
            bad = np.nonzero(arr <= 0)[0]
            if bad.size:
                raise MeasurementError("must be > 0", row=int(rows[bad[0]]), column=name)
    elif len(uniq) < n and n - len(uniq) >= 3:
        # pooled within-condition scatter (relative for k_dyn, absolute for the lag)
        rk, rl, dof = 0.0, 0.0, 0
        for g in range(len(uniq)):
            m = groups == g
            if m.sum() > 1:
                rk += float(np.sum((k[m] / k[m].mean() - 1.0) ** 2))
                rl += float(np.sum((lag[m] - lag[m].mean()) ** 2))
                dof += int(m.sum()) - 1
        ks = np.sqrt(rk / dof) * k
        ls = np.full(n, math.sqrt(rl / dof))
        src = f"replicates ({dof} degrees of freedom)"
    else:
        ks = k_rel_noise * k
        ls = np.full(n, lag_noise_deg)
        src = f"assumed ({k_rel_noise:.0%} of k_dyn, {lag_noise_deg:g}°)"
    ks = np.maximum(ks, 1e-4 * k)
    ls = np.maximum(ls, 1e-3)
    return DynStiffnessTable(
        frequency_Hz=cols["frequency_Hz"],
        pretwist_deg=cols["pretwist_deg"],
        amplitude_deg=cols["amplitude_deg"],
        k_dyn=k,
        lag_deg=lag,
        k_std=ks,
        lag_std=ls,
        groups=groups,
        noise_source=src,
        rows=rows,
    )


# ------------------------------------------------------------------------------------- (iii) order tracks
@dataclass(frozen=True)
class OrderTracks:
    load: np.ndarray
    signal: tuple[str, ...]
    order: np.ndarray
    speed_rpm: np.ndarray
    amplitude: np.ndarray


def read_order_tracks(source, *, delimiter: str = ",", decimal: str = ".") -> OrderTracks:
    """Read order tracks (format (iii)); errors name row and column."""
    num = ["load", "order", "speed_rpm", "amplitude"]
    cols, _ = read_table(source, required=ORDER_COLUMNS, numeric=num, delimiter=delimiter, decimal=decimal)
    rows = np.arange(cols["order"].size) + 2
    for name in ("order", "speed_rpm"):
        bad = np.nonzero(cols[name] <= 0)[0]
        if bad.size:
            raise MeasurementError("must be > 0", row=int(rows[bad[0]]), column=name)
    bad = np.nonzero(cols["amplitude"] < 0)[0]
    if bad.size:
        raise MeasurementError("must be >= 0", row=int(rows[bad[0]]), column="amplitude")
    for j, s in enumerate(cols["signal"]):
        if not s or "." not in s:
            raise MeasurementError(
                f"{s!r} is not a signal name like 'secondary.speed'", row=int(rows[j]), column="signal"
            )
    return OrderTracks(
        load=cols["load"],
        signal=tuple(cols["signal"]),
        order=cols["order"],
        speed_rpm=cols["speed_rpm"],
        amplitude=cols["amplitude"],
    )
