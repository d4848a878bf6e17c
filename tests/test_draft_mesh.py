"""Big meshes' drafts draw a simplified copy (renderer/mesh/draft.py; issue 12): about
DRAFT_TRIANGLES triangles that look like the mesh — its bands, its hard edges, its materials and
vertex colours — and the server makes it in the background and draws it only for drafts."""

import base64
import io
import os
import signal
import time
from pathlib import Path

import numpy as np
from PIL import Image

from bench.bench_http import ply_bytes
from renderer.mesh import Material, Mesh, builtins
from renderer.mesh.draft import draft_mesh, needs_draft
from renderer.ramp.model import Ramp
from renderer.render.params import DRAFT_ABOVE, DRAFT_MAX, DRAFT_TRIANGLES, RenderParams
from tests.conftest import skip_or_fail
from tests.fixtures_server import LiveServer
from tests.procmem import children, running

BANDS = Ramp.create([(0.0, (0.2, 0.2, 0.35)), (0.4, (0.7, 0.7, 0.8)), (0.8, (1.0, 1.0, 1.0))])


def big_sphere() -> Mesh:
    return builtins.sphere(300, 151)  # 89,700 triangles


def big_box(n: int = 92) -> Mesh:
    """A cube of 6 × n² × 2 triangles, each side its own vertices (hard edges)."""
    g = np.linspace(-1, 1, n + 1)
    u, v = (a.reshape(-1) for a in np.meshgrid(g, g, indexing="ij"))
    i = np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]
    quad = np.stack([i, i + n + 1, i + n + 2, i + 1], -1).reshape(-1, 4)
    grid = np.concatenate([quad[:, [0, 1, 2]], quad[:, [0, 2, 3]]])
    positions, normals, faces = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            p = np.zeros((len(u), 3))
            p[:, axis] = sign
            p[:, (axis + 1) % 3], p[:, (axis + 2) % 3] = u, v
            nrm = np.zeros_like(p)
            nrm[:, axis] = sign
            f = grid if sign > 0 else grid[:, ::-1]
            faces.append(f + sum(len(q) for q in positions))
            positions.append(p)
            normals.append(nrm)
    faces = np.concatenate(faces)
    return Mesh(
        np.concatenate(positions),
        np.concatenate(normals),
        None,
        None,
        faces,
        np.zeros(len(faces), np.uint16),
        [Material("box")],
    )


def test_only_big_untextured_meshes_get_a_copy():
    assert needs_draft(big_sphere())
    assert not needs_draft(builtins.sphere(64, 32))  # 4k triangles: drawn as it is
    huge = builtins.sphere(1500, 700)  # 2.1M: too costly to simplify, its drafts draw it
    assert huge.triangles > DRAFT_MAX and not needs_draft(huge)
    textured = big_sphere()
    textured.materials[0].texture = np.zeros((4, 4, 4), np.uint8)
    assert textured.uv is not None and not needs_draft(textured)  # uv would smear at seams
    assert DRAFT_ABOVE > DRAFT_TRIANGLES


def test_the_copy_has_about_the_target_count_and_draws_like_the_mesh(renderer):
    mesh = big_sphere()
    copy = draft_mesh(mesh)
    assert 0.8 * DRAFT_TRIANGLES <= copy.triangles <= 1.05 * DRAFT_TRIANGLES
    params = RenderParams.from_dict({"size": [160, 160], "quality": "draft"})
    full = renderer.render(mesh, "draft-test/sphere", BANDS.sample(), params).image
    drawn = renderer.render(copy, "draft-test/sphere-copy", BANDS.sample(), params).image
    # the same bands in the same places: only pixels along a band edge or the outline differ
    off = np.abs(full.astype(int) - drawn).max(axis=2) > 8
    assert off.mean() < 0.01, f"{off.mean():.2%} of the pixels differ"


def test_hard_edges_stay_hard():
    box = big_box()
    assert box.triangles > DRAFT_ABOVE
    copy = draft_mesh(box)
    assert copy.triangles < 0.7 * box.triangles
    # every normal of the copy is its side's: none is averaged across a cube edge
    assert np.allclose(np.abs(copy.normals).max(axis=1), 1.0, atol=1e-6)
    corners = copy.positions[copy.indices]
    axis = np.abs(copy.normals[copy.indices[:, 0]]).argmax(axis=1)
    on_side = np.abs(corners[np.arange(len(axis)), :, axis]) > 1 - 1e-5
    assert on_side.all()  # each triangle still lies on its side's plane


