"""The playground's HTTP API and page (FastAPI): ``create_app(config) -> FastAPI``.

Routes (JSON in and out unless noted; grids are row strings, cells ``[row, col]``,
see :mod:`transpath.web.service` for the encodings):

==========================  ===============================================================
``GET /``                   the playground page (static, works offline)
``GET /health``             ``{"status": "ok", "version"}``
``GET /planners``           every planner, whether it is available, and why not
``GET /maps/classes``       procedural map classes (``mp``, ``diverse``)
``GET /maps/examples``      built-in example names
``GET /maps/examples/{n}``  a built-in map with its ``.scen`` tasks
``POST /maps/procedural``   ``{"cls", "seed", "size"}`` -> a procedural map and tasks
``GET /maps/tmp-task``      ``?index=N`` -> a TMP test task (hardness >= 1.05)
``POST /maps/upload``       ``{"map_text", "scen_text"?, "map_name"?, "scen_name"?}``
``POST /plan``              ``{"grid", "start", "goal", "planners", "corner_cutting"}``
``POST /export/map``        ``{"grid"}`` -> ``.map`` text
``POST /export/scen``       ``{"grid", "tasks", "map_name"?}`` -> ``.scen`` text
``POST /export/png``        a plan request -> the comparison as a PNG image
``GET /palette``            the colours of every grid picture (:mod:`transpath.palette`)
==========================  ===============================================================

Every error body is ``{"error": "<one line>"}``: 400 for a request the library rejects
(bad cell, unknown planner, malformed upload) or a ``Host`` header the app does not
serve, 404 / 405 for an unknown route or method, 411 / 413 for a missing or too large
body, 413 also for work over the budget (:meth:`~transpath.web.service.Playground.estimate`),
422 for a body of the wrong shape or not JSON, 503 when the planners stayed busy for the
whole time limit, 500 for anything unexpected (the server keeps serving). Planner work
runs in worker threads, never on the event loop.

``allowed_hosts`` (DNS-rebinding protection): the ``Host`` names the app answers;
:func:`allowed_hosts_for` gives those of a bind address, None answers any.
"""

from __future__ import annotations

import ipaddress
import logging
import re
import socket
from collections.abc import Iterable
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import quote

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, Field
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException as StarletteHTTPException

from transpath.errors import TranspathError
from transpath.web.service import Busy, OverBudget, Playground, PlaygroundConfig, grid_from_rows

#: Largest request body accepted (bytes): a 1024 x 1024 grid is about 1.1 MB of JSON.
MAX_BODY = 16 * 1024 * 1024
#: The names a loopback-bound playground answers to.
LOOPBACK_HOSTS: tuple[str, ...] = ("localhost", "127.0.0.1", "::1")
#: Bind addresses meaning "every interface".
WILDCARD_HOSTS: tuple[str, ...] = ("", "0.0.0.0", "::")

log = logging.getLogger("transpath.web")


class PlanRequest(BaseModel):
    """One task and the planners to run on it."""

    grid: list[str] = Field(description="rows of '0' (free) / '1' (blocked)")
    start: list[int] = Field(description="[row, col]")
    goal: list[int] = Field(description="[row, col]")
    planners: list[str] = Field(description="planner names, see GET /planners")
    corner_cutting: bool = True


class ProceduralRequest(BaseModel):
    """A procedural map: class, seed, side (32 or 64)."""

    cls: str
    seed: int = 0
    size: int = 64


class UploadRequest(BaseModel):
    """A MovingAI map (and optionally scen) file's text."""

    map_text: str
    scen_text: str | None = None
    map_name: str = "uploaded.map"
    scen_name: str = "uploaded.scen"


class GridRequest(BaseModel):
    """A grid alone."""

    grid: list[str]


class Task(BaseModel):
    """A start and a goal."""

    start: list[int]
    goal: list[int]


class ScenRequest(BaseModel):
    """A grid and tasks to export as ``.scen``."""

    grid: list[str]
    tasks: list[Task]
    map_name: str = "playground.map"


def _static_dir() -> Path:
    return Path(str(resources.files("transpath.web").joinpath("static")))


