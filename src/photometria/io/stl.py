"""STL files, read by trimesh (``process=False``), their triangles' corners welded where equal (docs/scene-format.md)."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from ..errors import PhotometriaError
from .mesh_data import check_vertices

__all__ = ["read_stl"]


def _trimesh_error(path: Path, ext: str, err: Exception) -> PhotometriaError:
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    detail = f"{type(err).__name__}: {text}" if text else type(err).__name__
    if isinstance(err, ImportError):
        # trimesh reaches for an optional text-encoding detector (charset_normalizer) when a file
        # is neither valid binary nor UTF-8 text: the file is bad, no dependency is missing.
        detail = "neither valid binary data nor readable text"
    return PhotometriaError(f"cannot read the mesh ({detail[:200]})", f"a valid {ext[1:].upper()} file", file=path)


def read_stl(path: Path, ext: str = ".stl") -> list:
    """The one part of an STL file (trimesh-read, corners welded), as :func:`photometria.io.obj.read_obj`'s parts."""
    import trimesh

    # trimesh logs its own notes (e.g. "unable to use sparse matrix, falling back!" with a
    # traceback, where scipy is missing) through Python's last-resort handler, onto the user's
    # terminal: photometria reports what matters about a file itself.
    log = logging.getLogger("trimesh")
    level = log.level
    log.setLevel(logging.CRITICAL + 1)
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except PhotometriaError:
        raise
    except Exception as e:  # trimesh raises many kinds (ValueError, KeyError, struct.error, ...)
        raise _trimesh_error(path, ext, e) from None
    finally:
        log.setLevel(level)

    if not isinstance(loaded, trimesh.Trimesh) or len(getattr(loaded, "faces", ())) == 0:
        raise PhotometriaError("the mesh has no valid triangle (no faces in the file)",
                               "at least one triangle of non-zero area", file=path)
    V = np.asarray(loaded.vertices, dtype=np.float64)
    F = np.asarray(loaded.faces, dtype=np.int64)
    N = None
    if ext == ".stl":
        # STL stores three separate corners per triangle; weld exactly equal positions so that
        # smooth ("vertex"/"auto") normals can see which triangles touch. NaN is checked first
        # because it never compares equal.
        check_vertices(V, source=path)
        # (+ 0.0 turns -0.0 into 0.0, so the two zeros weld too.)
        V, inv = np.unique(V + 0.0, axis=0, return_inverse=True)
        F = inv.reshape(-1)[F]
    return [(V, F, N, None, path.stem, None, None)]
