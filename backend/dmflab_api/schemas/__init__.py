"""Request and response schemas (pydantic), one module per resource. Domain objects never appear here."""