def test_materials_and_vertex_colours_carry_over():
    mesh = big_sphere()
    top = mesh.positions[:, 1] > 0
    colors = np.where(top[:, None], [1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0])
    faces_top = top[mesh.indices].all(axis=1)
    mesh = Mesh(
        mesh.positions,
        mesh.normals,
        None,
        colors,
        mesh.indices,
        np.where(faces_top, 0, 1).astype(np.uint16),
        [Material("north"), Material("south")],
    )
    copy = draft_mesh(mesh)
    share = np.bincount(copy.face_materials, minlength=2) / copy.triangles
    assert abs(share[0] - faces_top.mean()) < 0.05  # each material simplified on its own
    centre_y = copy.positions[copy.indices].mean(axis=1)[:, 1]
    north = copy.face_materials == 0
    assert (centre_y[north] > -0.02).all() and (centre_y[~north] < 0.02).all()
    red = copy.colors[:, 0] > 0.5
    assert (copy.positions[red, 1] > -0.02).all() and (copy.positions[~red, 1] < 0.02).all()


def test_the_server_draws_the_copy_for_drafts_once_it_is_made(render_client):
    r = render_client.post("api/meshes", files={"file": ("big.ply", ply_bytes(big_sphere()))})
    assert r.status_code in (200, 201), r.text
    body = {"mesh": r.json()["id"], "size": [96, 96]}
    json_accept = {"Accept": "application/json"}

    def render(**extra):
        r = render_client.post("api/render", json={**body, **extra}, headers=json_accept)
        assert r.status_code == 200, r.text
        return r.json()

    first = render(quality="draft")  # the copy is being made: this draft draws the mesh
    n = first["mesh"]["triangles"]
    assert first["triangles_drawn"] == n > DRAFT_ABOVE
    deadline = time.monotonic() + 60
    while (got := render(quality="draft"))["triangles_drawn"] == n:
        assert time.monotonic() < deadline, "no simplified copy after 60 s"
        time.sleep(0.2)
    assert 0.8 * DRAFT_TRIANGLES <= got["triangles_drawn"] <= 1.05 * DRAFT_TRIANGLES
    assert got["mesh"]["triangles"] == n  # the mesh is still described as it is
    assert render()["triangles_drawn"] == n  # a full frame always draws the mesh
    shown = np.asarray(Image.open(io.BytesIO(_image(got))).convert("RGB")).astype(int)
    mesh_draft = np.asarray(Image.open(io.BytesIO(_image(first))).convert("RGB"))
    assert (np.abs(shown - mesh_draft).max(axis=2) > 8).mean() < 0.02


def _image(response: dict) -> bytes:
    return base64.b64decode(response["image"])


def _upload_big(c) -> str:
    r = c.post("api/meshes", files={"file": ("big.ply", ply_bytes(big_sphere()))})
    assert r.status_code in (200, 201), r.text
    return r.json()["id"]


def _draft(c, mesh_id: str) -> dict:
    """A 64² draft of the mesh, its JSON answer."""
    r = c.post(
        "api/render",
        json={"mesh": mesh_id, "size": [64, 64], "quality": "draft"},
        headers={"Accept": "application/json"},
    )
    assert r.status_code == 200, r.text
    return r.json()


def _drafters(server_pid: int) -> list[int]:
    """The draft processes of a server: its multiprocessing children that have loaded the
    simplifier (its export processes are multiprocessing children too)."""

    def simplifies(pid: int) -> bool:
        try:
            return b"fast_simplification" in Path(f"/proc/{pid}/maps").read_bytes()
        except OSError:
            return False

    return [pid for pid in children(server_pid, b"multiprocessing.spawn") if simplifies(pid)]


def _wait_for(what: str, get, limit_s: float = 60.0):
    deadline = time.monotonic() + limit_s
    while not (got := get()):
        assert time.monotonic() < deadline, f"no {what} after {limit_s:g} s"
        time.sleep(0.05)
    return got


