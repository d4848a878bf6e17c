"""Server fixtures (owned by the service work): a real uvicorn process on a loopback port.

``live_server`` (session scope) runs the real app (``create_app`` through the uvicorn factory)
in a subprocess with a temporary data dir, SQLite, and an 8 MiB upload limit. It yields a
:class:`LiveServer` with ``.url`` (ends in "/"), ``.data_dir`` and ``.restart()`` (stop, start
again on the same port and data dir: same URL). ``pg_server`` is the same against PostgreSQL
(``SHADE_TABLE_TEST_DATABASE_URL``; skipped locally without it, a failure in CI) with the
blobs in PostgreSQL too (``blob_store=database``), as a cluster runs.
``start_server(**settings)`` starts one with other settings; it stops at the end of the test.

``SHADE_TABLE_TEST_LIVE_SERVER=postgres`` makes ``live_server`` that PostgreSQL server as well,
so the whole API suite (``tests/test_api_*.py``) runs against the database blob store.

A subprocess rather than a thread: the server gets its own warnings filter (pytest's "error"
must not turn a library warning into a 500), and a restart is a real process restart.
"""

import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import pytest

from tests.conftest import skip_or_fail

ROOT = Path(__file__).resolve().parents[1]
PG_ENV = "SHADE_TABLE_TEST_DATABASE_URL"
LIVE_ENV = "SHADE_TABLE_TEST_LIVE_SERVER"
MiB = 1024 * 1024
TEST_UPLOAD_LIMIT = 8 * MiB


def _die_with_parent() -> None:
    """Linux: SIGTERM the server when pytest dies, so a killed run leaves no server behind."""
    import contextlib
    import ctypes
    import signal

    with contextlib.suppress(OSError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


class LiveServer:
    def __init__(self, data_dir: Path, database_url: str | None = None, **settings):
        self.data_dir = Path(data_dir)
        self.database_url = database_url
        self.settings = {"max_upload_bytes": TEST_UPLOAD_LIMIT, **settings}
        # A free port, given to uvicorn by number. (Not ``--fd``: uvicorn takes an fd for a
        # Unix socket, so asyncio leaves Nagle on and every response waits ~40 ms for an ACK.)
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
            probe.bind(("127.0.0.1", 0))
            self.host, self.port = probe.getsockname()
        self.url = f"http://{self.host}:{self.port}/"
        self.log_path = self.data_dir / "server.log"
        self.proc: subprocess.Popen | None = None

    @property
    def env(self) -> dict[str, str]:
        env = {
            k: v
            for k, v in os.environ.items()
            if not k.startswith("SHADE_TABLE_") or k in ("SHADE_TABLE_CORPUS",)
        }
        env["SHADE_TABLE_DATA_DIR"] = str(self.data_dir)
        if self.database_url:
            env["SHADE_TABLE_DATABASE_URL"] = self.database_url
        for key, value in self.settings.items():
            env[f"SHADE_TABLE_{key.upper()}"] = str(value)
        env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
        return env

    def start(self, timeout: float = 30.0) -> "LiveServer":
        self.data_dir.mkdir(parents=True, exist_ok=True)
        with open(self.log_path, "ab") as log:
            self.proc = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "uvicorn",
                    "server.serve:app_factory",
                    "--factory",
                    "--host",
                    self.host,
                    "--port",
                    str(self.port),
                    "--log-level",
                    "warning",
                    "--no-access-log",
                    "--timeout-graceful-shutdown",
                    "10",
                ],
                cwd=ROOT,
                env=self.env,
                stdout=log,
                stderr=subprocess.STDOUT,
                preexec_fn=_die_with_parent if sys.platform == "linux" else None,
            )
        deadline = time.monotonic() + timeout
        while True:
            if self.proc.poll() is not None:
                raise RuntimeError(f"the server exited ({self.proc.returncode}):\n{self.log()}")
            try:
                r = httpx.get(self.url + "api/health", timeout=5)
                if r.status_code == 200:
                    self.health = r.json()
                    return self
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"the server did not answer in {timeout} s:\n{self.log()}")
            time.sleep(0.1)

    def stop(self) -> None:
        if self.proc is None:
            return
        self.proc.terminate()
        try:
            self.proc.wait(20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(10)
        self.proc = None

    def restart(self) -> "LiveServer":
        self.stop()
        return self.start()

    def crash(self) -> "LiveServer":
        """SIGKILL the server (no shutdown, no flush), then start it again on the same data."""
        self.proc.kill()
        self.proc.wait(10)
        self.proc = None
        return self.start()

    def close(self) -> None:
        self.stop()

    def log(self) -> str:
        try:
            return self.log_path.read_text(errors="replace")[-8000:]
        except OSError:
            return ""

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def client(self, **kw) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=kw.pop("timeout", 120), **kw)

    @property
    def renders(self) -> bool:
        return bool(getattr(self, "health", {}).get("renderer"))

    def blob_names(self, kind: str) -> list[str]:
        """The blobs of one kind this server stores (``uploads``: sha256 names; ``meshes``:
        ``<id>.npz``), from its folder or from PostgreSQL, whichever it uses."""
        if self.health["blob_store"] != "database":  # as the server resolved its default
            return sorted(
                p.name
                for p in (self.data_dir / "blobs" / kind).glob("*/*")
                if p.is_file() and not p.name.startswith(".")
            )
        from sqlalchemy import create_engine, select

        from server.storage.db import BlobRow

        engine = create_engine(self.database_url)
        try:
            with engine.connect() as conn:
                return sorted(
                    conn.execute(select(BlobRow.key).where(BlobRow.kind == kind)).scalars()
                )
        finally:
            engine.dispose()


