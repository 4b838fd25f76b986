"""Order-track diagnosis (issue 5 item 3 (iii)) — the reader is in measurements.read_order_tracks; the
workflow against a preset (e.g. driveline-4cyl) is not there yet: one model evaluation is a periodic
steady state of the driveline per speed and load (~1 s each here), so a cross-validated ranking of
the vocabulary needs a cheaper route (harmonic balance on the linearised driveline, or the candidates'
parameters fitted on a few speeds) before it fits the time budget of a job."""

from __future__ import annotations

from ..errors import ParameterError
from .measurements import read_order_tracks


def diagnose_order_tracks(source, *, baseline=(), model=None, progress=None, cancel=None):
    tracks = source if hasattr(source, "order") and hasattr(source, "signal") else read_order_tracks(source)
    if not model:
        raise ParameterError("model", "order tracks are diagnosed against a preset: give --model (e.g. driveline-4cyl)")
    raise ParameterError("kind", f"order-track diagnosis is not implemented yet ({len(tracks.order)} rows read and "
                         "checked); torsion-rig tests and dynamic stiffness tables are", "order_tracks")
