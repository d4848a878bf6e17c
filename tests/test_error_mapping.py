"""Domain errors become HTTP statuses in one table (server/errors.py), and each status a user
can meet is reached through real HTTP from the service that raises it."""

import inspect
import json
import socket
import time

import pytest

import renderer.errors as domain
from renderer.gl.worker import QueueFullError, RenderTimeoutError
from server.errors import STATUS, status_for
from server.meshes import BuiltinMeshError
from server.rendering import RendererUnavailable, ShuttingDown
from server.storage import Conflict, Forbidden, NotFound
from tests.procmem import vm_kib

MiB = 1024 * 1024
RAMP = {"stops": [{"position": 0, "color": "#000000"}, {"position": 0.5, "color": "#ffffff"}]}
OBJ = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"

# The documented status of every domain error, the server's subclasses included.
DOCUMENTED = {
    domain.ShadeTableError: 422,
    domain.RampError: 422,
    domain.FormatError: 422,
    domain.MeshError: 422,
    domain.UnsupportedFormatError: 415,
    domain.LimitError: 413,
    domain.NotFoundError: 404,
    domain.GoneError: 410,
    domain.ConflictError: 409,
    domain.ForbiddenError: 403,
    domain.UnauthorizedError: 401,
    domain.BusyError: 503,
    NotFound: 404,
    Forbidden: 403,
    Conflict: 409,
    BuiltinMeshError: 409,
    RendererUnavailable: 503,
    ShuttingDown: 503,
    QueueFullError: 503,
    RenderTimeoutError: 503,
}


def _instance(cls: type) -> domain.ShadeTableError:
    """An instance whatever the constructor's arguments (the stores' errors take their own)."""
    exc = cls.__new__(cls)
    domain.ShadeTableError.__init__(exc, "x")
    return exc


def test_every_renderer_error_is_documented():
    classes = {
        c
        for _, c in inspect.getmembers(domain, inspect.isclass)
        if issubclass(c, domain.ShadeTableError)
    }
    assert classes <= set(DOCUMENTED), classes - set(DOCUMENTED)
    assert set(STATUS) <= classes  # the table lists domain classes only


@pytest.mark.parametrize(
    "cls,status", DOCUMENTED.items(), ids=lambda v: getattr(v, "__name__", str(v))
)
def test_status_table(cls, status):
    assert status_for(_instance(cls)) == status


def test_most_derived_class_wins():
    class BusyAndLimit(domain.BusyError, domain.LimitError):
        pass

    class LimitAndBusy(domain.LimitError, domain.BusyError):
        pass

    assert status_for(_instance(BusyAndLimit)) == 503
    assert status_for(_instance(LimitAndBusy)) == 413


def _error(r, status: int) -> dict:
    assert r.status_code == status, f"{r.status_code}: {r.text}"
    err = r.json()["error"]
    assert set(err) == {"code", "message", "field"}
    return err


def test_library_errors_over_http(live_server):
    with live_server.client() as c:
        made = c.post("api/ramps", json=RAMP).json()
        rid, token = made["id"], made["edit_token"]
        err = _error(c.get("api/ramps/no-such-ramp"), 404)
        assert err == {
            "code": "not_found",
            "field": "id",
            "message": "no saved ramp with id 'no-such-ramp'",
        }
        err = _error(c.put(f"api/ramps/{rid}", json=RAMP, headers={"X-Edit-Token": "wrong"}), 403)
        assert (err["code"], err["field"]) == ("forbidden", "X-Edit-Token")
        assert rid in err["message"]
        ok = c.put(f"api/ramps/{rid}", json=RAMP, headers={"X-Edit-Token": token})
        assert ok.json()["version"] == 2
        stale = c.put(
            f"api/ramps/{rid}", json=RAMP, headers={"X-Edit-Token": token, "If-Match": '"1"'}
        )
        err = _error(stale, 409)
        assert (err["code"], err["field"]) == ("conflict", "If-Match")
        assert err["message"].startswith(f"saved ramp {rid!r} is at version 2, not 1")
        assert stale.headers["etag"] == '"2"'
        err = _error(c.delete(f"api/ramps/{rid}"), 403)
        assert err["field"] == "X-Edit-Token"
        err = _error(c.get("api/presets/no-such-preset"), 404)
        assert err == {
            "code": "not_found",
            "field": "preset_id",
            "message": "no preset named 'no-such-preset'",
        }


