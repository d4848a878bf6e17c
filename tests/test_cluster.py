"""Several servers, one PostgreSQL (issue 13): real server processes with their own data folders
sharing one database and the database blob store; a node killed mid-upload; a node drained by
SIGTERM during a burst of renders; readiness."""

import io
import itertools
import os
import signal
import subprocess
import sys
import threading
import time
import uuid

import httpx
import numpy as np
import pytest
from PIL import Image

from tests.conftest import skip_or_fail
from tests.fixtures_server import ROOT, LiveServer
from tests.procmem import tree

MiB = 1024 * 1024
RAMP = {
    "name": "cluster two-tone",
    "stops": [{"position": 0, "color": "#66667f"}, {"position": 0.375, "color": "#ffffff"}],
}
SMALL = {"size": [64, 64]}


def _obj(tag: str) -> bytes:
    """A tetrahedron whose bytes (so whose id) no other test shares."""
    return (
        f"# {tag}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    ).encode()


def _pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))


def _textured_glb(side: int = 2048) -> bytes:
    """A quad with a noise texture: ~12 MB that PNG can't shrink and that parses in a moment,
    so most of an upload's time is spent writing its blobs."""
    import trimesh

    noise = np.random.default_rng().integers(0, 256, (side, side, 3), dtype=np.uint8)
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    visual = trimesh.visual.TextureVisuals(uv=quad[:, :2], image=Image.fromarray(noise))
    mesh = trimesh.Trimesh(quad, [[0, 1, 2], [0, 2, 3]], visual=visual, process=False)
    return mesh.export(file_type="glb")


def _npz(server: LiveServer, mesh_id: str) -> list:
    return list((server.data_dir / "blobs" / "meshes").glob(f"*/{mesh_id}.npz"))


@pytest.fixture(scope="module")
def pair(pg_url, tmp_path_factory):
    """Servers "a" and "b": separate data folders, one PostgreSQL, blobs in the database (no
    SHADE_TABLE_BLOB_STORE: on PostgreSQL that is the default)."""
    servers = [
        LiveServer(
            tmp_path_factory.mktemp(f"node-{name}"),
            pg_url,
            node_name=name,
            max_upload_bytes=64 * MiB,
        )
        for name in "ab"
    ]
    try:
        for server in servers:
            server.start()
        if not all(s.renders for s in servers):
            skip_or_fail("no EGL renderer in the server processes")
        yield servers
    finally:
        for server in servers:
            server.close()


@pytest.mark.postgres
def test_what_one_server_stores_the_other_serves_and_a_delete_reaches_both(pair):
    a, b = pair
    with a.client() as ca, b.client() as cb:
        for c, name in ((ca, "a"), (cb, "b")):
            health = c.get("api/health").json()
            assert (health["node"], health["ready"], health["blob_store"]) == (
                name,
                True,
                "database",
            )
        r = ca.post("api/meshes", files={"file": ("tetra.obj", _obj(uuid.uuid4().hex))})
        assert r.status_code == 201, r.text
        mesh_id = r.json()["id"]
        assert mesh_id in [m["id"] for m in cb.get("api/meshes").json()["items"]]
        assert cb.get(f"api/meshes/{mesh_id}").json()["triangles"] == 4

        body = {"mesh": mesh_id, **SMALL}
        on_b = cb.post("api/render", json=body)
        assert on_b.status_code == 200, on_b.text
        assert np.array_equal(
            _pixels(on_b.content), _pixels(ca.post("api/render", json=body).content)
        )
        # B parsed nothing: its arrays came from the database into its own cache folder, and
        # neither server keeps the upload itself on disk.
        assert len(_npz(b, mesh_id)) == 1
        assert not [p for s in pair for p in (s.data_dir / "blobs" / "uploads").rglob("*")]

        saved = cb.post("api/ramps", json=RAMP)
        assert saved.status_code == 201, saved.text
        texture = f"api/ramps/{saved.json()['id']}/texture.png"
        from_a = ca.get(texture)
        assert from_a.status_code == 200 and from_a.content == cb.get(texture).content

        # B holds the mesh in memory, in its folder and on its GPU: the delete on A still
        # stops B's very next render.
        assert ca.delete(f"api/meshes/{mesh_id}").status_code == 204
        r = cb.post("api/render", json=body)
        assert r.status_code == 404, r.text
        assert r.json()["error"] == {
            "code": "not_found",
            "field": "mesh",
            "message": f"no mesh with id {mesh_id!r}",
        }
        assert _npz(b, mesh_id) == []
        assert cb.get(f"api/meshes/{mesh_id}").status_code == 404
        assert mesh_id not in [m["id"] for m in ca.get("api/meshes").json()["items"]]


