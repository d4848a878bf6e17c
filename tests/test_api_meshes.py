"""Mesh upload, listing and deletion through real HTTP; upload limits cut off early."""

import io
import json
import socket
import time
import zipfile

import pytest

from tests.conftest import corpus_files
from tests.fixtures_server import TEST_UPLOAD_LIMIT

OBJ = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"

CORPUS_PAIRS = {  # a glTF and the .bin it references go up together, as a zip
    "IndexOutOfRange.gltf": "IndexOutOfRange.bin",
    "integer-out-of-bounds.gltf": "simpleTriangle.bin",
}


def _zip(files: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, data in files.items():
            z.writestr(name, data)
    return buf.getvalue()


def test_upload_is_content_addressed(any_server):
    with any_server.client() as c:
        r = c.post("api/meshes", files={"file": ("tetra.obj", OBJ, "model/obj")})
        assert r.status_code in (200, 201), r.text
        body = r.json()
        assert set(body) >= {
            "id",
            "name",
            "format",
            "triangles",
            "vertices",
            "bounds",
            "materials",
            "warnings",
        }
        assert body["triangles"] == 4 and body["format"] == "obj"
        assert r.headers["location"].endswith(body["id"])
        again = c.post("api/meshes", files={"file": ("other-name.obj", OBJ)})
        assert again.status_code == 200 and again.json()["id"] == body["id"]
        ids = [m["id"] for m in c.get("api/meshes").json()["items"]]
        assert ids.count(body["id"]) == 1 and "sphere" in ids and "torus" in ids
        assert c.get(f"api/meshes/{body['id']}").json()["triangles"] == 4
        # stored once: one raw blob (in the folder or in PostgreSQL)
        uploads = any_server.blob_names("uploads")
        assert sum(1 for name in uploads if name.startswith(body["id"])) == 1


def test_delete(any_server):
    with any_server.client() as c:
        obj = OBJ + b"# delete me\n"
        mesh = c.post("api/meshes", files={"file": ("d.obj", obj)}).json()
        assert c.delete(f"api/meshes/{mesh['id']}").status_code == 204
        r = c.get(f"api/meshes/{mesh['id']}")
        assert r.status_code == 404 and r.json()["error"]["code"] == "not_found"
        assert c.delete(f"api/meshes/{mesh['id']}").status_code == 404
        r = c.delete("api/meshes/sphere")
        assert r.status_code == 409 and r.json()["error"]["code"] == "builtin"


def test_builtin_records(live_server):
    with live_server.client() as c:
        r = c.get("api/meshes/torus")
        assert r.status_code == 200 and r.json()["builtin"] is True
        assert r.json()["triangles"] > 100


def test_unknown_mesh_404(live_server):
    with live_server.client() as c:
        r = c.get("api/meshes/0123456789abcdef0123456789abcdef")
        assert r.status_code == 404
        assert r.json()["error"] == {
            "code": "not_found",
            "field": "mesh",
            "message": "no mesh with id '0123456789abcdef0123456789abcdef'",
        }


def test_corpus_ok_files_upload(any_server, corpus):
    with any_server.client() as c:
        for path in corpus_files(corpus / "ok"):
            r = c.post("api/meshes", files={"file": (path.name, path.read_bytes())})
            assert r.status_code in (200, 201), f"{path.name}: {r.text}"
            assert r.json()["triangles"] > 0


@pytest.mark.parametrize(
    "name",
    [
        "BoxWithInfinites.glb",
        "IndexOutOfRange.gltf",
        "IndexOutOfRange.bin",
        "OutOfMemory.off",
        "empty.ply",
        "integer-out-of-bounds.gltf",
        "malformed.obj",
        "simpleTriangle.bin",
    ],
)
def test_corpus_bad_files_refused(live_server, corpus, name):
    data = (corpus / "bad" / name).read_bytes()
    uploads = [(name, data)]
    if name in CORPUS_PAIRS:
        other = CORPUS_PAIRS[name]
        uploads.append(
            (
                name.rsplit(".", 1)[0] + ".zip",
                _zip({name: data, other: (corpus / "bad" / other).read_bytes()}),
            )
        )
    with live_server.client() as c:
        for filename, payload in uploads:
            r = c.post("api/meshes", files={"file": (filename, payload)})
            assert 400 <= r.status_code < 500, f"{filename}: {r.status_code} {r.text}"
            err = r.json()["error"]
            assert err["message"] and err["code"] != "internal_error"
        assert c.get("api/health").json()["status"] == "ok"


def test_empty_and_missing_file(live_server):
    with live_server.client() as c:
        r = c.post("api/meshes", files={"file": ("x.obj", b"")})
        assert r.status_code == 422 and r.json()["error"]["field"] == "file"
        r = c.post("api/meshes", data={"not_file": "1"})
        assert r.status_code == 422 and r.json()["error"]["field"] == "file"
        r = c.post("api/meshes", files={"file": ("x.xyz", b"abc")})
        assert r.status_code == 415, r.text


# --- size limits: 413 before the body is sent --------------------------------------------


def _connect(server) -> socket.socket:
    s = socket.create_connection((server.host, server.port), timeout=10)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 256 * 1024)
    return s


