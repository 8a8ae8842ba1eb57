"""What ``/openapi.json`` says beyond FastAPI's defaults: short operationIds, and the error
responses each operation can really give (400 for a ``Host`` not served on every operation;
400 / 413 from the body-size middleware only on the methods it reads the body of, 422 with
field-level reasons only where there is input)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from fastapi import FastAPI
from fastapi.routing import APIRoute

from trackvib.service.schemas import ErrorOut

REF = "#/components/schemas/{model}"
ERROR_REF = {"$ref": REF.format(model="ErrorOut")}
HOST_ERROR = "Host header not served here (TRACKVIB_ALLOWED_HOSTS)"
BODY_ERRORS = {
    "400": f"Invalid Content-Length header, or {HOST_ERROR[0].lower()}{HOST_ERROR[1:]}",
    "413": "Body larger than TRACKVIB_MAX_BODY_BYTES",
}
INPUT_ERROR = "Invalid input, with field-level reasons"
STORAGE_ERROR = "Storage unavailable (read-only, disk full or database file gone)"
AUTH_ERRORS = {
    "401": "Missing, invalid, expired or revoked token, or a disabled user",
    "403": "The token's role is too low for this operation",
}


def operation_id(route: APIRoute) -> str:
    """The operationId: the route function's name (``create_job``, ``list_alerts``), short and
    stable for generated clients (no path or method noise)."""
    return route.name


def _error(description: str) -> dict[str, Any]:
    return {"description": description, "content": {"application/json": {"schema": ERROR_REF}}}


def document_errors(schema: dict[str, Any], bodyless_methods: Iterable[str]) -> dict[str, Any]:
    """Add 400 (Host) to every operation, 400 / 413 to the operations whose body the middleware
    reads, and give every 422 (the
    ones FastAPI adds for operations with parameters or a body) the service's error shape."""
    bodyless = {m.lower() for m in bodyless_methods}
    for ops in schema.get("paths", {}).values():
        for method, op in ops.items():
            responses = op.setdefault("responses", {})
            responses.setdefault("503", _error(STORAGE_ERROR))
            if method not in bodyless:
                for code, text in BODY_ERRORS.items():
                    responses.setdefault(code, _error(text))
            responses.setdefault("400", _error(HOST_ERROR))
            if "422" in responses:
                content = responses["422"].setdefault("content", {})
                ref = content.get("application/json", {}).get("schema", {}).get("$ref", "")
                if ref.endswith("/HTTPValidationError"):
                    responses["422"] = _error(INPUT_ERROR)
            elif op.get("parameters") or op.get("requestBody"):
                responses["422"] = _error(INPUT_ERROR)
            if op.get("security"):
                for code, text in AUTH_ERRORS.items():
                    responses.setdefault(code, _error(text))
    components = schema.setdefault("components", {}).setdefault("schemas", {})
    error_schema = ErrorOut.model_json_schema(ref_template=REF)
    components.update(error_schema.pop("$defs", {}))
    components.setdefault("ErrorOut", error_schema)
    text = repr(schema["paths"])
    for unused in ("HTTPValidationError", "ValidationError"):
        if REF.format(model=unused) not in text and unused in components:
            del components[unused]
    return schema


def publish_errors(app: FastAPI, bodyless_methods: Iterable[str]) -> None:
    """Make ``app.openapi()`` post-process FastAPI's schema with ``document_errors`` (once)."""
    plain = app.openapi
    methods = frozenset(bodyless_methods)

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = document_errors(plain(), methods)
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