@pytest.mark.postgres
def test_a_server_told_to_keep_its_own_folder_names_the_setting_it_lacks(pair, start_server):
    """Issue 19's default that failed: a server on the shared PostgreSQL with a folder store
    can't read an upload made through another. It says which setting shares them."""
    a = pair[0]
    c = start_server(database_url=a.database_url, blob_store="folder", node_name="c")
    with a.client() as ca, c.client() as cc:
        assert cc.get("api/health").json()["blob_store"] == "folder"
        r = ca.post("api/meshes", files={"file": ("tetra.obj", _obj(uuid.uuid4().hex))})
        assert r.status_code == 201, r.text
        mesh_id = r.json()["id"]
        r = cc.post("api/render", json={"mesh": mesh_id, **SMALL})
        assert r.status_code == 410, r.text
        assert r.json()["error"] == {
            "code": "gone",
            "field": "mesh",
            "message": f"the stored data of mesh {mesh_id!r} is missing: this server keeps "
            "uploads in its own folder (SHADE_TABLE_BLOB_STORE=folder), so it can't see those "
            "made through another server on the same database: run every server with "
            "SHADE_TABLE_BLOB_STORE=database (the default with PostgreSQL), then upload it "
            "again",
        }
        # the servers on the default still render it
        assert ca.post("api/render", json={"mesh": mesh_id, **SMALL}).status_code == 200


@pytest.mark.postgres
def test_a_draft_copy_one_server_made_is_read_by_the_other(pair):
    """A big mesh's simplified copy for drafts is stored with its arrays: server B draws the
    copy A made without making one itself (seconds of a core at 1M triangles)."""
    from tests.test_draft_mesh import _draft, _drafters, _upload_big, _wait_for

    a, b = pair
    with a.client() as ca, b.client() as cb:
        mesh_id = _upload_big(ca)

        def drawn(c) -> int:
            return _draft(c, mesh_id)["triangles_drawn"]

        n = drawn(ca)
        _wait_for("A's copy", lambda: drawn(ca) < n)
        drawn(cb)  # B starts reading it
        _wait_for("B's copy", lambda: drawn(cb) < n, 10)
        assert _drafters(b.proc.pid) == [], "B made the copy again"


@pytest.mark.postgres
def test_a_client_alternating_between_servers_drives_the_editors_flow(pair):
    """Every step of the editor's session on the other server from the step before."""
    clients = [s.client() for s in pair]
    nxt = itertools.cycle(clients).__next__
    try:

        def ok(r: httpx.Response, status: int = 200) -> httpx.Response:
            assert r.status_code == status, (r.request.method, r.request.url, r.text)
            return r

        assert ok(nxt().get("api/health")).json()["ready"]
        defaults = ok(nxt().get("api/render/defaults")).json()["request"]
        presets = ok(nxt().get("api/presets")).json()["presets"]
        assert "lander-two-tone" in [p["id"] for p in presets]
        assert "torus" in [m["id"] for m in ok(nxt().get("api/meshes")).json()["items"]]
        mesh = ok(
            nxt().post("api/meshes", files={"file": ("t.obj", _obj(uuid.uuid4().hex))}), 201
        ).json()
        assert mesh["id"] in [m["id"] for m in ok(nxt().get("api/meshes")).json()["items"]]
        view = {**defaults, "mesh": mesh["id"], **SMALL}
        shown = ok(nxt().post("api/render", json=view, headers={"Accept": "application/json"}))
        assert shown.json()["mesh"]["id"] == mesh["id"]
        assert len(ok(nxt().post("api/ramps/sample", json=RAMP)).json()["texels"]) > 0
        created = ok(nxt().post("api/ramps", json=RAMP), 201).json()
        ramp_id, token = created["id"], created["edit_token"]
        assert ok(nxt().get("api/ramps", params={"q": "cluster"})).json()["total"] >= 1
        current = ok(nxt().get(f"api/ramps/{ramp_id}"))
        edited = {
            **RAMP,
            "name": "cluster edited",
            "stops": [*RAMP["stops"], {"position": 0.8, "color": "#ffeedd"}],
        }
        updated = ok(
            nxt().put(
                f"api/ramps/{ramp_id}",
                json=edited,
                headers={"X-Edit-Token": token, "If-Match": current.headers["etag"]},
            )
        ).json()
        assert updated["version"] == 2
        assert ok(nxt().get(f"api/ramps/{ramp_id}")).json()["name"] == "cluster edited"
        ok(nxt().post("api/render", json={**view, "ramp_id": ramp_id}))
        texture = ok(nxt().get(f"api/ramps/{ramp_id}/texture.png"))
        assert texture.headers["content-type"] == "image/png"
        assert ok(nxt().get(f"api/ramps/{ramp_id}/texture.png")).content == texture.content
        assert ok(nxt().delete(f"api/meshes/{mesh['id']}"), 204)
        assert nxt().post("api/render", json=view).status_code == 404
    finally:
        for c in clients:
            c.close()