def _read_response(s: socket.socket, timeout: float = 10.0) -> tuple[int, dict, bytes]:
    s.settimeout(timeout)
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
    head, _, rest = data.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    status = int(lines[0].split()[1])
    headers = {k.lower(): v.strip() for k, v in (ln.split(":", 1) for ln in lines[1:])}
    length = int(headers.get("content-length", "0"))
    while len(rest) < length:
        chunk = s.recv(65536)
        if not chunk:
            break
        rest += chunk
    return status, headers, rest


MULTIPART_HEAD = (
    b'--XyZ\r\nContent-Disposition: form-data; name="file"; '
    b'filename="big.obj"\r\nContent-Type: application/octet-stream\r\n\r\n'
)


def test_declared_oversize_refused_before_the_body(live_server):
    """Content-Length over the limit: 413 at once, having sent 1 KiB of a 'GiB' body."""
    with _connect(live_server) as s:
        s.sendall(
            b"POST /api/meshes HTTP/1.1\r\nHost: x\r\n"
            b"Content-Type: multipart/form-data; boundary=XyZ\r\n"
            b"Content-Length: 1073741824\r\n\r\n" + MULTIPART_HEAD + b"v 0 0 0\n" * 100
        )
        t0 = time.monotonic()
        status, _, body = _read_response(s)
    assert status == 413 and time.monotonic() - t0 < 5
    assert json.loads(body)["error"]["code"] == "too_large"


def test_chunked_oversize_cut_off_while_streaming(live_server):
    """No Content-Length (chunked): the server counts and answers 413 just past the limit,
    while the client still holds the rest of its body."""
    chunk = b"v 0 0 0\n" * (64 * 1024 // 8)
    sent = 0
    with _connect(live_server) as s:
        s.sendall(
            b"POST /api/meshes HTTP/1.1\r\nHost: x\r\n"
            b"Content-Type: multipart/form-data; boundary=XyZ\r\n"
            b"Transfer-Encoding: chunked\r\n\r\n"
        )
        s.sendall(b"%x\r\n%s\r\n" % (len(MULTIPART_HEAD), MULTIPART_HEAD))
        while sent <= TEST_UPLOAD_LIMIT + len(chunk):
            s.sendall(b"%x\r\n%s\r\n" % (len(chunk), chunk))
            sent += len(chunk)
        # The terminating chunk is never sent: the body is never complete.
        status, _, body = _read_response(s)
    assert status == 413
    assert json.loads(body)["error"]["field"] == "file"
    assert sent < 2 * TEST_UPLOAD_LIMIT
    with live_server.client() as c:
        assert c.get("api/health").status_code == 200


def test_slow_honest_upload_over_limit(live_server):
    """A client that declares nothing and trickles: cut off once past the limit, well before
    the 3× limit it meant to send."""
    import httpx

    total = 3 * TEST_UPLOAD_LIMIT
    piece = b"#" * (256 * 1024)
    state = {"sent": 0}

    def body():
        yield MULTIPART_HEAD
        while state["sent"] < total:
            state["sent"] += len(piece)
            yield piece
            time.sleep(0.002)

    with live_server.client() as c:
        try:
            r = c.post(
                "api/meshes",
                content=body(),
                headers={"Content-Type": "multipart/form-data; boundary=XyZ"},
            )
            assert r.status_code == 413
        except httpx.TransportError:
            pass  # the server closed the connection after its 413: also a cut-off
    assert state["sent"] < total


def test_upload_limit_is_configurable(start_server):
    server = start_server(max_upload_bytes=4096)
    with server.client() as c:
        r = c.post("api/meshes", files={"file": ("t.obj", OBJ * 200)})
        assert r.status_code == 413 and r.json()["error"]["code"] == "too_large"
        r = c.post("api/meshes", files={"file": ("t.obj", OBJ)})
        assert r.status_code == 201


def test_restart_keeps_meshes_without_reparsing(start_server):
    server = start_server()
    with server.client() as c:
        mesh = c.post("api/meshes", files={"file": ("t.obj", OBJ)}).json()
    npz = list((server.data_dir / "blobs" / "meshes").rglob("*.npz"))
    assert len(npz) == 1
    server.restart()
    with server.client() as c:
        assert c.get(f"api/meshes/{mesh['id']}").json()["triangles"] == 4
