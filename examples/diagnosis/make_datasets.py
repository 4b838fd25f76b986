"""Regenerate the example measurements with a hidden effect:

    .venv/bin/python examples/diagnosis/make_datasets.py

rig_tests_hidden_effect.csv      16 torsion-rig tests (10,000 rows), spring + Coulomb friction + a hidden
                                 centrifugal friction; diagnose with --baseline coulomb_friction
dynamic_stiffness_hidden_effect.csv   dynamic stiffness table (36 rows), spring + Coulomb friction + a
                                 hidden fractional damper; diagnose with --baseline coulomb_friction
order_tracks_hidden_effect.csv   order-2 tracks of secondary.speed, 1000–3000 rpm at throttle 0.2 and 0.4, from
                                 driveline-4cyl plus a hidden stiffening stage (+60 N·m/° beyond 12°) between
                                 primary and secondary, 2 % noise; diagnose with --model driveline-4cyl (the
                                 preset values used are in the truth file: pass them as overrides if the
                                 preset's defaults have changed since)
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
    from dmflab.diagnosis.orders import simulate_order_tracks
    from dmflab.models.presets import get_preset
    hidden = {"stiffening_stage": {"stiffening_stage.stiffness_Nm_per_deg": 60.0, "stiffening_stage.knee_deg": 12.0}}
    # the preset's values at generation, so the example stays diagnosable when the defaults move
    pinned = get_preset("driveline-4cyl").values()
    (HERE / "order_tracks_hidden_effect.csv").write_text(simulate_order_tracks(hidden=hidden, seed=1, overrides=pinned))
    (HERE / "order_tracks_hidden_effect.truth.json").write_text(json.dumps(dict(
        hidden="stiffening_stage", effects=["stiffening_stage"], values=hidden["stiffening_stage"], model="driveline-4cyl",
        overrides=pinned, baseline=[]), indent=2) + "\n")
    print("order_tracks_hidden_effect stiffening_stage against driveline-4cyl")
