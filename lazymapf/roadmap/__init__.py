"""Per-robot roadmaps: SparseSampling vertices, radius connection, self-collision
checked edges, stored as CSR arrays in a verified on-disk cache."""

from .build import build_roadmap, connect
from .cache import cache_path, default_cache_dir, get_roadmap
from .graph import QueryGraph, Roadmap
from .params import RoadmapParams
from .sampling import sparse_sampling
from .storage import RoadmapFileError, load_roadmap, save_roadmap

__all__ = [
    "Roadmap", "QueryGraph", "RoadmapParams", "build_roadmap", "connect", "sparse_sampling",
    "save_roadmap", "load_roadmap", "RoadmapFileError", "get_roadmap", "cache_path",
    "default_cache_dir",
]
