"""The saved-ramp library through real HTTP, on SQLite and (``postgres``) PostgreSQL."""

import threading

import httpx
import pytest

DOC = {
    "name": "Lander two-tone",
    "stops": [{"position": 0.0, "color": "#66667f"}, {"position": 0.375, "color": "#ffffff"}],
}


def test_create_read_update_delete(any_server):
    with any_server.client() as c:
        r = c.post("api/ramps", json=DOC)
        assert r.status_code == 201, r.text
        made = r.json()
        rid, token = made["id"], made["edit_token"]
        assert len(rid) >= 22 and len(token) >= 32 and made["version"] == 1
        assert r.headers["location"].endswith(f"/api/ramps/{rid}")
        got = c.get(f"api/ramps/{rid}")
        assert got.status_code == 200 and "edit_token" not in got.json()
        assert got.json()["ramp"]["stops"] == DOC["stops"]
        assert got.headers["etag"] == '"1"'

        new = {**DOC, "name": "renamed", "width": 16}
        assert c.put(f"api/ramps/{rid}", json=new).status_code == 403
        r = c.put(f"api/ramps/{rid}", json=new, headers={"X-Edit-Token": "wrong"})
        assert r.status_code == 403 and r.json()["error"]["field"] == "X-Edit-Token"
        r = c.put(f"api/ramps/{rid}", json=new, headers={"X-Edit-Token": token})
        assert r.status_code == 200 and r.json()["version"] == 2
        assert c.get(f"api/ramps/{rid}").json()["ramp"]["width"] == 16

        # If-Match: an edit based on version 1 is refused now that the ramp is at 2.
        r = c.put(f"api/ramps/{rid}", json=DOC, headers={"X-Edit-Token": token, "If-Match": '"1"'})
        assert r.status_code == 409 and r.headers["etag"] == '"2"'
        r = c.put(f"api/ramps/{rid}", json=DOC, headers={"X-Edit-Token": token, "If-Match": '"2"'})
        assert r.status_code == 200 and r.json()["version"] == 3

        bad = c.put(f"api/ramps/{rid}", json={**DOC, "width": 1}, headers={"X-Edit-Token": token})
        assert bad.status_code in (413, 422) and bad.json()["error"]["field"] == "width"

        assert c.delete(f"api/ramps/{rid}").status_code == 403
        assert c.delete(f"api/ramps/{rid}", headers={"X-Edit-Token": "x"}).status_code == 403
        assert c.delete(f"api/ramps/{rid}", headers={"X-Edit-Token": token}).status_code == 204
        assert c.get(f"api/ramps/{rid}").status_code == 404
        r = c.put(f"api/ramps/{rid}", json=DOC, headers={"X-Edit-Token": token})
        assert r.status_code == 404 and r.json()["error"]["code"] == "not_found"


def test_texture_by_url(any_server):
    with any_server.client() as c:
        rid = c.post("api/ramps", json=DOC).json()["id"]
        for ext in (
            "png",
            "json",
            "shd",
            "ggr",
            "tres",
            "bin",
            "npy",
            "css",
            "glsl",
            "hlsl",
            "h",
            "three.png",
            "png16",
        ):
            r = c.get(f"api/ramps/{rid}/texture.{ext}")
            assert r.status_code == 200, f"{ext}: {r.text}"
            assert "lander-two-tone." in r.headers["content-disposition"]
        assert c.get(f"api/ramps/{rid}/texture.png").headers["content-type"] == "image/png"
        assert c.get(f"api/ramps/{rid}/texture.bmp").status_code == 415
        assert c.get("api/ramps/nope/texture.png").status_code == 404


def test_list_search_and_page(any_server):
    tag = "zq" + str(id(any_server))[-6:]
    with any_server.client() as c:
        ids = [
            c.post("api/ramps", json={**DOC, "name": f"{tag} {i}"}).json()["id"] for i in range(5)
        ]
        page = c.get("api/ramps", params={"q": tag.upper(), "limit": 3}).json()
        assert page["total"] == 5 and [i["id"] for i in page["items"]] == ids[::-1][:3]
        page2 = c.get("api/ramps", params={"q": tag, "limit": 3, "offset": 3}).json()
        assert [i["id"] for i in page2["items"]] == ids[::-1][3:]
        assert c.get("api/ramps", params={"limit": 0}).status_code == 422