def test_mesh_errors_over_http(live_server):
    with live_server.client() as c:
        err = _error(c.get("api/meshes/feedface"), 404)
        assert err == {
            "code": "not_found",
            "field": "mesh",
            "message": "no mesh with id 'feedface'",
        }
        err = _error(c.delete("api/meshes/feedface"), 404)
        assert err["message"] == "no mesh with id 'feedface'"
        err = _error(c.delete("api/meshes/torus"), 409)
        assert err == {
            "code": "builtin",
            "field": "id",
            "message": "'torus' is a built-in mesh and can't be deleted",
        }
        err = _error(c.post("api/render", json={"mesh": "feedface"}), 404)
        assert (err["code"], err["field"]) == ("not_found", "mesh")


def test_lost_mesh_data_is_410_and_no_renderer_is_503(start_server):
    server = start_server(renderer=0)
    with server.client() as c:
        mesh = c.post("api/meshes", files={"file": ("lost.obj", OBJ)}).json()
        err = _error(c.post("api/render", json={"mesh": "cube"}), 503)
        assert err["code"] == "renderer_unavailable"
    stored = [p for p in (server.data_dir / "blobs").rglob(f"{mesh['id']}*") if p.is_file()]
    assert len(stored) == 2  # the upload and its arrays
    for path in stored:
        path.unlink()
    server.restart()  # the mesh was in the process's cache
    with server.client() as c:
        err = _error(c.post("api/render", json={"mesh": mesh["id"]}), 410)
        assert (err["code"], err["field"]) == ("gone", "mesh")
        r = c.post("api/render", json={"mesh": "cube"})
        assert r.status_code == 503 and r.headers["retry-after"] == "2"


# --- a keyed server refuses an unauthenticated upload before reading it -------------------

MULTIPART_HEAD = (
    b'--XyZ\r\nContent-Disposition: form-data; name="file"; '
    b'filename="big.obj"\r\nContent-Type: application/octet-stream\r\n\r\n'
)


def _read_status(s: socket.socket) -> tuple[int, bytes]:
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    length = next(
        (
            int(line.split(b":")[1])
            for line in head.split(b"\r\n")
            if line.lower().startswith(b"content-length:")
        ),
        0,
    )
    while len(body) < length and (chunk := s.recv(65536)):
        body += chunk
    return int(head.split()[1]), body


@pytest.fixture
def keyed_server(start_server):
    return start_server(api_key="s3cret", max_upload_bytes=128 * MiB)


def test_unauthenticated_upload_refused_before_its_body(keyed_server):
    """A 60 MiB upload declared, 64 KiB of it sent: the 401 comes without the rest."""
    with socket.create_connection((keyed_server.host, keyed_server.port), timeout=5) as s:
        s.sendall(
            b"POST /api/meshes HTTP/1.1\r\nHost: x\r\n"
            b"Content-Type: multipart/form-data; boundary=XyZ\r\n"
            b"Content-Length: %d\r\n\r\n"
            % (60 * MiB)
            + MULTIPART_HEAD
            + b"v 0 0 0\n" * (64 * 1024 // 8)
        )
        t0 = time.monotonic()
        status, body = _read_status(s)  # a server that waited for the body times out here
    assert status == 401 and time.monotonic() - t0 < 1
    assert json.loads(body)["error"] == {
        "code": "unauthorized",
        "field": "X-API-Key",
        "message": "this server needs an X-API-Key header for writes",
    }


def test_unauthenticated_60_mib_upload_costs_no_memory(keyed_server):
    big = b"v 0 0 0\n" * (60 * MiB // 8)
    before = vm_kib(keyed_server.proc.pid) * 1024
    with keyed_server.client() as c:
        t0 = time.monotonic()
        r = c.post("api/meshes", files={"file": ("big.obj", big)})
        elapsed = time.monotonic() - t0
        assert _error(r, 401)["field"] == "X-API-Key"
        grown = vm_kib(keyed_server.proc.pid) * 1024 - before
        assert grown < 16 * MiB, f"the server grew by {grown / MiB:.1f} MiB"
        assert elapsed < 5
        ok = c.post("api/meshes", files={"file": ("t.obj", OBJ)}, headers={"X-API-Key": "s3cret"})
        assert ok.status_code == 201, ok.text
