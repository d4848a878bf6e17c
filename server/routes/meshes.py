"""Meshes: built-ins and uploads (content-addressed; the same bytes give the same id)."""

from typing import Annotated

from fastapi import APIRouter, File, Path, UploadFile, status
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, Response

from server.deps import KeyBeforeBodyRoute, MeshServiceDep, WriteAccess
from server.jsonbody import JSONRoute
from server.schemas import MeshList, MeshOut


class UploadRoute(KeyBeforeBodyRoute, JSONRoute):
    """The API key before the body; the form read capped (jsonbody.FORM_LIMITS)."""


router = APIRouter(prefix="/api/meshes", tags=["meshes"], route_class=UploadRoute)

MeshId = Annotated[str, Path(description="a built-in name or an upload's id", max_length=64)]
UPLOAD_DOC = (
    "Multipart ``file``: OBJ (+MTL and textures in a .zip), glTF/GLB, STL, PLY, OFF. "
    "201 with the mesh record; uploading bytes that are already stored answers 200 with the "
    "same record. Over the size limit: 413, sent as soon as the limit is passed."
)


@router.post(
    "",
    status_code=status.HTTP_201_CREATED,
    response_model=MeshOut,
    dependencies=[WriteAccess],
    summary="Upload a mesh",
    description=UPLOAD_DOC,
    responses={200: {"model": MeshOut, "description": "already stored"}},
)
async def upload_mesh(
    file: Annotated[
        UploadFile, File(description="the mesh file (or a .zip of OBJ+MTL+textures, or glTF+bin)")
    ],
    meshes: MeshServiceDep,
) -> JSONResponse:
    filename = file.filename or "upload"
    info, created = await run_in_threadpool(meshes.ingest, file.file, filename)
    return JSONResponse(
        info.to_dict(),
        status_code=201 if created else 200,
        headers={"Location": f"/api/meshes/{info.id}"},
    )


@router.get("", response_model=MeshList, summary="Built-in meshes, then uploads (newest first)")
async def list_meshes(meshes: MeshServiceDep) -> dict:
    infos = await run_in_threadpool(meshes.list)
    return {"items": [i.to_dict() for i in infos]}


@router.get("/{mesh_id}", response_model=MeshOut, summary="One mesh's record")
async def get_mesh(mesh_id: MeshId, meshes: MeshServiceDep) -> dict:
    return (await run_in_threadpool(meshes.info, mesh_id)).to_dict()


@router.delete(
    "/{mesh_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    dependencies=[WriteAccess],
    summary="Delete an upload (built-ins: 409)",
)
async def delete_mesh(mesh_id: MeshId, meshes: MeshServiceDep) -> Response:
    await run_in_threadpool(meshes.delete, mesh_id)
    return Response(status_code=204)
