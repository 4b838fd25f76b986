"""Regenerate the example measurements with a hidden effect (issue 5 item 5):

    .venv/bin/python examples/diagnosis/make_datasets.py

rig_tests_hidden_effect.csv      16 torsion-rig tests (10,000 rows), spring + Coulomb friction + a hidden
                                 centrifugal friction; diagnose with --baseline coulomb_friction
dynamic_stiffness_hidden_effect.csv   dynamic stiffness table (36 rows), spring + Coulomb friction + a
                                 hidden fractional damper; diagnose with --baseline coulomb_friction
The truth of each is written next to it (*.truth.json) for checking the diagnosis.
"""

import json
import pathlib

from dmflab.diagnosis.synthetic import hidden_dynamic_dataset, hidden_rig_dataset

HERE = pathlib.Path(__file__).resolve().parent

if __name__ == "__main__":
    for name, (text, base, truth) in {
        "rig_tests_hidden_effect": hidden_rig_dataset("centrifugal_friction", seed=2026),
        "dynamic_stiffness_hidden_effect": hidden_dynamic_dataset("fractional_damping", seed=2026),
    }.items():
        (HERE / f"{name}.csv").write_text(text)
        (HERE / f"{name}.truth.json").write_text(json.dumps(dict(truth, baseline=list(base)), indent=2) + "\n")
        print(name, truth["hidden"], "baseline:", ",".join(base) or "(spring only)")
