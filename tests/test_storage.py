"""The storage layer on its own: saved ramps, mesh records, blobs; SQLite and PostgreSQL."""

import os
import threading

import pytest

from server.storage import (
    Conflict,
    FolderBlobStore,
    Forbidden,
    MeshRecord,
    MeshStore,
    NotFound,
    RampStore,
    make_engine,
)
from server.storage.db import Base

DOC = {
    "version": 1,
    "name": "Lander two-tone",
    "interpolation": "constant",
    "color_space": "srgb",
    "width": 32,
    "stops": [{"position": 0.0, "color": "#66667f"}, {"position": 0.375, "color": "#ffffff"}],
}


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def engine(request, tmp_path):
    if request.param == "sqlite":
        eng = make_engine(f"sqlite:///{tmp_path / 'test.db'}")
    else:
        url = request.getfixturevalue("pg_url")
        eng = make_engine(url)
        Base.metadata.drop_all(eng)
        Base.metadata.create_all(eng)
    yield eng
    if request.param != "sqlite":
        Base.metadata.drop_all(eng)
    eng.dispose()


def test_create_get_update_delete(engine):
    store = RampStore(engine)
    saved, token = store.create(DOC)
    assert len(saved.id) >= 22 and len(token) >= 32
    assert store.get(saved.id).doc == DOC
    with pytest.raises(Forbidden):
        store.update(saved.id, "wrong", {**DOC, "name": "x"})
    with pytest.raises(Forbidden):
        store.update(saved.id, None, {**DOC, "name": "x"})
    updated = store.update(saved.id, token, {**DOC, "name": "renamed"})
    assert updated.version == 2 and updated.name == "renamed"
    with pytest.raises(Conflict) as info:
        store.update(saved.id, token, DOC, expected_version=1)
    assert info.value.current_version == 2
    assert store.update(saved.id, token, DOC, expected_version=2).version == 3
    with pytest.raises(Forbidden):
        store.delete(saved.id, "nope")
    store.delete(saved.id, token)
    with pytest.raises(NotFound):
        store.get(saved.id)
    with pytest.raises(NotFound):
        store.delete(saved.id, token)


def test_token_is_stored_hashed(engine):
    from sqlalchemy import text

    store = RampStore(engine)
    saved, token = store.create(DOC)
    with engine.connect() as conn:
        stored = conn.execute(
            text("SELECT edit_token_hash FROM ramps WHERE id = :i"), {"i": saved.id}
        ).scalar()
    assert token not in stored and len(stored) == 64


def test_ten_thousand_ids_are_unique(engine):
    """10 000 creates through the storage layer in batches (the HTTP tests add a few hundred
    more through the API on one keep-alive connection)."""
    store = RampStore(engine)
    ids, tokens = set(), set()
    for _ in range(10):
        for saved, token in store.create_many([DOC] * 1000):
            ids.add(saved.id)
            tokens.add(token)
    assert len(ids) == 10_000 and len(tokens) == 10_000
    assert store.list(limit=1)[1] == 10_000


def test_list_newest_first_and_search(engine):
    store = RampStore(engine)
    made = [
        store.create({**DOC, "name": name})[0]
        for name in ("Gooch warm", "bands 3", "gooch cool", "100%_done")
    ]
    items, total = store.list()
    assert [s.id for s in items] == [s.id for s in reversed(made)] and total == 4
    items, total = store.list(q="GOOCH")
    assert {s.name for s in items} == {"Gooch warm", "gooch cool"} and total == 2
    assert [s.name for s in store.list(q="%_")[0]] == ["100%_done"]  # wildcards are literal
    page, total = store.list(limit=2, offset=2)
    assert [s.id for s in page] == [made[1].id, made[0].id] and total == 4


