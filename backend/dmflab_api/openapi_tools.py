"""Post-processing of the generated OpenAPI document so that it holds JSON Schema keywords only.

Pydantic writes a constraint it cannot attach to a JSON Schema type under its own keyword: an
`Integer | None` field (a BeforeValidator inside a union) came out as {"type": "integer", "ge": 1,
"le": 50}. Validators ignore unknown keywords, so clients saw no bound at all."""

from __future__ import annotations

#: pydantic's constraint names → JSON Schema (2020-12, as OpenAPI 3.1 uses)
KEYWORDS = {"ge": "minimum", "le": "maximum", "gt": "exclusiveMinimum", "lt": "exclusiveMaximum",
            "min_length": "minLength", "max_length": "maxLength", "multiple_of": "multipleOf"}
#: objects whose keys are names, not keywords (a property called "ge" must stay)
_NAME_MAPS = {"properties", "patternProperties", "$defs", "definitions", "schemas", "paths", "responses",
              "headers", "content", "examples", "links", "callbacks", "securitySchemes", "parameters_by_name"}


def json_schema_keywords(node, _key: str | None = None):
    """Rename pydantic constraint keys to JSON Schema keywords in every schema object, in place."""
    if isinstance(node, list):
        for item in node:
            json_schema_keywords(item)
        return node
    if not isinstance(node, dict):
        return node
    if _key not in _NAME_MAPS and ("type" in node or "anyOf" in node or "$ref" in node):
        for ours, theirs in KEYWORDS.items():
            if ours in node and not isinstance(node[ours], (dict, list)):
                value = node.pop(ours)
                node.setdefault(theirs, value)
    for k, v in node.items():
        json_schema_keywords(v, k)
    return node
