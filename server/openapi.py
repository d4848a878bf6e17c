"""The OpenAPI document, shaped so that client generators take all of it.

FastAPI's own document, with two changes:

- one schema per model (``separate_input_output_schemas=False`` on the app): a model whose
  input and output differ (``Light``'s ``azimuth``/``elevation`` are input-only) otherwise
  becomes ``Light-Input`` and ``Light-Output``, which generators name alike ("duplicate models
  with name Light" in openapi-python-client);
- an object-valued default (``outline.silhouette``'s ``{"width": 2, ...}``, ``style``'s
  ``{"kind": "cel"}``) moves to ``x-default``: generators map a model-typed property to a class
  and accept no default but null for it ("only None is allowed"), which dropped the render
  requests whole. Nothing is lost: every field of the nested model keeps its own default, and
  ``GET /api/render/defaults`` serves the whole object.
"""

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi


def _move_object_defaults(node: Any) -> None:
    if isinstance(node, dict):
        if isinstance(node.get("default"), dict):
            node["x-default"] = node.pop("default")
        for value in node.values():
            _move_object_defaults(value)
    elif isinstance(node, list):
        for value in node:
            _move_object_defaults(value)


def install(app: FastAPI) -> None:
    """Serve the generator-ready document at ``app.openapi_url`` (built once, on first use)."""

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = get_openapi(
                title=app.title,
                version=app.version,
                description=app.description,
                routes=app.routes,
                tags=app.openapi_tags,
                separate_input_output_schemas=app.separate_input_output_schemas,
            )
            _move_object_defaults(schema.get("components", {}))
            app.openapi_schema = schema
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