def test_a_draft_process_that_dies_costs_only_its_mesh_its_copy(tmp_path):
    """Killed while it simplifies (a crash in the simplifier, the OOM killer), the draft process
    takes no request with it: that mesh's drafts draw the mesh from then on (it is not tried
    again: it may be what kills it) and the next big mesh gets a new process and its copy."""
    server = LiveServer(tmp_path).start()
    try:
        if not server.renders:
            skip_or_fail(f"the server has no renderer: {server.health['gl']}")
        with server.client() as c:

            def draft(mesh_id: str) -> dict:
                return _draft(c, mesh_id)

            def upload(mesh: Mesh, name: str) -> str:
                r = c.post("api/meshes", files={"file": (name, ply_bytes(mesh))})
                assert r.status_code in (200, 201), r.text
                return r.json()["id"]

            doomed = upload(builtins.sphere(575, 288), "doomed.ply")  # 330k: seconds of work
            n = draft(doomed)["triangles_drawn"]
            [pid] = _wait_for("draft process", lambda: _drafters(server.proc.pid))
            os.kill(pid, signal.SIGKILL)
            time.sleep(1.0)
            for _ in range(20):  # never its copy (a retry would finish in ~3 s), every answer 200
                assert draft(doomed)["triangles_drawn"] == n
                time.sleep(0.2)
            other = upload(big_sphere(), "other.ply")
            m = draft(other)["triangles_drawn"]
            _wait_for("copy of the next mesh", lambda: draft(other)["triangles_drawn"] < m)
    finally:
        server.close()


def test_the_draft_process_dies_with_the_server(tmp_path):
    """The copies are made in a process beside the server's: a server killed outright (the
    OOM killer, kill -9) must not leave it running, holding the mesh and a core."""
    server = LiveServer(tmp_path).start()
    try:
        if not server.renders:
            skip_or_fail(f"the server has no renderer: {server.health['gl']}")
        with server.client() as c:
            r = c.post("api/render", json={"mesh": _upload_big(c), "size": [64, 64]})
            assert r.status_code == 200, r.text

        started = _wait_for("draft process", lambda: _drafters(server.proc.pid))
        os.kill(server.proc.pid, signal.SIGKILL)
        server.proc.wait(10)
        deadline = time.monotonic() + 10
        while any(running(pid) for pid in started):
            assert time.monotonic() < deadline, f"draft process {started} outlived its server"
            time.sleep(0.1)
    finally:
        server.close()


def test_a_copy_made_once_is_read_back_after_a_restart_and_goes_with_its_mesh(tmp_path):
    """After a restart the first draft frame reads the stored copy: no draft process is
    started (a simplification is seconds at 1M triangles) and the copy drawn is the one made
    before. A damaged stored copy is made again; deleting the mesh deletes its copy."""
    server = LiveServer(tmp_path).start()
    try:
        if not server.renders:
            skip_or_fail(f"the server has no renderer: {server.health['gl']}")

        def copy_drawn(c, limit_s: float = 60.0) -> dict:
            """The first draft answer that draws the copy (the first one asked starts it)."""
            return _wait_for(
                "copy",
                lambda: (d := _draft(c, mesh_id))["triangles_drawn"] < n and d,
                limit_s,
            )

        with server.client() as c:
            mesh_id = _upload_big(c)
            n = _draft(c, mesh_id)["triangles_drawn"]
            made = copy_drawn(c)
        [stored] = list((tmp_path / "blobs").rglob("*.draft-*.npz"))

        server.restart()
        with server.client() as c:
            again = copy_drawn(c, 10)
            assert again["triangles_drawn"] == made["triangles_drawn"]
            assert again["image"] == made["image"]
            assert _drafters(server.proc.pid) == [], "the copy was made again, not read"

        stored.write_bytes(b"not an npz")
        server.restart()
        with server.client() as c:
            copy_drawn(c)
            assert _drafters(server.proc.pid), "a damaged copy is made again"
            assert stored.read_bytes()[:2] == b"PK"  # and stored again (an npz is a zip)
            assert c.delete(f"api/meshes/{mesh_id}").status_code in (200, 204)
        assert not stored.exists()
    finally:
        server.close()