def reset_database(url: str) -> None:
    """Drop the service's tables so a PostgreSQL run starts empty."""
    from sqlalchemy import create_engine

    from server.storage.db import Base

    engine = create_engine(url)
    try:
        Base.metadata.drop_all(engine)
    finally:
        engine.dispose()


def _tmp(prefix: str) -> Path:
    return Path(tempfile.mkdtemp(prefix=prefix))


@pytest.fixture(scope="session")
def live_server(request):
    if os.environ.get(LIVE_ENV) == "postgres":
        yield request.getfixturevalue("pg_server")
        return
    server = LiveServer(_tmp("shade-table-live-")).start()
    try:
        yield server
    finally:
        server.close()
        if server.proc is None and os.environ.get("SHADE_TABLE_KEEP_LOG"):
            print(server.log())


@pytest.fixture(scope="module")
def render_client(live_server):
    """An HTTP client of the shared server, for tests that render: with no GL renderer there
    they skip (and fail under CI)."""
    if not live_server.renders:
        skip_or_fail(f"the server has no renderer: {live_server.health.get('gl')}")
    with live_server.client() as c:
        yield c


@pytest.fixture(scope="session")
def pg_url() -> str:
    url = os.environ.get(PG_ENV)
    if not url:
        skip_or_fail(f"{PG_ENV} is not set (postgresql+psycopg://... of a throwaway database)")
    return url


@pytest.fixture(scope="session")
def pg_server(pg_url):
    reset_database(pg_url)
    server = LiveServer(
        _tmp("shade-table-pg-"), database_url=pg_url, blob_store="database", node_name="pg"
    ).start()
    try:
        yield server
    finally:
        server.close()


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def any_server(request):
    """The library tests run against both databases."""
    if request.param == "sqlite":
        if os.environ.get(LIVE_ENV) == "postgres":
            pytest.skip(f"{LIVE_ENV}=postgres: live_server is the PostgreSQL one, run once")
        return request.getfixturevalue("live_server")
    return request.getfixturevalue("pg_server")


@pytest.fixture
def start_server(tmp_path):
    """``start_server(**settings)`` -> a fresh LiveServer, stopped after the test."""
    started = []

    def start(data_dir: Path | None = None, database_url: str | None = None, **settings):
        server = LiveServer(data_dir or tmp_path / f"data{len(started)}", database_url, **settings)
        started.append(server)
        return server.start()

    yield start
    for server in started:
        server.close()
