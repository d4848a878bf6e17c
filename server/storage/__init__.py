"""Persistence: SQLAlchemy for metadata and saved ramps, a content-addressed blob folder."""

from server.storage.blobs import BlobStore
from server.storage.db import make_engine
from server.storage.errors import Conflict, Forbidden, NotFound
from server.storage.meshes import MeshRecord, MeshStore
from server.storage.ramps import RampStore, SavedRamp

__all__ = [
    "BlobStore",
    "Conflict",
    "Forbidden",
    "MeshRecord",
    "MeshStore",
    "NotFound",
    "RampStore",
    "SavedRamp",
    "make_engine",
]
