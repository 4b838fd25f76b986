"""Bad input gets a clear error naming the parameter and the rule."""

import math

import pytest

from dmflab.errors import ModelError, ParameterError
from dmflab.models import (ContactSpring, CoulombFriction, Inertia, Model, Spring, StagedSpring, build_preset,
                           get_preset)
from dmflab.models.parameters import parse_assignment


@pytest.mark.parametrize("value, rule", [(0.0, "> 0"), (-1.0, "> 0"), (math.nan, "finite"), (math.inf, "finite"),
                                         (True, "real number"), ("x", "real number")])
def test_inertia_must_be_positive_finite(value, rule):
    with pytest.raises(ParameterError) as e:
        Inertia(name="primary", inertia=value)
    assert e.value.parameter == "primary.inertia"
    assert rule in e.value.rule


def test_negative_stiffness_names_element():
    with pytest.raises(ParameterError) as e:
        Spring(name="k1", a="p", b="s", stiffness=-5.0)
    assert e.value.parameter == "k1.stiffness" and ">= 0" in e.value.rule


def test_staged_spring_needs_matching_stages():
    with pytest.raises(ParameterError) as e:
        StagedSpring(name="k2", a="c", b="s", stiffnesses=(1.0, 2.0), gaps=(0.0,))
    assert e.value.parameter == "k2.stiffnesses"


def test_unknown_node_is_reported():
    with pytest.raises(ParameterError) as e:
        Model(name="m", inertias=(Inertia(name="p", inertia=1.0),),
              elements=(Spring(name="k", a="p", b="nowhere", stiffness=1.0),))
    assert "nowhere" in str(e.value)


def test_duplicate_names_rejected():
    with pytest.raises(ModelError):
        Model(name="m", inertias=(Inertia(name="p", inertia=1.0), Inertia(name="p", inertia=2.0)))


def test_inconsistent_gear_loop_rejected():
    with pytest.raises(ModelError, match="inconsistent gear ratios"):
        Model(name="m", inertias=(Inertia(name="a", inertia=1.0), Inertia(name="b", inertia=1.0)),
              elements=(Spring(name="g1", a="a", b="b", stiffness=1.0, ratio=2.0),
                        Spring(name="g2", a="a", b="b", stiffness=1.0, ratio=3.0)))


def test_friction_requires_equal_speed():
    with pytest.raises(ParameterError) as e:
        CoulombFriction(name="f", a="a", b="b", mu=0.1, radius=0.1, ratio=2.0)
    assert e.value.parameter == "f.ratio"


def test_contact_gap_nonnegative():
    with pytest.raises(ParameterError) as e:
        ContactSpring(name="b1", a="p", b="c", stiffness=1e9, gap=-0.1)
    assert e.value.parameter == "b1.gap"


def test_preset_overrides_checked():
    preset = get_preset("arc-spring-5-mass")
    with pytest.raises(ParameterError) as e:
        preset.build({"J_pri": 0.0})
    assert e.value.parameter == "J_pri"
    with pytest.raises(ParameterError) as e:
        preset.build({"no_such": 1.0})
    assert e.value.parameter == "no_such" and "J_pri" in e.value.rule
    with pytest.raises(ParameterError):
        build_preset("no-such-preset")
    with pytest.raises(ParameterError) as e:
        parse_assignment("mu=nan", preset)
    assert "finite" in e.value.rule
    assert parse_assignment("speed=800rpm", preset) == ("speed", 800.0)
    with pytest.raises(ParameterError):
        parse_assignment("speed=800deg", preset)


def test_every_preset_parameter_has_metadata():
    from dmflab.models import PRESETS

    for preset in PRESETS.values():
        meta = preset.metadata()
        assert meta["parameters"]
        for p in meta["parameters"]:
            assert p["unit"] and p["source"] and p["description"]
            assert p["low"] <= p["value"] <= p["high"]
        preset.build()  # defaults build
