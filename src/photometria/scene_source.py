"""Where a sweep's or a split render's base scene comes from, and what its pixels depend on
(docs/sweeps.md): :func:`scene_identity`, :class:`SceneSource` (a file loaded with options and
values, the demo, or a Scene sent as it is) and the one render session a process keeps for it.

Shared by :mod:`photometria.sweeps` and :mod:`photometria.distributed`, so that neither imports
the other.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
import threading
from pathlib import Path

import numpy as np

from .errors import PhotometriaError

__all__ = ["scene_identity", "SceneSource"]


def _files_named(path: Path) -> list:
    """A mesh file and the files it names (an OBJ's MTL libraries and their textures, a glTF's
    external buffers and images), so that editing any of them changes the scene's identity."""
    out = [path]
    try:
        if path.suffix.lower() == ".obj":
            text = path.read_text(errors="replace")
            for lib in re.findall(r"^\s*mtllib\s+(.+?)\s*$", text, flags=re.M):
                mtl = path.parent / lib
                out.append(mtl)
                if mtl.is_file():
                    for tex in re.findall(r"^\s*map_\w+\s+(?:-\S+\s+\S+\s+)*(.+?)\s*$",
                                          mtl.read_text(errors="replace"), flags=re.M):
                        out.append(mtl.parent / tex)
        elif path.suffix.lower() == ".gltf":
            doc = json.loads(path.read_text(errors="replace"))
            for item in list(doc.get("buffers", [])) + list(doc.get("images", [])):
                uri = item.get("uri") if isinstance(item, dict) else None
                if isinstance(uri, str) and not uri.startswith("data:"):
                    out.append(path.parent / uri)
    except (OSError, ValueError):
        pass  # an unreadable file is the loader's error to report, not the hash's
    return out


def _digest(h, v, top=False) -> None:
    """Feed a canonical encoding of ``v`` (scene dataclasses, containers, arrays, numbers) to ``h``.
    Independent of object identity and of the process, unlike a pickle."""
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        h.update(b"D" + type(v).__qualname__.encode() + b"(")
        for f in dataclasses.fields(v):
            # Where the file lies and the render settings are not the scene's content: the files'
            # bytes are hashed below and the settings go into each frame's hash.
            if top and f.name in ("source", "base_dir", "render"):
                continue
            h.update(f.name.encode() + b"=")
            _digest(h, getattr(v, f.name))
        h.update(b")")
    elif isinstance(v, np.ndarray):
        a = np.ascontiguousarray(v)
        h.update(f"A{a.dtype.str}{a.shape}:".encode())
        h.update(a.tobytes())
    elif isinstance(v, dict):
        h.update(b"{")
        for k, x in v.items():
            _digest(h, k)
            h.update(b":")
            _digest(h, x)
        h.update(b"}")
    elif isinstance(v, (list, tuple)):
        h.update(b"[")
        for x in v:
            _digest(h, x)
            h.update(b",")
        h.update(b"]")
    elif v is None or isinstance(v, (bool, int, float, str, Path, np.generic)):
        h.update(f"{type(v).__name__}:{v!r};".encode())
    else:
        h.update(f"{type(v).__qualname__}<".encode())
        _digest(h, dict(vars(v)) if hasattr(v, "__dict__") else repr(v))
        h.update(b">")


def scene_identity(scene) -> str:
    """SHA-256 (hex) of a scene's content, its render settings left out: cameras, lights,
    materials, objects, and the bytes of every mesh file (and the files a mesh names)."""
    h = hashlib.sha256(b"photometria scene identity 1\0")
    _digest(h, scene, top=True)
    for obj in scene.objects:
        if obj.mesh is not None:
            for f in _files_named(scene.resolve(obj.mesh)):
                h.update(b"file\0" + f.name.encode() + b"\0")
                try:
                    h.update(hashlib.sha256(f.read_bytes()).digest())
                except OSError:
                    h.update(b"unreadable\0")
    return h.hexdigest()


@dataclasses.dataclass(frozen=True)
class SceneSource:
    """Where a worker gets a sweep's base scene: the scene file ``path`` (absolute; loaded with
    ``options``, then ``values`` set on it), the built-in demo (``path`` None), or ``scene`` (a
    Scene built in code, sent as it is). ``key`` is :func:`scene_identity` of the base scene as
    this machine loaded it: a worker that loads something else refuses to render it."""

    path: str | None = None
    options: tuple = ()
    values: tuple = ()
    scene: object = None
    key: str = ""

    @classmethod
    def of(cls, scene=None, path=None, options=None, values=None) -> "tuple[SceneSource, object]":
        """(source, base scene): ``scene`` a Scene, or ``path`` a scene file (None: the demo),
        loaded here with ``options`` (``ground``, ``width``, ``height``) and ``values`` set."""
        from .io.load import load_any
        from .scene import Scene
        if scene is not None:
            if not isinstance(scene, Scene):
                raise PhotometriaError(f"sweep() needs a Scene or a scene file, not {type(scene).__name__}",
                                       "photometria.load_scene(...) or a path")
            base = scene.with_values(dict(values or {})) if values else scene
            return cls(scene=base, key=scene_identity(base)), base
        options = tuple(sorted(dict(options or {}).items()))
        values = tuple(dict(values or {}).items())
        base = load_any(path, **dict(options))
        if values:
            base = base.with_values(dict(values))
        p = None if path is None else str(Path(path).absolute())
        return cls(path=p, options=options, values=values, key=scene_identity(base)), base

    def load(self):
        """The base scene, loaded on the machine that runs this (a worker)."""
        from .io.load import load_any
        if self.scene is not None:
            return self.scene
        if self.path is not None and not Path(self.path).is_file():
            raise PhotometriaError("the scene file is not readable on this worker",
                                   "a path every worker reads, on shared storage", file=self.path)
        base = load_any(self.path, **dict(self.options))
        return base.with_values(dict(self.values)) if self.values else base

    @property
    def name(self) -> str:
        if self.scene is not None:
            return self.scene.source or "scene built in code"
        return self.path or "built-in demo scene"



# ----------------------------------------------------------------------------------------------
# The render session of a process (a Dask worker is one)

# One render session per process (a Dask worker is one): (scene key, base scene, Renderer). A
# lock renders one frame at a time, whatever the worker's thread count: numba's parallel kernels
# already use the cores given to the frame.
_held = {}
_lock = threading.Lock()


def _session(source: SceneSource):
    from .session import Renderer
    held = _held.get("session")
    if held is not None and held[0] == source.key:
        return held[1], held[2]
    base = source.load()
    key = scene_identity(base)
    if key != source.key:
        raise PhotometriaError("the scene loaded here differs from the one the sweep was planned with "
                               "(another version of the file or of the files it names)",
                               "the same files on every worker", file=source.name)
    _held["session"] = (source.key, base, Renderer(base))
    return base, _held["session"][2]
