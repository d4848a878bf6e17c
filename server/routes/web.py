"""The browser editor: ``GET /`` is web/index.html; the ES modules are served beside it."""

from importlib.resources import files
from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse, HTMLResponse
from starlette.exceptions import HTTPException
from starlette.staticfiles import StaticFiles

router = APIRouter(tags=["web"], include_in_schema=False)


def web_root() -> Path:
    return Path(str(files("web")))


class WebFiles(StaticFiles):
    """StaticFiles that serves only the editor's assets, never the package's Python files."""

    def lookup_path(self, path: str):
        if path.endswith((".py", ".pyc")) or "__pycache__" in path:
            return "", None
        return super().lookup_path(path)


@router.get("/", response_class=HTMLResponse)
def index():
    page = web_root() / "index.html"
    if not page.is_file():
        raise HTTPException(404, "the web editor is not installed (web/index.html missing)")
    return FileResponse(
        page, media_type="text/html; charset=utf-8", headers={"Cache-Control": "no-cache"}
    )


def static_files() -> WebFiles:
    return WebFiles(directory=web_root(), check_dir=False)
