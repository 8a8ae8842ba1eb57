"""FastAPI application factory."""

from __future__ import annotations

import json
import logging
from contextlib import asynccontextmanager
from importlib import util as importlib_util
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from sqlalchemy.exc import DatabaseError
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException as StarletteHTTPException

from trackvib.service.api.deps import API_DEPENDENCIES
from trackvib.service.api.router import api_routers
from trackvib.service.auth.hashing import PasswordPool, dummy_hash
from trackvib.service.auth.role_routes import roles_answer
from trackvib.service.auth.throttle import LoginThrottle
from trackvib.service.core.api_docs import mount_docs
from trackvib.service.core.db import (
    StorageUnavailableError,
    is_storage_error,
    make_engine,
    make_sessionmaker,
    session_scope,
    storage_reason,
)
from trackvib.service.core.errors import RefusalError
from trackvib.service.core.openapi import operation_id, publish_errors
from trackvib.service.core.queue import JobQueue, make_queue
from trackvib.service.core.security import install_security
from trackvib.service.core.settings import Settings, get_settings
from trackvib.service.limits.defaults import ensure_default_limit_set, ensure_shipped_limit_sets
from trackvib.service.recordings.routes import body_limit as recording_body_limit

log = logging.getLogger("trackvib.service")
API_PREFIX = "/api/v1"
AUTH_OFF_WARNING = (
    "TRACKVIB_AUTH=off: NO ACCESS CONTROL. Anyone who can reach this port can change limit "
    "sets, delete jobs and resolve alerts. Use it only on a loopback address."
)
# BodySizeLimit reads the body of every other method (and may answer 400 / 413)
BODYLESS_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})


class BodySizeLimit:
    """Pure ASGI middleware: request bodies above ``max_bytes`` get 413 before any parsing (by
    their Content-Length; a body without one is read here up to the limit).
    ``routes``: routes with their own limit, ``(method, path regex, max_bytes, 413 text)``
    (the recording upload's, ``recordings/routes.body_limit``)."""

    def __init__(self, app, max_bytes: int, routes: tuple = ()) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.routes = routes

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http" or scope["method"] in BODYLESS_METHODS:
            await self.app(scope, receive, send)
            return
        max_bytes, too_large = self.max_bytes, self._too_large()
        for method, path, limit, msg in self.routes:
            if scope["method"] == method and path.match(scope.get("path", "")):
                max_bytes, too_large = limit, msg
                break
        headers = dict(scope.get("headers") or [])
        length = headers.get(b"content-length")
        if length is not None:
            try:
                n = int(length)
            except ValueError:
                await self._reply(send, 400, "invalid Content-Length header", "bad_header")
                return
            if n > max_bytes:
                await self._reply(send, 413, too_large, "body_too_large")
                return
            # the server holds the body to its Content-Length: it passes through unbuffered,
            # so a large upload (a recording) is never held in memory here
            await self.app(scope, receive, send)
            return
        body = bytearray()
        more = True
        while more:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            body.extend(message.get("body", b""))
            more = message.get("more_body", False)
            if len(body) > max_bytes:
                await self._reply(send, 413, too_large, "body_too_large")
                return
        replayed = False

        async def replay():
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": bytes(body), "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    def _too_large(self) -> str:
        return f"request body larger than {self.max_bytes} bytes (TRACKVIB_MAX_BODY_BYTES)"

    @staticmethod
    async def _reply(send, status: int, msg: str, type_: str) -> None:
        payload = json.dumps({"detail": [{"loc": ["body"], "msg": msg, "type": type_}]}).encode()
        await send(
            {
                "type": "http.response.start",
                "status": status,
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"content-length", str(len(payload)).encode()),
                ],
            }
        )
        await send({"type": "http.response.body", "body": payload})


STORAGE_RETRY_AFTER_S = 30


def storage_unavailable(reason: str) -> JSONResponse:
    """503 ``storage_unavailable`` in the error shape of every other error."""
    msg = f"storage unavailable: {reason}"
    return JSONResponse(
        status_code=503,
        content={"detail": [{"loc": [], "msg": msg, "type": "storage_unavailable"}]},
        headers={"Retry-After": str(STORAGE_RETRY_AFTER_S)},
    )


def _validation_detail(exc: RequestValidationError) -> list[dict[str, Any]]:
    out = []
    for e in exc.errors():
        out.append(
            {
                "loc": [p if isinstance(p, int) else str(p) for p in e.get("loc", ())],
                "msg": str(e.get("msg", "")),
                "type": str(e.get("type", "value_error")),
            }
        )
    return out


def _allowed_methods(app: FastAPI, scope) -> list[str]:
    from starlette.routing import Match

    methods: set[str] = set()
    for route in app.router.routes:
        route_methods = set(getattr(route, "methods", None) or ())
        for m in route_methods:
            if route.matches({**scope, "method": m})[0] == Match.FULL:
                methods |= route_methods
                break
    return sorted(methods)


def plotly_js_path() -> Path | None:
    spec = importlib_util.find_spec("plotly")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(next(iter(spec.submodule_search_locations))) / "package_data" / "plotly.min.js"
    return path if path.is_file() else None


