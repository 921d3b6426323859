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
==========================  ===============================================================

Errors are ``{"error": "<one line>"}``: 400 for a request the library rejects (bad
cell, unknown planner, malformed upload), 411/413 for a missing or too large body,
422 for a body of the wrong shape, 500 for anything unexpected (the server keeps
serving). Planner work runs in worker threads, never on the event loop.
"""

from __future__ import annotations

import logging
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, Field
from starlette.concurrency import run_in_threadpool

from transpath.errors import TranspathError
from transpath.web.service import Playground, PlaygroundConfig, grid_from_rows

#: Largest request body accepted (bytes): a 1024 x 1024 grid is about 1.1 MB of JSON.
MAX_BODY = 16 * 1024 * 1024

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


def create_app(config: PlaygroundConfig | None = None,
               playground: Playground | None = None) -> FastAPI:
    """The playground app (serve it with uvicorn: ``transpath serve``)."""
    from transpath import __version__

    pg = playground or Playground(config)
    app = FastAPI(title="transpath playground", version=__version__,
                  description="Plan on a grid with classic and learned planners, side by side.",
                  docs_url=None, redoc_url=None)  # the Swagger page loads from a CDN
    app.state.playground = pg

    _add_error_handling(app)
    _add_map_routes(app, pg)
    _add_plan_routes(app, pg)
    return app


def _add_error_handling(app: FastAPI) -> None:
    """The body-size guard and one JSON error line per failure (4xx for the user's)."""
    @app.middleware("http")
    async def limit_body(request: Request, call_next: Any) -> Response:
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
        return JSONResponse({"error": str(exc)}, 400)

    @app.exception_handler(RequestValidationError)
    async def bad_shape(_: Request, exc: RequestValidationError) -> JSONResponse:
        first = exc.errors()[0] if exc.errors() else {}
        where = ".".join(str(p) for p in first.get("loc", ()) if p != "body")
        msg = first.get("msg", "invalid request")
        return JSONResponse({"error": f"{where}: {msg}" if where else msg}, 422)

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
            "Content-Disposition": 'attachment; filename="playground.map"'})

    @app.post("/export/scen", response_class=PlainTextResponse)
    async def export_scen(req: ScenRequest) -> PlainTextResponse:
        grid = grid_from_rows(req.grid)
        text = await run_in_threadpool(pg.export_scen, grid, [t.model_dump() for t in req.tasks],
                                       req.map_name)
        return PlainTextResponse(text, headers={
            "Content-Disposition": f'attachment; filename="{Path(req.map_name).stem}.scen"'})

    @app.post("/export/png")
    async def export_png(req: PlanRequest) -> Response:
        def work() -> bytes:
            grid = grid_from_rows(req.grid)
            return pg.comparison_png(grid, req.start, req.goal, req.planners,
                                     corner_cutting=req.corner_cutting)

        png = await run_in_threadpool(work)
        return Response(png, media_type="image/png", headers={
            "Content-Disposition": 'attachment; filename="comparison.png"'})
