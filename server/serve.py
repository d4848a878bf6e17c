"""Run the service: ``serve(host, port, data_dir, workers)`` is what ``shade-table serve`` calls.

Each uvicorn worker process builds its own app through the factory, so each owns one GL
context (docs/DESIGN.md §4). With several workers on SQLite they share the file (WAL) and the
blob folder; for several machines point SHADE_TABLE_DATABASE_URL at PostgreSQL and set
SHADE_TABLE_BLOB_STORE=database (docs/DESIGN.md §6). SIGTERM drains each process before it
exits (``server/drain.py``); uvicorn's graceful timeout then bounds what is still open.
"""

import os
from pathlib import Path

import uvicorn
from pydantic import ValidationError

from renderer.errors import ShadeTableError

GRACEFUL_SHUTDOWN_S = 10


def app_factory():
    """Module-level factory for uvicorn (``server.serve:app_factory``, ``--factory``)."""
    from server.app import create_app

    return create_app()


def editor_url(host: str, port: int) -> str:
    shown = "127.0.0.1" if host in ("0.0.0.0", "", "::") else host
    if ":" in shown and not shown.startswith("["):
        shown = f"[{shown}]"
    return f"http://{shown}:{port}/"


def serve(
    host: str = "127.0.0.1",
    port: int = 8000,
    data_dir: str | Path | None = None,
    workers: int = 1,
    log_level: str = "info",
) -> None:
    """Serve until interrupted. ``data_dir`` overrides SHADE_TABLE_DATA_DIR."""
    if data_dir is not None:
        # Through the environment, so worker processes (which re-import) see it too.
        os.environ["SHADE_TABLE_DATA_DIR"] = str(Path(data_dir).expanduser().resolve())
        from server.settings import get_settings

        get_settings.cache_clear()
    _check_settings()
    print(f"shade-table editor: {editor_url(host, port)}", flush=True)
    uvicorn.run(
        "server.serve:app_factory",
        factory=True,
        host=host,
        port=port,
        workers=max(int(workers), 1),
        log_level=log_level,
        proxy_headers=True,
        timeout_graceful_shutdown=GRACEFUL_SHUTDOWN_S,
    )


def _check_settings() -> None:
    """Refuse bad SHADE_TABLE_ settings here, in one line each, rather than as a traceback
    from every worker process."""
    from server.settings import get_settings

    try:
        get_settings()
    except ValidationError as exc:
        first = exc.errors()[0]
        name = "SHADE_TABLE_" + "_".join(str(p) for p in first["loc"]).upper()
        message = str(first["msg"]).removeprefix("Value error, ")
        raise ShadeTableError(message, name if first["loc"] else None) from None


if __name__ == "__main__":  # python -m server.serve [port]
    import sys

    serve(port=int(sys.argv[1]) if len(sys.argv) > 1 else 8000)