def test_concurrent_updates_all_land(engine):
    """Every PUT is one atomic statement: N concurrent updates give version 1 + N and the
    document of one of them, never a mix or a lost write."""
    store = RampStore(engine)
    saved, token = store.create(DOC)
    n = 16
    errors = []

    def put(i):
        try:
            store.update(saved.id, token, {**DOC, "name": f"writer {i}", "width": 2 + i})
        except Exception as e:  # pragma: no cover - the assertion below reports it
            errors.append(e)

    threads = [threading.Thread(target=put, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    final = store.get(saved.id)
    assert final.version == 1 + n
    i = int(final.name.split()[1])
    assert final.doc["width"] == 2 + i


def test_mesh_records(engine):
    store = MeshStore(engine)
    rec = MeshRecord(
        id="ab" * 16,
        sha256="ab" * 32,
        name="cube",
        filename="cube.obj",
        format="obj",
        size_bytes=10,
        content_hash="h",
        stats={"triangles": 12},
        created_at=None,
    )
    got, created = store.add(rec)
    assert created and got.stats == {"triangles": 12}
    again, created = store.add(rec)
    assert not created and again.id == rec.id
    assert [r.id for r in store.list()] == [rec.id]
    store.delete(rec.id)
    with pytest.raises(NotFound):
        store.get(rec.id)


def test_blob_writes_are_atomic(tmp_path):
    blobs = FolderBlobStore(tmp_path / "blobs")

    def boom(path):
        path.write_bytes(b"half")
        raise RuntimeError("crash mid-write")

    with pytest.raises(RuntimeError):
        blobs.write_with("meshes", "abcd", ".npz", boom)
    assert not blobs.exists("meshes", "abcd", ".npz")
    assert not [p for p in (tmp_path / "blobs" / "meshes").rglob("*") if p.is_file()]
    dest = blobs.write_with("meshes", "abcd", ".npz", lambda p: p.write_bytes(b"whole"))
    assert dest.read_bytes() == b"whole"
    with blobs.temp_file() as tmp:
        tmp.write(b"upload")
    blobs.adopt(tmp.name, "uploads", "ffff")
    assert blobs.path("uploads", "ffff").read_bytes() == b"upload"
    assert not os.path.exists(tmp.name)
    with pytest.raises(ValueError):
        blobs.path("uploads", "../etc")


@pytest.mark.parametrize(
    "env, blob_store",
    [
        ({}, "folder"),  # SQLite: one machine, one folder
        ({"SHADE_TABLE_DATABASE_URL": "sqlite:////tmp/x.db"}, "folder"),
        ({"SHADE_TABLE_DATABASE_URL": "postgresql+psycopg://u@db/shade"}, "database"),
        ({"SHADE_TABLE_DATABASE_URL": "postgresql://u@db/shade"}, "database"),
        (  # an explicit setting wins
            {
                "SHADE_TABLE_DATABASE_URL": "postgresql+psycopg://u@db/s",
                "SHADE_TABLE_BLOB_STORE": "folder",
            },
            "folder",
        ),
    ],
)
def test_the_blob_store_defaults_to_one_every_server_on_the_database_shares(
    monkeypatch, tmp_path, env, blob_store
):
    """Servers sharing a PostgreSQL must share the uploads too, so that is the default there
    (with a folder each, server B answered 410 for an upload made on A)."""
    from server.settings import Settings

    monkeypatch.setenv("SHADE_TABLE_DATA_DIR", str(tmp_path))
    for key in ("SHADE_TABLE_DATABASE_URL", "SHADE_TABLE_BLOB_STORE"):
        monkeypatch.delenv(key, raising=False)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    assert Settings().blob_store == blob_store


def test_the_missing_blob_message_names_the_setting():
    from server.storage.blobs import missing_blob_hint

    assert "SHADE_TABLE_BLOB_STORE=database" in missing_blob_hint("folder", True)
    assert missing_blob_hint("folder", False) == (
        "it is gone from this server's blob store (SHADE_TABLE_BLOB_STORE=folder): upload it again"
    )
    assert missing_blob_hint("database", True) == (
        "it is gone from this server's blob store (SHADE_TABLE_BLOB_STORE=database): upload it "
        "again"
    )
