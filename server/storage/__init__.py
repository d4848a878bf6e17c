"""Persistence: SQLAlchemy for metadata and saved ramps; blobs in a folder or in PostgreSQL."""

from server.storage.blobs import BlobNotFound, BlobStore, FolderBlobStore
from server.storage.db import make_engine
from server.storage.dbblobs import DatabaseBlobStore
from server.storage.errors import Conflict, Forbidden, NotFound
from server.storage.meshes import MeshRecord, MeshStore
from server.storage.ramps import RampStore, SavedRamp

__all__ = [
    "BlobNotFound",
    "BlobStore",
    "Conflict",
    "DatabaseBlobStore",
    "FolderBlobStore",
    "Forbidden",
    "MeshRecord",
    "MeshStore",
    "NotFound",
    "RampStore",
    "SavedRamp",
    "make_engine",
]
