"""The server's in-memory meshes (server/meshes.py MeshLRU): bounded by count and by bytes,
so a few big uploads can't hold the server's memory however many are asked for."""

from renderer.mesh import builtins
from server.meshes import MeshLRU
from tests.conftest import skip_or_fail
from tests.fixtures_server import LiveServer


def test_the_least_recently_used_go_first_when_the_bytes_run_out():
    torus, knot, sphere = builtins.torus(), builtins.knot(), builtins.sphere(48, 24)
    assert sphere.nbytes < knot.nbytes
    lru = MeshLRU(capacity=10, max_bytes=torus.nbytes + knot.nbytes)
    lru.put("torus", torus)
    lru.put("knot", knot)
    assert lru.nbytes == torus.nbytes + knot.nbytes
    assert lru.get("torus") is torus  # now the most recently used
    lru.put("sphere", sphere)
    assert lru.get("knot") is None  # the least recently used went
    assert lru.get("torus") is torus and lru.get("sphere") is sphere
    assert lru.nbytes == torus.nbytes + sphere.nbytes
    lru.discard("sphere")
    assert lru.get("sphere") is None and lru.nbytes == torus.nbytes
    lru.put("torus", torus)  # put again: counted once
    assert lru.nbytes == torus.nbytes


def test_the_newest_is_kept_whatever_its_size_and_the_count_still_bounds():
    big = builtins.sphere(256, 128)
    lru = MeshLRU(capacity=10, max_bytes=1)
    lru.put("torus", builtins.torus())
    lru.put("big", big)
    assert lru.get("big") is big and lru.get("torus") is None
    assert lru.nbytes == big.nbytes
    two = MeshLRU(capacity=2, max_bytes=1 << 40)
    for name in ("a", "b", "c"):
        two.put(name, builtins.cube())
    assert two.get("a") is None and two.get("b") is not None and two.get("c") is not None


def test_a_server_whose_meshes_do_not_fit_reloads_them_and_draws_the_same(tmp_path):
    """With room for no mesh but the newest, alternating between two uploads reads each one
    back from its stored arrays every time: same pictures, every answer 200."""
    from bench.bench_http import ply_bytes

    server = LiveServer(tmp_path, mesh_cache_bytes=1).start()
    try:
        if not server.renders:
            skip_or_fail(f"the server has no renderer: {server.health['gl']}")
        with server.client() as c:
            ids = []
            for mesh in (builtins.torus(), builtins.knot()):
                r = c.post("api/meshes", files={"file": ("m.ply", ply_bytes(mesh))})
                assert r.status_code == 201, r.text
                ids.append(r.json()["id"])
            first = {}
            for i in range(4):
                mesh_id = ids[i % 2]
                r = c.post("api/render", json={"mesh": mesh_id, "size": [64, 64]})
                assert r.status_code == 200, r.text
                first.setdefault(mesh_id, r.content)
                assert r.content == first[mesh_id]
            assert first[ids[0]] != first[ids[1]]
    finally:
        server.close()
