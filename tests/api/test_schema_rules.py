"""Cross-field rules published in the OpenAPI schema agree with the server's validation: for each rule
a JSON Schema states (test_schemathesis.py CROSS_FIELD lists the ones it cannot), the published schema
and the request model accept and refuse exactly the same bodies."""

from __future__ import annotations

import jsonschema
import pytest
from pydantic import ValidationError

from dmflab.analyses.engine_start import PRESETS as ENGINE_START_PRESETS
from dmflab.models.presets import PRESETS
from dmflab_api.app import create_app
from dmflab_api.problems import ApiProblem
from dmflab_api.schemas.diagnosis import DiagnoseRequest
from dmflab_api.schemas.engine_start import EngineStartRequest
from dmflab_api.schemas.rig import BackCalculationRequest
from dmflab_api.settings import Settings


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    app = create_app(Settings(data_dir=tmp_path_factory.mktemp("schema"), warmup=False))
    return app.openapi()


def _validator(spec, name):
    """A validator of components/schemas/<name> with the document's $refs resolvable."""
    doc = {"$ref": f"#/components/schemas/{name}", "components": spec["components"]}
    return jsonschema.Draft202012Validator(doc)


def _accepted(model, body) -> bool:
    try:
        model.model_validate(body)
        return True
    except (ValidationError, ApiProblem):  # a model validator raises the API's problem directly
        return False


CSV = "a,b\n1,2\n3,4\n"


@pytest.mark.parametrize(
    "body",
    [
        {},
        {"dataset": "ab12"},
        {"csv": CSV},
        {"dataset": "ab12", "csv": CSV},
        {"dataset": None, "csv": CSV},
        {"dataset": "ab12", "csv": None},
        {"dataset": None, "csv": None},
    ],
)
def test_diagnose_exactly_one_source(spec, body):
    v = _validator(spec, "DiagnoseRequest")
    assert v.is_valid(body) == _accepted(DiagnoseRequest, body), body
    # and the rule itself: a string in exactly one of the two
    assert v.is_valid(body) == ((body.get("dataset") is not None) != (body.get("csv") is not None))


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_engine_start_and_back_calculation_presets(spec, preset):
    body = {"model": {"preset": preset}}
    es = _validator(spec, "EngineStartRequest")
    assert es.is_valid(body) == _accepted(EngineStartRequest, body) == (preset in ENGINE_START_PRESETS)
    bc = _validator(spec, "BackCalculationRequest")
    rig = {"j_tm", "k_fw1", "k_tm", "j_prop", "k_prop"} <= {p.name for p in PRESETS[preset].parameters}
    assert bc.is_valid(body) == _accepted(BackCalculationRequest, body) == rig
