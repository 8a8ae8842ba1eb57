"""Interactive API documentation at ``/docs`` with no network: Swagger UI's files come from the
``swagger-ui-py`` package (its ``static/`` folder, Swagger UI 5, which reads OpenAPI 3.1) and are
served under ``/vendor/swagger-ui/``, following FastAPI's self-hosting recipe. The page is
FastAPI's ``get_swagger_ui_html`` with its inline start-up script moved into a served file, so
that it runs under the CSP ``script-src 'self'`` (service/core/security.py)."""

from __future__ import annotations

import html
import json
import re
from importlib import util as importlib_util
from pathlib import Path

from fastapi import FastAPI
from fastapi.openapi.docs import get_swagger_ui_oauth2_redirect_html, swagger_ui_default_parameters
from fastapi.responses import HTMLResponse, Response
from fastapi.staticfiles import StaticFiles

SWAGGER_PREFIX = "/vendor/swagger-ui"
SWAGGER_FILES = ("swagger-ui-bundle.js", "swagger-ui.css", "favicon-32x32.png")


def swagger_ui_dir() -> Path | None:
    """The folder of Swagger UI's files in the installed ``swagger-ui-py``, without importing it
    (its package imports jinja2 and its framework handlers, which are not needed here)."""
    spec = importlib_util.find_spec("swagger_ui")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(next(iter(spec.submodule_search_locations))) / "static"
    return path if all((path / f).is_file() for f in SWAGGER_FILES) else None


def _docs_html(title: str, init_js: str) -> str:
    return f"""<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1.0">
<link type="text/css" rel="stylesheet" href="{SWAGGER_PREFIX}/swagger-ui.css">
<link rel="icon" href="{SWAGGER_PREFIX}/favicon-32x32.png">
<title>{html.escape(title)}</title>
</head>
<body>
<div id="swagger-ui"></div>
<script src="{SWAGGER_PREFIX}/swagger-ui-bundle.js"></script>
<script src="{init_js}"></script>
</body>
</html>
"""


def _init_js(openapi_url: str, oauth_url: str) -> str:
    """Swagger UI's start-up (FastAPI's default parameters), as a file: the CSP allows no
    inline script."""
    config = {**swagger_ui_default_parameters, "url": openapi_url, "dom_id": "#swagger-ui"}
    return (
        f"window.ui = SwaggerUIBundle(Object.assign({json.dumps(config)}, {{\n"
        f"  oauth2RedirectUrl: window.location.origin + {json.dumps(oauth_url)},\n"
        "  presets: [SwaggerUIBundle.presets.apis, SwaggerUIBundle.SwaggerUIStandalonePreset],\n"
        "}));\n"
    )


def _inline_script(page: str) -> str:
    """The body of the one inline ``<script>`` of FastAPI's OAuth2 redirect page."""
    match = re.search(r"<script>(.*?)</script>", page, flags=re.S)
    if match is None:
        raise RuntimeError("FastAPI's OAuth2 redirect page has no inline script any more")
    return match.group(1)


def mount_docs(app: FastAPI, docs_url: str = "/docs") -> bool:
    """Serve ``docs_url`` from local files; False (and no route) when the package is missing.
    The page's scripts are all files (``{docs_url}/init.js``, ``{oauth}.js``), never inline."""
    static = swagger_ui_dir()
    if static is None:
        return False
    app.mount(SWAGGER_PREFIX, StaticFiles(directory=static), name="swagger-ui")
    oauth_url = f"{docs_url}/oauth2-redirect"
    init_url = f"{docs_url}/init.js"
    title = f"{app.title} - API documentation"
    redirect_js = _inline_script(get_swagger_ui_oauth2_redirect_html().body.decode())
    redirect_page = (
        '<!doctype html>\n<html lang="en-US">\n<head><title>Swagger UI: OAuth2 Redirect</title>'
        f'</head>\n<body>\n<script src="{oauth_url}.js"></script>\n</body>\n</html>\n'
    )

    @app.get(docs_url, include_in_schema=False)
    def _docs() -> HTMLResponse:
        return HTMLResponse(_docs_html(title, init_url))

    @app.get(init_url, include_in_schema=False)
    def _docs_init() -> Response:
        js = _init_js(app.openapi_url or "/openapi.json", oauth_url)
        return Response(js, media_type="text/javascript")

    @app.get(oauth_url, include_in_schema=False)
    def _oauth_redirect() -> HTMLResponse:
        return HTMLResponse(redirect_page)

    @app.get(f"{oauth_url}.js", include_in_schema=False)
    def _oauth_redirect_js() -> Response:
        return Response(redirect_js, media_type="text/javascript")

    return True