def _pg_sessions(conn, app: str, query_like: str = "%") -> int:
    """Sessions of one server (by application_name) busy with a statement or inside a
    transaction, whose latest statement is like ``query_like``."""
    return conn.execute(
        "SELECT count(*) FROM pg_stat_activity WHERE application_name = %s AND query LIKE %s "
        "AND state <> 'idle'",
        (app, query_like),
    ).fetchone()[0]


def _whole_blobs(conn, keys: tuple[str, ...]) -> list[str]:
    """The kinds of the blobs stored under ``keys``; each must hold all its bytes."""
    kinds = []
    for kind, key, size, chunks, stored, count in conn.execute(
        "SELECT b.kind, b.key, b.size, b.chunks, coalesce(sum(length(c.data)), 0), "
        "count(c.seq) FROM blobs b LEFT JOIN blob_chunks c USING (kind, key) "
        "WHERE b.key = ANY(%s) GROUP BY b.kind, b.key",
        (list(keys),),
    ):
        assert (stored, count) == (size, chunks), f"{kind}/{key} is partial"
        kinds.append(kind)
    return kinds


def _not_visible(server: LiveServer, mesh_id: str) -> None:
    with server.client() as c:
        assert c.get(f"api/meshes/{mesh_id}").status_code == 404
        assert mesh_id not in [m["id"] for m in c.get("api/meshes").json()["items"]]
        assert c.post("api/render", json={"mesh": mesh_id, **SMALL}).status_code == 404


@pytest.mark.postgres
def test_a_kill_mid_upload_leaves_no_partial_mesh_and_the_retry_completes(pair, pg_url):
    import hashlib

    import psycopg

    a, b = pair
    data = _textured_glb()
    sha = hashlib.sha256(data).hexdigest()
    mesh_id = sha[:32]
    keys = (sha, f"{mesh_id}.npz")
    answers: list = []

    def upload():
        try:
            with a.client() as c:
                answers.append(c.post("api/meshes", files={"file": ("big.glb", data)}))
        except httpx.HTTPError as e:  # the server dies under it
            answers.append(e)

    dsn = pg_url.replace("postgresql+psycopg://", "postgresql://")
    with psycopg.connect(dsn, autocommit=True) as pg:
        uploader = threading.Thread(target=upload)
        uploader.start()
        # Catch A inside a transaction that is writing blob chunks, the worst moment for a
        # reader: freeze it there (SIGSTOP, then make sure it had not just committed), look
        # from B, then kill it.
        deadline = time.monotonic() + 60
        while True:
            assert not answers, f"the upload finished before it was caught: {answers}"
            assert time.monotonic() < deadline, "A was never caught writing a blob"
            if _pg_sessions(pg, "shade-table a", "INSERT INTO blob_chunks%"):
                a.proc.send_signal(signal.SIGSTOP)
                time.sleep(0.05)  # its database session finishes the statement under way
                if _pg_sessions(pg, "shade-table a", "INSERT INTO blob_chunks%"):
                    break
                a.proc.send_signal(signal.SIGCONT)
            time.sleep(0.002)
        assert "uploads" not in _whole_blobs(pg, keys)
        _not_visible(b, mesh_id)
        a.proc.kill()
        a.proc.wait(10)
        a.proc = None
        uploader.join(30)
        assert answers and isinstance(answers[0], httpx.HTTPError)  # never acknowledged
        deadline = time.monotonic() + 10
        while _pg_sessions(pg, "shade-table a"):  # PostgreSQL rolls the dead one's work back
            assert time.monotonic() < deadline, "A's database session outlived it"
            time.sleep(0.05)
        # Whatever blob is there is whole; the upload (stored last) is not there at all.
        assert "uploads" not in _whole_blobs(pg, keys)
        assert (
            pg.execute("SELECT count(*) FROM meshes WHERE id = %s", (mesh_id,)).fetchone()[0] == 0
        )

    _not_visible(b, mesh_id)
    with b.client() as cb:
        retry = cb.post("api/meshes", files={"file": ("big.glb", data)})
        assert retry.status_code == 201, retry.text
        assert retry.json()["id"] == mesh_id
        assert cb.post("api/render", json={"mesh": mesh_id, **SMALL}).status_code == 200
    a.start()  # back, with no temp file left, rendering what B stored
    assert not list((a.data_dir / "blobs" / "tmp").iterdir())
    with a.client() as ca:
        assert ca.post("api/render", json={"mesh": mesh_id, **SMALL}).status_code == 200
        assert ca.delete(f"api/meshes/{mesh_id}").status_code == 204