def test_hundreds_of_creates_over_http_unique(any_server):
    """300 creates on one keep-alive connection (10 000 more go through the storage layer in
    test_storage.py)."""
    with any_server.client() as c:
        ids = {c.post("api/ramps", json=DOC).json()["id"] for _ in range(300)}
    assert len(ids) == 300


def test_concurrent_updates_lose_nothing(any_server):
    with any_server.client() as c:
        made = c.post("api/ramps", json=DOC).json()
    rid, token = made["id"], made["edit_token"]
    n, results = 12, []

    def put(i):
        with httpx.Client(base_url=any_server.url, timeout=60) as c:
            r = c.put(
                f"api/ramps/{rid}",
                json={**DOC, "name": f"w{i}", "width": 2 + i},
                headers={"X-Edit-Token": token},
            )
            results.append(r.status_code)

    threads = [threading.Thread(target=put, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == [200] * n
    with any_server.client() as c:
        final = c.get(f"api/ramps/{rid}").json()
    assert final["version"] == 1 + n
    assert final["ramp"]["width"] == 2 + int(final["name"][1:])


def test_survives_restart(any_server):
    with any_server.client() as c:
        made = c.post("api/ramps", json={**DOC, "name": "keep me"}).json()
    any_server.restart()
    with any_server.client() as c:
        got = c.get(f"api/ramps/{made['id']}")
        assert got.status_code == 200 and got.json()["name"] == "keep me"
        r = c.put(f"api/ramps/{made['id']}", json=DOC, headers={"X-Edit-Token": made["edit_token"]})
        assert r.status_code == 200


def test_every_acknowledged_write_survives_a_crash(any_server):
    """What the server answered 201/200 for is on disk: SIGKILL right after, nothing lost."""
    with any_server.client() as c:
        made = [c.post("api/ramps", json={**DOC, "name": f"crash {i}"}).json() for i in range(20)]
        edited = c.put(
            f"api/ramps/{made[0]['id']}",
            json={**DOC, "name": "edited", "width": 64},
            headers={"X-Edit-Token": made[0]["edit_token"]},
        )
        assert edited.status_code == 200
    any_server.crash()
    with any_server.client() as c:
        names = [c.get(f"api/ramps/{m['id']}").json()["name"] for m in made]
        assert names == ["edited"] + [f"crash {i}" for i in range(1, 20)]
        assert c.get(f"api/ramps/{made[0]['id']}").json()["ramp"]["width"] == 64


def test_api_key_for_writes(start_server):
    server = start_server(api_key="s3cret")
    with server.client() as c:
        r = c.post("api/ramps", json=DOC)
        assert r.status_code == 401 and r.json()["error"]["field"] == "X-API-Key"
        r = c.post("api/ramps", json=DOC, headers={"X-API-Key": "s3cret"})
        assert r.status_code == 201
        assert c.get(f"api/ramps/{r.json()['id']}").status_code == 200  # reads stay open
        assert c.post("api/meshes", files={"file": ("a.obj", b"v 0 0 0")}).status_code == 401
        assert c.get("api/health").json()["writes_need_api_key"] is True


@pytest.mark.parametrize(
    "body",
    [
        {"stops": "x"},
        {"stops": [{"position": 2, "color": "#ffffff"}]},
        {"stops": [{"position": 0, "color": "red"}]},
        {"stops": [{"position": 0, "color": "#ffffff"}], "interpolation": "wobbly"},
        {"stops": [{"position": 0, "color": "#ffffff"}], "bogus": 1},
    ],
)
def test_create_refuses_bad_documents(live_server, body):
    with live_server.client() as c:
        r = c.post("api/ramps", json=body)
        assert r.status_code == 422 and r.json()["error"]["field"]
