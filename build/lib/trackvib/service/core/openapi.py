"""What ``/openapi.json`` says beyond FastAPI's defaults: short operationIds, and the error
responses each operation can really give (400 for a ``Host`` not served on every operation;
400 / 413 from the body-size middleware only on the methods it reads the body of, 422 with
field-level reasons only where there is input); and the components of request bodies a route
documents by hand (``model_ref``: the recording upload's JSON body)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from fastapi import FastAPI
from fastapi.routing import APIRoute
from pydantic import BaseModel

from trackvib.service.core.schemas import DB_INT_MAX, DB_INT_MIN, ErrorOut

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


# models named by ``model_ref`` in a route's ``openapi_extra``: published as components
_BODY_MODELS: dict[str, type[BaseModel]] = {}


def model_ref(model: type[BaseModel]) -> dict[str, str]:
    """``{"$ref": ...}`` to ``model``'s component, for a request body a route documents by hand
    (``openapi_extra``: FastAPI does not see such a body); ``document_errors`` publishes it."""
    _BODY_MODELS[model.__name__] = model
    return {"$ref": REF.format(model=model.__name__)}


def _publish(components: dict[str, Any], model: type[BaseModel], mode: str) -> None:
    """``model``'s JSON schema and the models it uses as components (kept if already there)."""
    own = model.model_json_schema(ref_template=REF, mode=mode)  # type: ignore[arg-type]
    for name, sub in own.pop("$defs", {}).items():
        components.setdefault(name, sub)
    components.setdefault(model.__name__, own)


_BOUNDS = ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")
_DB_LIMITS = {float(DB_INT_MAX): DB_INT_MAX, float(DB_INT_MIN): DB_INT_MIN}


def exact_integer_bounds(node: Any) -> None:
    """Serve an integer schema's bounds as integers, in place. FastAPI's OpenAPI model keeps
    the components' bounds as floats, and the database's limit 2^63 - 1 (schemas.DB_INT_MAX)
    as a float is 2^63: one more than the database holds. A float bound of an integer is
    written back as that integer, the float of DB_INT_MAX / DB_INT_MIN as the limit itself."""
    if isinstance(node, dict):
        if node.get("type") == "integer":
            for key in _BOUNDS:
                value = node.get(key)
                if isinstance(value, float) and value.is_integer():
                    node[key] = _DB_LIMITS.get(value, int(value))
        for value in node.values():
            exact_integer_bounds(value)
    elif isinstance(node, list):
        for value in node:
            exact_integer_bounds(value)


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
    _publish(components, ErrorOut, "serialization")
    for model in _BODY_MODELS.values():
        _publish(components, model, "validation")
    exact_integer_bounds(schema)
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