def create_app(settings: Settings | None = None, queue: JobQueue | None = None) -> FastAPI:
    settings = settings or get_settings()
    engine = make_engine(settings.database_url, settings.min_free_disk_mb)
    factory = make_sessionmaker(engine)
    queue = queue or make_queue(settings)
    app = FastAPI(
        title="trackvib simulation service",
        version="0.1.0",
        description="Queues train-track vibration simulations, stores results, threshold "
        "checks (EN 13848-5 levels) and alerts.",
        lifespan=_lifespan(settings, engine, factory, queue),
        generate_unique_id_function=operation_id,
        # /docs is served from local files (mount_docs below); ReDoc would need a CDN
        docs_url=None,
        redoc_url=None,
    )
    app.state.settings = settings
    app.state.engine = engine
    app.state.session_factory = factory
    app.state.queue = queue
    app.state.login_throttle = LoginThrottle.from_settings(settings)  # in memory: throttle.py
    app.state.password_pool = PasswordPool(settings.login_hash_threads)
    app.state.storage_problem = None  # the last storage failure a request met (for the log)
    _add_error_handlers(app)
    routers = api_routers()
    for router in routers:
        app.include_router(router, prefix=API_PREFIX, dependencies=API_DEPENDENCIES)
    app.state.roles_answer = roles_answer(routers)  # checks ACTIONS against the routes
    publish_errors(app, BODYLESS_METHODS)
    mount_docs(app)
    _serve_files(app, settings)
    app.add_middleware(
        BodySizeLimit,
        max_bytes=settings.max_body_bytes,
        routes=(recording_body_limit(settings, API_PREFIX),),
    )
    install_security(app, settings)  # trusted hosts, cross-site refusal, CSP: outermost, last
    return app


def _lifespan(settings: Settings, engine, factory, queue: JobQueue):
    """The app's lifespan: at start-up migrate (if asked), ensure the shipped limit sets and
    start the queue; at shutdown stop the queue, the password pool and the engine."""

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        def startup() -> None:
            if not settings.auth:
                log.warning(AUTH_OFF_WARNING)
            if settings.auto_migrate:
                from trackvib.service.core.migrate import upgrade

                upgrade(settings.database_url)
            with session_scope(factory) as s:
                ensure_default_limit_set(s, settings.default_limit_set)
                ensure_shipped_limit_sets(s)
            if settings.auth:
                dummy_hash()  # made now, not in the first unknown user's login
            queue.start()

        await run_in_threadpool(startup)
        try:
            yield
        finally:
            await run_in_threadpool(queue.stop)
            app.state.password_pool.shutdown()
            engine.dispose()

    return lifespan


def _add_error_handlers(app: FastAPI) -> None:
    """Every error as JSON ``{"detail": [...]}``: validation 422, refusals, HTTP errors (a
    405 with every method of the path in Allow), storage failures 503, a bug's 500."""

    @app.exception_handler(RequestValidationError)
    async def _validation(_: Request, exc: RequestValidationError) -> JSONResponse:
        return JSONResponse(status_code=422, content={"detail": _validation_detail(exc)})

    @app.exception_handler(RefusalError)
    async def _refused(_: Request, exc: RefusalError) -> JSONResponse:
        return JSONResponse(status_code=exc.status, content={"detail": exc.detail})

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        detail = exc.detail
        if isinstance(detail, str):
            detail = [{"loc": [], "msg": detail, "type": "http_error"}]
        headers = dict(getattr(exc, "headers", None) or {})
        if exc.status_code == 405:  # every method of the path, not only the first route's
            headers["Allow"] = ", ".join(_allowed_methods(app, request.scope))
        return JSONResponse(
            status_code=exc.status_code, content={"detail": detail}, headers=headers or None
        )

    async def _storage(_: Request, exc: Exception) -> JSONResponse:
        """Storage failures (read-only, disk full, file gone): a JSON 503, never a 500."""
        if not is_storage_error(exc):
            raise exc
        reason = storage_reason(exc)
        if reason != app.state.storage_problem:  # once per change, not once per request
            log.warning("storage unavailable: %s", reason)
            app.state.storage_problem = reason
        return storage_unavailable(reason)

    for exc_type in (StorageUnavailableError, DatabaseError, OSError):
        app.add_exception_handler(exc_type, _storage)

    @app.exception_handler(Exception)
    async def _internal(_: Request, exc: Exception) -> JSONResponse:
        """A bug's 500 in the error shape of every other error (JSON, never plain text); the
        traceback goes to the log."""
        log.error("internal error", exc_info=exc)
        item = {"loc": [], "msg": "internal server error", "type": "internal_error"}
        return JSONResponse(status_code=500, content={"detail": [item]})


def _serve_files(app: FastAPI, settings: Settings) -> None:
    """Serve the local plotly.min.js (if installed) and the front end (``/`` and
    ``/static``; only /static: a catch-all mount at "/" would answer unknown API paths and
    methods)."""
    plotly_js = plotly_js_path()
    if plotly_js is not None:

        @app.get("/vendor/plotly.min.js", include_in_schema=False)
        def _plotly() -> FileResponse:
            return FileResponse(plotly_js, media_type="text/javascript")

    frontend = settings.resolved_frontend_dir()
    if frontend is not None:
        index = frontend / "index.html"

        @app.get("/", include_in_schema=False)
        def _index() -> FileResponse:
            return FileResponse(index, media_type="text/html")

        # only /static: a catch-all mount at "/" would answer unknown API paths and methods
        app.mount("/static", StaticFiles(directory=frontend), name="static")


def app_factory() -> FastAPI:
    """For `uvicorn --factory trackvib.service.main:app_factory`."""
    return create_app()