SLOW = {"mesh": "knot", "size": [512, 512], "antialias": {"supersample": 2}}


def test_sigterm_finishes_accepted_renders_and_refuses_later_ones(start_server):
    server = start_server(node_name="drained")
    if not server.renders:
        skip_or_fail("no EGL renderer in the server process")
    processes = tree(server.proc.pid)
    burst, results = 6, {}

    def render(i: int) -> None:
        body = {**SLOW, "camera": {"yaw": 10 * i}}  # each its own G-buffer: a real render
        try:
            with server.client(timeout=60) as c:
                results[i] = c.post("api/render", json=body)
        except httpx.HTTPError as e:
            results[i] = e

    threads = [threading.Thread(target=render, args=(i,)) for i in range(burst)]
    for t in threads:
        t.start()
    with server.client(timeout=5) as c:
        deadline = time.monotonic() + 30
        while c.get("api/health").json()["renders_in_flight"] < burst:
            assert time.monotonic() < deadline, "the burst never got in"
            time.sleep(0.02)
        server.proc.send_signal(signal.SIGTERM)
        t0 = time.monotonic()
        deadline = t0 + 5
        while not (health := c.get("api/health").json())["draining"]:
            assert time.monotonic() < deadline, "SIGTERM did not start a drain"
            time.sleep(0.02)
        assert health["ready"] is False and health["renders_in_flight"] > 0
        assert c.get("api/health/ready").json()["error"]["code"] == "draining"
    refused = []
    for _ in range(3):
        t = time.monotonic()
        with server.client(timeout=5) as c:
            refused.append((c.post("api/render", json=SLOW), time.monotonic() - t))
    for r, seconds in refused:
        assert r.status_code == 503, r.text
        assert r.json()["error"]["code"] == "draining" and "drained" in r.json()["error"]["message"]
        assert r.headers["retry-after"] == "2" and r.headers["connection"] == "close"
        assert seconds < 1.0
    for t in threads:
        t.join(60)
    assert sorted(results) == list(range(burst))
    for i, r in results.items():
        assert isinstance(r, httpx.Response) and r.status_code == 200, (i, r)
        assert _pixels(r.content).shape == (512, 512, 4)
    server.proc.wait(30)
    exited_after = time.monotonic() - t0
    assert exited_after < 30, f"the server took {exited_after:.1f} s to exit"
    server.proc = None
    time.sleep(0.2)
    assert not [p for p in processes if os.path.exists(f"/proc/{p}")], "a process outlived it"
    assert "graceful shutdown exceeded" not in server.log()


def test_health_names_the_node_and_says_what_is_not_ready(start_server):
    server = start_server(renderer=0, node_name="no-gl")
    with server.client() as c:
        health = c.get("api/health").json()
        assert health["node"] == "no-gl" and health["pid"] == server.proc.pid
        assert health["ready"] is False
        assert health["checks"] == {"gl": False, "database": True, "accepting_renders": True}
        r = c.get("api/health/ready")
        assert r.status_code == 503 and r.headers["retry-after"] == "2"
        assert r.json()["error"] == {
            "code": "not_ready",
            "field": None,
            "message": "server no-gl is not ready: its GL render process is not running",
        }


def test_a_database_blob_store_without_postgresql_is_refused_in_words(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("SHADE_TABLE_")}
    env.update(SHADE_TABLE_BLOB_STORE="database", SHADE_TABLE_DATA_DIR=str(tmp_path))
    proc = subprocess.run(
        [sys.executable, "-m", "server.cli", "serve", "--port", "0"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "error: SHADE_TABLE_BLOB_STORE=database keeps blobs in PostgreSQL: set "
        "SHADE_TABLE_DATABASE_URL to a postgresql+psycopg://... URL, or use "
        "SHADE_TABLE_BLOB_STORE=folder"
    )