def is_loopback(host: str) -> bool:
    """Whether a bind address (name or IP) is this machine's loopback only."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def allowed_hosts_for(bind: str, extra: Iterable[str] = ()) -> list[str]:
    """The ``Host`` names a playground bound to ``bind`` answers (plus ``extra``).

    Loopback: ``localhost``, ``127.0.0.1``, ``::1``. A specific address: that address
    and the loopback names. Every interface (``0.0.0.0``, ``::``): the loopback names,
    this machine's host name and fully qualified name, and any IP literal (an IP in the
    ``Host`` header cannot be a rebound DNS name). ``extra`` names may start with
    ``*.`` (any subdomain).
    """
    hosts = [*LOOPBACK_HOSTS]
    if bind not in WILDCARD_HOSTS:
        hosts.append(bind.strip("[]").lower())
    else:
        hosts += [socket.gethostname().lower(), socket.getfqdn().lower(), "<ip>"]
    hosts += [h.strip().lower() for h in extra if h.strip()]
    return list(dict.fromkeys(hosts))


def _host_name(header: str) -> str:
    """The name part of a ``Host`` header (no port; IPv6 without brackets), lower case."""
    h = header.strip().lower()
    if h.startswith("["):
        return h[1:h.find("]")] if "]" in h else h
    return h.rsplit(":", 1)[0] if h.count(":") == 1 else h


def host_allowed(header: str | None, allowed: Iterable[str]) -> bool:
    """Whether a request's ``Host`` header names one of ``allowed`` (see
    :func:`allowed_hosts_for`; ``"<ip>"`` admits any IP literal)."""
    if not header:
        return False
    name = _host_name(header)
    for a in allowed:
        if a == "<ip>":
            try:
                ipaddress.ip_address(name)
                return True
            except ValueError:
                continue
        if a == name or (a.startswith("*.") and name.endswith(a[1:])):
            return True
    return False


def content_disposition(filename: str) -> str:
    """An ``attachment`` header value for any file name: an ASCII fallback
    ``filename="..."`` (any character but ASCII letters, digits, ``._-`` and space as
    ``_``: no quote or backslash can break out of it) and the exact
    name as RFC 5987 ``filename*=UTF-8''...``."""
    fallback = re.sub(r"[^A-Za-z0-9._ -]", "_", filename).strip() or "download"
    return f"attachment; filename=\"{fallback}\"; filename*=UTF-8''{quote(filename, safe='')}"


def create_app(config: PlaygroundConfig | None = None,
               playground: Playground | None = None, *,
               allowed_hosts: Iterable[str] | None = LOOPBACK_HOSTS) -> FastAPI:
    """The playground app (serve it with uvicorn: ``transpath serve``).

    ``allowed_hosts``: the ``Host`` header names answered (default: the loopback names;
    see :func:`allowed_hosts_for`); any other gets a 400. None answers every name (only
    behind a proxy that checks it, or on a trusted network).
    """
    from transpath import __version__

    pg = playground or Playground(config)
    app = FastAPI(title="transpath playground", version=__version__,
                  description="Plan on a grid with classic and learned planners, side by side.",
                  docs_url=None, redoc_url=None)  # the Swagger page loads from a CDN
    app.state.playground = pg
    app.state.allowed_hosts = None if allowed_hosts is None else list(allowed_hosts)

    _add_error_handling(app)
    _add_map_routes(app, pg)
    _add_plan_routes(app, pg)
    return app


def _add_error_handling(app: FastAPI) -> None:
    """The Host check, the body-size guard and one JSON error line per failure."""
    @app.middleware("http")
    async def limit_body(request: Request, call_next: Any) -> Response:
        allowed = app.state.allowed_hosts
        if allowed is not None and not host_allowed(request.headers.get("host"), allowed):
            names = ", ".join(a for a in allowed if a != "<ip>")
            return JSONResponse({"error": f"Host header {request.headers.get('host')!r} is not "
                                 f"served here (DNS-rebinding protection); this playground "
                                 f"answers {names}. Start it with --allowed-host NAME or "
                                 "--any-host to change that"}, 400)
        if request.method in ("POST", "PUT", "PATCH"):
            length = request.headers.get("content-length")
            if length is None:
                return JSONResponse({"error": "a Content-Length header is required"}, 411)
            if not length.isdigit() or int(length) > MAX_BODY:
                return JSONResponse({"error": f"request body larger than {MAX_BODY} bytes"},
                                    413)
        return await call_next(request)

    @app.exception_handler(TranspathError)
    async def user_error(_: Request, exc: TranspathError) -> JSONResponse:
        if isinstance(exc, Busy):
            return JSONResponse({"error": str(exc)}, 503, headers={"Retry-After": "5"})
        return JSONResponse({"error": str(exc)}, 413 if isinstance(exc, OverBudget) else 400)

    @app.exception_handler(RequestValidationError)
    async def bad_shape(_: Request, exc: RequestValidationError) -> JSONResponse:
        first = exc.errors()[0] if exc.errors() else {}
        if first.get("type") == "json_invalid":
            return JSONResponse({"error": "request body: not valid JSON in UTF-8 "
                                 f"({first.get('ctx', {}).get('error', 'decode error')})"}, 422)
        where = ".".join(str(p) for p in first.get("loc", ()) if p != "body")
        msg = first.get("msg", "invalid request")
        return JSONResponse({"error": f"{where}: {msg}" if where else msg}, 422)

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        what = {404: f"no such route: {request.method} {request.url.path}",
                405: f"method {request.method} not allowed on {request.url.path}"}
        if exc.status_code == 400 and "parsing the body" in str(exc.detail):
            what[400] = "request body: not valid JSON in UTF-8 (could not be parsed)"
        return JSONResponse({"error": what.get(exc.status_code, str(exc.detail))},
                            exc.status_code, headers=getattr(exc, "headers", None))

    @app.exception_handler(MemoryError)
    async def no_memory(_: Request, exc: MemoryError) -> JSONResponse:
        return JSONResponse({"error": "out of memory for this request; try a smaller grid"},
                            413)

    @app.exception_handler(Exception)
    async def unexpected(_: Request, exc: Exception) -> JSONResponse:
        log.exception("unexpected error")
        return JSONResponse({"error": f"internal error: {type(exc).__name__}: {exc}"}, 500)


def _add_map_routes(app: FastAPI, pg: Playground) -> None:
    """The page, health, the planner list and the map sources."""
    from transpath import __version__

    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(_static_dir() / "index.html")

    app.mount("/static", StaticFiles(directory=_static_dir()), name="static")

    @app.get("/health")
    async def health() -> dict[str, str]:
        return {"status": "ok", "version": __version__}

    @app.get("/palette")
    async def palette() -> dict[str, Any]:
        from transpath.palette import palette as colours

        return colours()

    @app.get("/planners")
    async def planners() -> list[dict[str, Any]]:
        return pg.planners()

    @app.get("/maps/classes")
    async def classes() -> dict[str, list[str]]:
        return pg.map_classes()

    @app.get("/maps/examples")
    async def examples() -> list[str]:
        from transpath.assets import example_names

        return example_names()

    @app.get("/maps/examples/{name}")
    async def example(name: str) -> dict[str, Any]:
        return await run_in_threadpool(pg.example, name)

    @app.post("/maps/procedural")
    async def procedural(req: ProceduralRequest) -> dict[str, Any]:
        return await run_in_threadpool(pg.procedural, req.cls, req.seed, req.size)

    @app.get("/maps/tmp-task")
    async def tmp_task(index: int = 0) -> dict[str, Any]:
        return await run_in_threadpool(pg.tmp_task, index)

    @app.post("/maps/upload")
    async def upload(req: UploadRequest) -> dict[str, Any]:
        return await run_in_threadpool(pg.parse_upload, req.map_text, req.scen_text,
                                       req.map_name, req.scen_name)


def _add_plan_routes(app: FastAPI, pg: Playground) -> None:
    """Planning and the exports (.map, .scen, PNG)."""
    def _plan(req: PlanRequest) -> dict[str, Any]:
        grid = grid_from_rows(req.grid)
        return pg.plan(grid, req.start, req.goal, req.planners,
                       corner_cutting=req.corner_cutting)

    @app.post("/plan")
    async def plan(req: PlanRequest) -> dict[str, Any]:
        return await run_in_threadpool(_plan, req)

    @app.post("/export/map", response_class=PlainTextResponse)
    async def export_map(req: GridRequest) -> PlainTextResponse:
        text = pg.export_map(grid_from_rows(req.grid))
        return PlainTextResponse(text, headers={
            "Content-Disposition": content_disposition("playground.map")})

    @app.post("/export/scen", response_class=PlainTextResponse)
    async def export_scen(req: ScenRequest) -> PlainTextResponse:
        grid = grid_from_rows(req.grid)
        text = await run_in_threadpool(pg.export_scen, grid, [t.model_dump() for t in req.tasks],
                                       req.map_name)
        return PlainTextResponse(text, headers={
            "Content-Disposition": content_disposition(f"{Path(req.map_name).stem}.scen")})

    @app.post("/export/png")
    async def export_png(req: PlanRequest) -> Response:
        def work() -> bytes:
            grid = grid_from_rows(req.grid)
            return pg.comparison_png(grid, req.start, req.goal, req.planners,
                                     corner_cutting=req.corner_cutting)

        png = await run_in_threadpool(work)
        return Response(png, media_type="image/png", headers={
            "Content-Disposition": content_disposition("comparison.png")})
