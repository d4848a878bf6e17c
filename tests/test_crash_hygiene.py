"""Crash hygiene (issue 8, item 6): a server killed mid-upload leaves no temp file once it is
started again, a live server's in-flight temp files are never removed by another, and SQLite
commits are durable (WAL with synchronous=FULL)."""

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import numpy as np

from server.storage.blobs import _HOST, FolderBlobStore
from tests.procmem import children, running

MiB = 1024 * 1024


def _grid_obj(n: int) -> bytes:
    """An n×n vertex grid as OBJ text (2(n-1)² triangles): big enough that parsing it takes a
    while, so the upload's temp file is there long enough to be seen."""
    y, x = np.mgrid[0:n, 0:n].astype(np.float32) / n
    z = np.sin(x * 7) * np.cos(y * 5) * 0.1
    verts = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    i = np.arange(n * n).reshape(n, n)[:-1, :-1].ravel() + 1
    faces = np.concatenate([np.stack([i, i + 1, i + n], 1), np.stack([i + 1, i + n + 1, i + n], 1)])
    lines = [f"v {a:.5f} {b:.5f} {c:.5f}" for a, b, c in verts.tolist()]
    lines += [f"f {a} {b} {c}" for a, b, c in faces.tolist()]
    return ("\n".join(lines) + "\n").encode()


def _temp_files(blobs: Path) -> list[Path]:
    return [p for p in (blobs / "tmp").iterdir()] + list(blobs.glob("*/*/.tmp-*"))


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_a_kill_during_an_upload_leaves_no_temp_file_after_restart(start_server):
    server = start_server(max_upload_bytes=64 * MiB)
    blobs = server.data_dir / "blobs"
    data = _grid_obj(700)  # ~1M triangles, ~35 MB of OBJ text
    helpers = children(server.proc.pid)
    answers: list = []

    def upload():
        try:
            with server.client() as c:
                answers.append(c.post("api/meshes", files={"file": ("grid.obj", data)}))
        except httpx.HTTPError as e:  # the server dies under it
            answers.append(e)

    uploader = threading.Thread(target=upload)
    uploader.start()
    deadline = time.monotonic() + 60
    while not _temp_files(blobs):
        assert not answers, f"the upload finished before its temp file was seen: {answers}"
        assert time.monotonic() < deadline, "no temp file appeared during the upload"
        time.sleep(0.005)
    server.proc.kill()  # SIGKILL: no shutdown, no cleanup
    server.proc.wait(10)
    server.proc = None
    uploader.join(30)
    assert answers and isinstance(answers[0], httpx.HTTPError)  # never acknowledged
    left = _temp_files(blobs)
    assert left, "the kill left no temp file: the test proves nothing"
    deadline = time.monotonic() + 5
    while (alive := [pid for pid in helpers if running(pid)]) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not alive, "the render process outlived its server"
    server.start()
    assert _temp_files(blobs) == [], f"still there after restart: {left}"
    with server.client() as c:
        assert c.get("api/meshes").status_code == 200


def test_start_up_removes_only_temp_files_whose_process_is_gone(start_server, tmp_path):
    data_dir = tmp_path / "data"
    blobs = FolderBlobStore(data_dir / "blobs")
    dead, live = _dead_pid(), os.getpid()  # this test process stands in for a live server
    stale = [
        blobs.tmp / f".tmp-{_HOST}-{dead}-abc.glb",
        blobs.root / "meshes" / "ab" / f".tmp-{_HOST}-{dead}-def.npz",
        blobs.tmp / "tmpq1w2e3.obj",
    ]  # an unowned name, from before names carried a pid
    in_flight = [
        blobs.tmp / f".tmp-{_HOST}-{live}-ghi.stl",
        blobs.root / "meshes" / "cd" / f".tmp-{_HOST}-{live}-jkl.npz",
    ]
    for p in stale + in_flight:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"half-written")
    start_server(data_dir)
    assert [p for p in stale if p.exists()] == []
    assert all(p.exists() for p in in_flight)


def test_an_acknowledged_upload_is_in_place_with_no_temp_file(start_server):
    server = start_server()
    with server.client() as c:
        r = c.post("api/meshes", files={"file": ("grid.obj", _grid_obj(20))})
        assert r.status_code == 201, r.text
    blobs = server.data_dir / "blobs"
    assert _temp_files(blobs) == []
    assert len(list((blobs / "uploads").glob("*/*"))) == 1
    assert len(list((blobs / "meshes").glob("*/*.npz"))) == 1


def test_sqlite_commits_are_durable(tmp_path):
    from server.storage.db import make_engine

    engine = make_engine(f"sqlite:///{tmp_path / 'db.sqlite'}")
    try:
        with engine.connect() as conn:
            assert conn.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
            assert conn.exec_driver_sql("PRAGMA synchronous").scalar() == 2  # FULL
    finally:
        engine.dispose()
