"""Discrepancy workflow: find where simulation and measurement disagree, name the missing
effect, add it to the model and show the gap shrink. See docs/diagnosis.md.

    from dmflab.diagnosis import diagnose
    report = diagnose("examples/diagnosis/rig_tests_hidden_effect.csv", baseline="coulomb_friction")
    report.missing_effect, report.gap_before, report.gap_after, report.as_dict()
"""

from .effects import EFFECTS, VOCABULARY, parse_effects, rig_model, rig_torque
from .measurements import detect_kind, read_dynamic_stiffness, read_order_tracks, read_rig_tests
from .workflow import DiagnosisReport, diagnose

__all__ = [
    "diagnose",
    "DiagnosisReport",
    "EFFECTS",
    "VOCABULARY",
    "parse_effects",
    "rig_model",
    "rig_torque",
    "read_rig_tests",
    "read_dynamic_stiffness",
    "read_order_tracks",
    "detect_kind",
]
