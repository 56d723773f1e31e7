"""glTF 2.0 scenes and meshes (``.gltf``, ``.glb``): nodes, cameras, ``KHR_lights_punctual``
lights, triangle geometry and materials (docs/conventions.md, docs/lights/point.md, docs/scene-format.md, docs/errors.md).

- :func:`photometria.io.gltf_scene.load_gltf_scene` ``(path, width=None, height=None, ground=False)
  -> Scene``: the whole file as a scene (``photometria render scene.glb``), built on this module.
- :func:`gltf_mesh_parts` is the geometry alone, for :func:`photometria.io.meshes.load_mesh`
  (``mesh = "x.glb"`` in a TOML scene): one part per placed triangle primitive, in world space.
- :func:`read_gltf` reads the JSON document (of a ``.glb``: its 12-byte header, JSON chunk and
  BIN chunk); :func:`gltf_lights` returns the file's light definitions in their own frame.

The JSON is parsed here, not by trimesh: trimesh drops the geometry of a node that also holds a
camera, fails on meshes below a camera node and loads nothing from a file without ``scenes``.

**Nodes.** The scene is ``scenes[scene]`` (``scene`` defaults to 0); a file without ``scenes``
shows all its root nodes. A node's local transform is its ``matrix`` (column-major) or
``T·R·S`` from ``translation``, ``rotation`` (unit quaternion x, y, z, w) and ``scale``; a
child's world matrix is its parent's times its own. Nodes with a zero scale are hidden (glTF's
idiom), and skipped. glTF units are metres, +Y up, as photometria's.

**Cameras.** The first camera in node order (the lowest node index in the scene) is used; it
looks along its node's −Z with +Y up. Perspective ``yfov`` (radians) → ``fov`` (degrees,
vertical); orthographic ``ymag`` → ``Camera(projection="orthographic", height=2·ymag)``. Image
size (docs/scene-format.md): ``width``/``height`` given are used as they are, keeping the vertical field of
view (so both override the camera's aspect ratio); a missing one follows the camera's
``aspectRatio`` (orthographic: ``xmag/ymag``) from a width of 640, or takes the usual default
(640 × 480) when the camera gives none. ``znear``/``zfar`` are not used (no clipping planes).
Without a camera in the scene, the automatic camera of a bare mesh frames the geometry
(:mod:`photometria.io.bare_mesh`).

**Lights** (``KHR_lights_punctual``, photometric units as docs/conventions.md): ``point`` → PointLight,
``spot`` → SpotLight (``intensity`` in candela), ``directional`` → DirectionalLight (lux);
``color`` (default [1, 1, 1]), ``intensity`` (default 1). ``range`` → ``range``: the falloff is
glTF's inverse square times ``clamp(1 − (d/range)⁴, 0, 1)``, exactly as docs/lights/point.md has it. A directional
light's ``range`` is ignored with a warning. Spot ``innerConeAngle`` (default 0) and
``outerConeAngle`` (default π/4), radians in [0, π/2], → ``inner_angle``/``outer_angle``
(degrees), with glTF's smooth ``t²`` fade between them; inner > outer is an error (inner = outer
is accepted: a hard edge). A light shines from its node's origin along the node's −Z. Only
lights placed by a node of the scene light it; a definition no node uses is ignored with a
warning. When no light is placed, the key/fill/rim rig of a bare mesh lights the geometry.
glTF has no ambient light; a file with lights gets none.

**Materials** (``pbrMetallicRoughness``) become the lecture's models:

- A material that gives neither ``metallicFactor`` nor ``roughnessFactor`` is ``"lambert"``
  with ``kd`` = ``baseColorFactor`` (docs/scene-format.md: "base colour → kd": such files nearly always mean
  a plain colour, although glTF's defaults would make them a rough metal).
- Otherwise, with base colour b, metallic m (default 1) and roughness r (default 1), as glTF's
  BRDF approximates: ``"blinn-phong"`` with ``kd = b·(1 − m)``, ``ks = 0.04·(1 − m) + b·m``
  (a dielectric's 4 % Fresnel reflectance, a metal's coloured one), ``p = 2/r⁴ − 2`` (the
  Blinn-Phong exponent whose lobe matches the microfacet distribution of GGX roughness α = r²,
  Walter et al. 2007) clamped to [1, 10⁴], and ``ka = min(1, kd + ks)`` (what the surface
  reflects of a uniform ambient light). ``kd + ks`` exceeds 1 by at most 0.04·(1 − m).
- ``emissiveFactor`` × ``KHR_materials_emissive_strength.emissiveStrength`` → ``emission``
  (nits), ``two_sided = doubleSided``.
- ``baseColorTexture`` (its image from a file beside the glTF, a data URI or a .glb bufferView,
  PNG or JPEG, sRGB-decoded; its sampler's ``wrapS``/``wrapT``; ``TEXCOORD_0``, v = 0 at the top
  of the image) → ``kd_texture``, multiplying ``kd`` (so ``baseColorFactor`` scales it; for a
  metal it is b·(1 − m)·texture; ``ks`` is untextured). Another ``texCoord`` than 0 or an image in
  another format draws untextured (a warning); a missing or unreadable image file is an error.
  Other textures, vertex colours, alpha, skins and morph targets are ignored (with a warning). A
  primitive without a material gets photometria's default material. A primitive without
  ``NORMAL`` is shaded with face normals in a glTF scene, as glTF requires flat normals then.

**Bad input** is a :class:`PhotometriaError` naming the file and, as a JSON pointer
(``/extensions/KHR_lights_punctual/lights/0/spot``), the element.
"""

from __future__ import annotations

import base64
import binascii
import json
import math
import struct
import urllib.parse
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import PhotometriaError, did_you_mean, warn
from ..scene import Camera, DirectionalLight, Material, PointLight, RenderSettings, SpotLight
from ..scene._checks import range_text
from ..scene.settings import MAX_SIZE
from .mesh_data import check_vertices

__all__ = ["gltf_mesh_parts", "read_gltf", "gltf_lights", "pbr_material", "GltfDocument"]

LIMIT = 1e15  # docs/errors.md
LIGHTS_EXT = "KHR_lights_punctual"
EMISSIVE_EXT = "KHR_materials_emissive_strength"
# Extensions this loader reads, or whose absence changes nothing it renders.
KNOWN_EXTENSIONS = {LIGHTS_EXT, EMISSIVE_EXT, "KHR_mesh_quantization", "KHR_texture_transform",
                    "KHR_materials_variants", "KHR_texture_basisu", "EXT_texture_webp"}
COMPRESSION_EXTENSIONS = {"KHR_draco_mesh_compression", "EXT_meshopt_compression"}

COMPONENT_TYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32,
                   5126: np.float32}
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
INDEX_TYPES = (5121, 5123, 5125)
MAX_UNBACKED = 1 << 24  # elements of an accessor without a bufferView (all zeros): no memory bombs
DEFAULT_WIDTH = 640
F0_DIELECTRIC = 0.04
P_MIN, P_MAX = 1.0, 1e4
_TEXTURE_KEYS = ("baseColorTexture", "metallicRoughnessTexture", "normalTexture", "occlusionTexture",
                 "emissiveTexture")


# ------------------------------------------------------------------------------- the document

class GltfDocument:
    """A parsed glTF file: ``json`` (the document), ``bin`` (a GLB's BIN chunk, or None) and
    checked accessors for its parts. ``notes`` collects warnings about the file as a whole, given
    once by whoever uses it (:func:`gltf_mesh_parts` or :func:`load_gltf_scene`)."""

    def __init__(self, path: Path, doc: dict, bin_chunk: Optional[bytes]):
        self.path = Path(path)
        self.json = doc
        self.bin = bin_chunk
        self.notes: list[str] = []
        self.skipped: list[str] = []  # what _mesh_parts left out (points, lines, hidden nodes)
        self.scene_notes: list[str] = []  # about lights and cameras: load_gltf_scene's alone
        self._buffers: dict = {}
        self._meshes: dict = {}
        self._materials: dict = {}
        self._textures: dict = {}
        self._walk = None

    # -- errors and checked values ------------------------------------------------------------
    def data_uri(self, uri: str, pointer: str, example: str) -> bytes:
        """The bytes of a base64 ``data:`` URI (buffers and images alike)."""
        head, comma, payload = uri.partition(",")
        if not comma or not head.endswith(";base64"):
            raise self.error(pointer, "is a data URI that is not base64", example)
        try:
            return base64.b64decode(payload, validate=True)
        except (binascii.Error, ValueError):
            raise self.error(pointer, "holds invalid base64 data", "a valid base64 data URI") from None

    def error(self, pointer: str, message: str, expected: str) -> PhotometriaError:
        """The error at JSON pointer ``pointer``. A message about a value ("= 3 ...", "is ...")
        names the value's key in the message and its owner as the location: ``/nodes/0: mesh = 3
        refers to ...``, ``/scenes/0: nodes is an object, not an array``."""
        last = pointer.rsplit("/", 1)[-1]
        if message.startswith("= ") or (message.startswith("is ") and last and not last.isdigit()):
            owner, name = _split_pointer(pointer)
            return PhotometriaError(f"{name} {message}", expected, file=self.path, key=owner or None)
        return PhotometriaError(message, expected, file=self.path, key=pointer or "/")

    def note(self, message: str, scene: bool = False) -> None:
        notes = self.scene_notes if scene else self.notes
        if message not in notes:
            notes.append(message)

    def flush_notes(self, scene: bool = False) -> None:
        for message in (self.scene_notes if scene else self.notes):
            warn(f"{self.path}: {message}")
        if scene:
            self.scene_notes = []
        else:
            self.notes = []

    def obj(self, value, pointer: str) -> dict:
        if not isinstance(value, dict):
            raise self.error(pointer, f"is {_kind(value)}, not a JSON object", "an object {...}")
        return value

    def array(self, name: str) -> list:
        """A top-level array such as ``nodes`` ([] where absent)."""
        value = self.json.get(name, [])
        if not isinstance(value, list):
            raise self.error(f"/{name}", f"is {_kind(value)}, not an array", "an array [...]")
        return value

    def item(self, name: str, index: int) -> dict:
        return self.obj(self.array(name)[index], f"/{name}/{index}")

    def ref(self, value, name: str, pointer: str) -> int:
        """An index into the top-level array ``name``."""
        n = len(self.array(name))
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(pointer, f"= {_show(value)} is not an index", f"an integer index into /{name}")
        if not 0 <= value < n:
            raise self.error(pointer, f"= {value} refers to {name}[{value}], but the file has "
                             + (f"{n} {name}" if n else f"no {name}"),
                             f"an index 0..{n - 1}" if n else f"a /{name} array")
        return value

    def integer(self, value, pointer: str, lo: int = 0, hi: Optional[int] = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < lo or (hi is not None and value > hi):
            rng = range_text(lo, hi, False, False, True)
            raise self.error(pointer, f"= {_show(value)} is not {rng}", rng)
        return value

    def number(self, value, pointer: str, lo=None, hi=None, lo_open=False, hi_open=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(pointer, f"= {_show(value)} is not a number", "a number")
        try:
            v = float(value)
        except OverflowError:
            v = math.inf
        if not math.isfinite(v) or abs(v) > LIMIT:
            raise self.error(pointer, f"= {_show(value)} is not a finite number", f"a magnitude <= {LIMIT:g}")
        if (lo is not None and (v < lo or (lo_open and v == lo))) or (hi is not None and (v > hi or (hi_open and v == hi))):
            raise self.error(pointer, f"= {_show(value)} is out of range", range_text(lo, hi, lo_open, hi_open, False))
        return v

    def numbers(self, value, n: int, pointer: str, lo=None, hi=None) -> tuple:
        if not isinstance(value, list) or len(value) != n:
            raise self.error(pointer, f"= {_show(value)} is not {n} numbers", f"an array of {n} numbers")
        return tuple(self.number(x, f"{pointer}/{i}", lo=lo, hi=hi) for i, x in enumerate(value))

    def unit_numbers(self, value, n: int, pointer: str) -> tuple:
        """n numbers in [0, 1] (a colour factor); values within 1e-6 beyond are clamped."""
        raw = self.numbers(value, n, pointer)
        for i, x in enumerate(raw):
            if not -1e-6 <= x <= 1 + 1e-6:
                raise self.error(f"{pointer}/{i}", f"= {x:g} is out of range", "a number in [0, 1]")
        return tuple(min(1.0, max(0.0, x)) for x in raw)

    def extension(self, owner: dict, name: str, pointer: str) -> Optional[dict]:
        exts = owner.get("extensions")
        if exts is None:
            return None
        exts = self.obj(exts, f"{pointer}/extensions")
        if name not in exts:
            return None
        return self.obj(exts[name], f"{pointer}/extensions/{name}")

    # -- binary data --------------------------------------------------------------------------
    def buffer(self, index: int) -> bytes:
        if index in self._buffers:
            return self._buffers[index]
        ptr = f"/buffers/{index}"
        b = self.item("buffers", index)
        length = self.integer(b.get("byteLength"), f"{ptr}/byteLength", lo=1)
        uri = b.get("uri")
        if uri is None:
            if index != 0 or self.bin is None:
                raise self.error(ptr, "has no uri" + (", and the file has no GLB BIN chunk" if index == 0 else ""),
                                 "a uri, or buffer 0 of a .glb with a BIN chunk")
            data = self.bin
        elif not isinstance(uri, str):
            raise self.error(f"{ptr}/uri", f"= {_show(uri)} is not a string", "a data: URI or a relative file name")
        elif uri.startswith("data:"):
            data = self.data_uri(uri, f"{ptr}/uri", "data:application/octet-stream;base64,...")
        else:
            data = self._external(uri, f"{ptr}/uri", "buffer")
        if len(data) < length:
            raise self.error(ptr, f"holds {len(data)} bytes, but its byteLength is {length}",
                             "at least byteLength bytes of data")
        self._buffers[index] = data
        return data

    def _external(self, uri: str, pointer: str, what: str) -> bytes:
        if "://" in uri or uri.startswith(("/", "\\")):
            raise self.error(pointer, f"= {_show(uri)} is not a relative file name",
                             "a data: URI or a file name relative to the glTF file")
        p = self.path.parent / urllib.parse.unquote(uri)
        try:
            return p.read_bytes()
        except OSError as e:
            raise self.error(pointer, f"{what} file {str(p)!r} cannot be read: {e.strerror or e}",
                             "the file beside the glTF file") from None

    def view(self, index: int) -> tuple[memoryview, Optional[int]]:
        ptr = f"/bufferViews/{index}"
        v = self.item("bufferViews", index)
        data = self.buffer(self.ref(v.get("buffer"), "buffers", f"{ptr}/buffer"))
        offset = self.integer(v.get("byteOffset", 0), f"{ptr}/byteOffset")
        length = self.integer(v.get("byteLength"), f"{ptr}/byteLength", lo=1)
        stride = v.get("byteStride")
        if stride is not None:
            stride = self.integer(stride, f"{ptr}/byteStride", lo=4, hi=252)
        if offset + length > len(data):
            raise self.error(ptr, f"bytes {offset}..{offset + length} lie beyond its buffer of {len(data)} bytes",
                             "a view inside its buffer")
        return memoryview(data)[offset:offset + length], stride

    def accessor(self, index: int, pointer: str, types: tuple) -> np.ndarray:
        """Accessor ``index`` as a (count, components) array: float64, or int64 for an index
        accessor (``types == ("SCALAR",)``); normalized integers are scaled to [0, 1] / [−1, 1]."""
        ptr = f"/accessors/{index}"
        a = self.item("accessors", index)
        ctype = a.get("componentType")
        # Test the type first: a list or a table (unhashable) is as wrong as an unknown number.
        if not isinstance(ctype, int) or isinstance(ctype, bool) or ctype not in COMPONENT_TYPES:
            raise self.error(f"{ptr}/componentType", f"= {_show(ctype)} is not a component type",
                             "one of 5120, 5121, 5122, 5123, 5125, 5126")
        kind = a.get("type")
        if kind not in types:
            raise self.error(f"{ptr}/type", f"= {_show(kind)}, but {pointer} needs " + " or ".join(types),
                             "an accessor of type " + " or ".join(types))
        count = self.integer(a.get("count"), f"{ptr}/count", lo=1)
        ncomp = TYPE_SIZES[kind]
        dtype = np.dtype(COMPONENT_TYPES[ctype]).newbyteorder("<")
        elem = ncomp * dtype.itemsize
        if "bufferView" in a:
            data, stride = self.view(self.ref(a["bufferView"], "bufferViews", f"{ptr}/bufferView"))
            offset = self.integer(a.get("byteOffset", 0), f"{ptr}/byteOffset")
            stride = stride or elem
            if stride < elem:
                raise self.error(ptr, f"has elements of {elem} bytes but a byteStride of {stride}",
                                 "a byteStride of at least the element size")
            need = offset + stride * (count - 1) + elem
            if need > len(data):
                raise self.error(ptr, f"needs {need} bytes, but its buffer view has {len(data)}",
                                 "count elements inside the buffer view")
            arr = np.ndarray((count, ncomp), dtype=dtype, buffer=data, offset=offset,
                             strides=(stride, dtype.itemsize)).copy()
        else:
            if count * ncomp > MAX_UNBACKED:
                raise self.error(ptr, f"has {count} elements and no bufferView", f"at most {MAX_UNBACKED} elements")
            arr = np.zeros((count, ncomp), dtype=dtype)
        if "sparse" in a:
            self._sparse(arr, self.obj(a["sparse"], f"{ptr}/sparse"), f"{ptr}/sparse", count, dtype, ncomp)
        if types == ("SCALAR",) and ctype in INDEX_TYPES:
            return arr.astype(np.int64)
        out = arr.astype(np.float64)
        normalized = a.get("normalized", False)
        if not isinstance(normalized, bool):
            raise self.error(f"{ptr}/normalized", f"= {_show(normalized)} is not true or false", "true or false")
        if normalized and ctype != 5126:
            top = float(np.iinfo(dtype).max)
            out = out / top
            if np.iinfo(dtype).min < 0:
                out = np.maximum(out, -1.0)
        return out

    def _sparse(self, arr, sp, ptr, count, dtype, ncomp):
        n = self.integer(sp.get("count"), f"{ptr}/count", lo=1, hi=count)
        idx = self.obj(sp.get("indices"), f"{ptr}/indices")
        vals = self.obj(sp.get("values"), f"{ptr}/values")
        ictype = idx.get("componentType")
        if ictype not in INDEX_TYPES or isinstance(ictype, bool):
            raise self.error(f"{ptr}/indices/componentType", f"= {_show(ictype)} is not an index type", "5121, 5123 or 5125")
        idtype = np.dtype(COMPONENT_TYPES[ictype]).newbyteorder("<")
        ind = self._packed(idx, f"{ptr}/indices", n, idtype, 1).reshape(-1).astype(np.int64)
        if ind.size and (ind.max() >= count):
            raise self.error(f"{ptr}/indices", f"refers to element {int(ind.max())} of {count}", f"indices 0..{count - 1}")
        arr[ind] = self._packed(vals, f"{ptr}/values", n, dtype, ncomp)

    def _packed(self, spec, ptr, n, dtype, ncomp):
        data, _ = self.view(self.ref(spec.get("bufferView"), "bufferViews", f"{ptr}/bufferView"))
        offset = self.integer(spec.get("byteOffset", 0), f"{ptr}/byteOffset")
        size = n * ncomp * dtype.itemsize
        if offset + size > len(data):
            raise self.error(ptr, f"needs {offset + size} bytes, but its buffer view has {len(data)}",
                             "the data inside its buffer view")
        return np.frombuffer(bytes(data[offset:offset + size]), dtype=dtype).reshape(n, ncomp)


def _split_pointer(pointer: str) -> tuple[str, str]:
    """'/nodes/0/children/3' -> ('/nodes/0', 'children[3]'); '/scene' -> ('', 'scene')."""
    parts = pointer.split("/")[1:]
    tail = ""
    while parts and parts[-1].isdigit() and len(parts) > 1:
        tail = f"[{parts.pop()}]" + tail
    name = (parts.pop() if parts else "") + tail
    return ("/" + "/".join(parts)) if parts else "", name


def _kind(value) -> str:
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
            type(None): "null"}.get(type(value), "a number")


def _show(value) -> str:
    try:
        text = json.dumps(value)  # as the file writes it: NaN, true, "name"
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


# ------------------------------------------------------------------------------- reading

def read_gltf(path) -> GltfDocument:
    """Read a ``.gltf`` (JSON) or ``.glb`` (binary) file into a :class:`GltfDocument`.

    Checks the container and ``asset.version`` (2.x); notes (does not yet warn about)
    extensions it cannot honour. Raises PhotometriaError for a missing, unreadable or malformed
    file, and for required compression extensions (Draco, meshopt).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise PhotometriaError("no such file", "an existing .gltf or .glb file", file=path) from None
    except IsADirectoryError:
        raise PhotometriaError("is a folder, not a glTF file", "a .gltf or .glb file", file=path) from None
    except OSError as e:
        raise PhotometriaError(f"cannot be read: {e.strerror or e}", "a readable glTF file", file=path) from None
    if not data.strip():
        raise PhotometriaError("the file is empty", "a glTF 2.0 file", file=path)
    bin_chunk = None
    if data[:4] == b"glTF":
        text, bin_chunk = _glb_chunks(path, data)
    elif path.suffix.lower() == ".glb":
        raise PhotometriaError("not a binary glTF file (it does not start with 'glTF')",
                               "a .glb file: 12-byte header, JSON chunk, BIN chunk", file=path)
    else:
        text = data
    if text.startswith(b"\xef\xbb\xbf"):
        text = text[3:]
    try:
        doc = json.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise PhotometriaError("not a text glTF file (not UTF-8)", "a JSON .gltf file (or a binary .glb)", file=path) from None
    except json.JSONDecodeError as e:
        raise PhotometriaError(f"invalid glTF JSON: {e.msg}", "a JSON .gltf file", file=path,
                               line=e.lineno if bin_chunk is None and data[:4] != b"glTF" else None) from None
    except RecursionError:
        raise PhotometriaError("invalid glTF JSON: nested too deeply", "a JSON .gltf file", file=path) from None
    if not isinstance(doc, dict):
        raise PhotometriaError(f"the glTF JSON is {_kind(doc)}, not an object", "a JSON object {\"asset\": ...}", file=path)
    d = GltfDocument(path, doc, bin_chunk)
    asset = doc.get("asset")
    if not isinstance(asset, dict) or "version" not in asset:
        raise d.error("/asset", "is missing or has no version", 'a glTF 2.0 file: "asset": {"version": "2.0"}')
    version = asset["version"]
    if not isinstance(version, str) or version.split(".")[0] != "2":
        raise d.error("/asset/version", f"= {_show(version)} is not a glTF 2.x version",
                      'a glTF 2.0 file ("version": "2.0")')
    for key in ("extensionsUsed", "extensionsRequired"):
        if not isinstance(doc.get(key, []), list) or not all(isinstance(x, str) for x in doc.get(key, [])):
            raise d.error(f"/{key}", "is not an array of names", "an array of extension names")
    required = [x for x in doc.get("extensionsRequired", [])]
    packed = [x for x in required if x in COMPRESSION_EXTENSIONS]
    if packed:
        raise d.error("/extensionsRequired", f"needs {packed[0]} (compressed geometry), which photometria cannot decode",
                      "uncompressed geometry (e.g. re-export without compression)")
    unknown = [x for x in required if x not in KNOWN_EXTENSIONS]
    if unknown:
        d.note(f"requires {', '.join(unknown)}, which photometria ignores; the render may differ")
    return d


def _glb_chunks(path: Path, data: bytes):
    """The JSON and BIN chunks of a GLB (glTF 2.0 §4.4)."""
    def bad(message):
        return PhotometriaError(message, "a valid .glb: 12-byte header, JSON chunk, optional BIN chunk", file=path)
    if len(data) < 20:
        raise bad(f"a binary glTF file of {len(data)} bytes is truncated")
    _magic, version, length = struct.unpack_from("<4sII", data, 0)
    if version != 2:
        raise bad(f"binary glTF version {version} is not supported")
    if length > len(data):
        raise bad(f"the header says {length} bytes, the file has {len(data)} (truncated)")
    pos, chunks = 12, []
    while pos + 8 <= length:
        clen, ctype = struct.unpack_from("<I4s", data, pos)
        if pos + 8 + clen > length:
            raise bad(f"chunk {len(chunks)} ({ctype!r}) runs past the end of the file")
        chunks.append((ctype, data[pos + 8:pos + 8 + clen]))
        pos += 8 + clen + (-clen % 4)
    if not chunks or chunks[0][0] != b"JSON":
        raise bad("the first chunk is not JSON")
    bins = [c for t, c in chunks[1:] if t == b"BIN\x00"]
    return chunks[0][1], (bins[0] if bins else None)


# ------------------------------------------------------------------------------- nodes

def _node_matrix(d: GltfDocument, node: dict, ptr: str) -> np.ndarray:
    if "matrix" in node:
        m = d.numbers(node["matrix"], 16, f"{ptr}/matrix")
        M = np.array(m, dtype=np.float64).reshape(4, 4).T  # column-major
        if not np.allclose(M[3], (0.0, 0.0, 0.0, 1.0), atol=1e-6):
            raise d.error(f"{ptr}/matrix", "is not an affine transform (its last row is not 0, 0, 0, 1)",
                          "a column-major affine 4×4 matrix")
        M[3] = (0.0, 0.0, 0.0, 1.0)
        if any(k in node for k in ("translation", "rotation", "scale")):
            d.note(f"{ptr} has both a matrix and translation/rotation/scale; the matrix is used")
        return M
    t = d.numbers(node.get("translation", [0, 0, 0]), 3, f"{ptr}/translation")
    q = d.numbers(node.get("rotation", [0, 0, 0, 1]), 4, f"{ptr}/rotation")
    s = d.numbers(node.get("scale", [1, 1, 1]), 3, f"{ptr}/scale")
    qn = math.sqrt(sum(c * c for c in q))
    if qn < 1e-12:
        raise d.error(f"{ptr}/rotation", "is a zero quaternion", "a unit quaternion [x, y, z, w]")
    x, y, z, w = (c / qn for c in q)
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    M = np.eye(4)
    M[:3, :3] = R * np.asarray(s, dtype=np.float64)[None, :]
    M[:3, 3] = t
    return M


def scene_nodes(d: GltfDocument) -> list[tuple[int, np.ndarray]]:
    """(node index, world matrix) of every node of the scene, depth first in file order."""
    if d._walk is not None:
        return d._walk
    nodes = d.array("nodes")
    children: list[list[int]] = []
    parent: dict = {}
    for i in range(len(nodes)):
        node = d.item("nodes", i)
        kids = node.get("children", [])
        if not isinstance(kids, list):
            raise d.error(f"/nodes/{i}/children", f"is {_kind(kids)}, not an array", "an array of node indices")
        ks = [d.ref(k, "nodes", f"/nodes/{i}/children/{j}") for j, k in enumerate(kids)]
        for k in ks:
            if k in parent or k == i:
                raise d.error(f"/nodes/{i}/children", f"makes node {k} " +
                              ("its own child" if k == i else f"a child of both node {parent[k]} and node {i}"),
                              "a strict tree: every node has at most one parent")
            parent[k] = i
        children.append(ks)
    scenes = d.json.get("scenes")
    if scenes is None or scenes == []:
        if "scene" in d.json:
            raise d.error("/scene", "is given, but the file has no scenes", "a /scenes array")
        roots = [i for i in range(len(nodes)) if i not in parent]
        if nodes and not roots:
            raise d.error("/nodes", "form a cycle: every node is another's child", "a tree of nodes")
    else:
        s = d.ref(d.json.get("scene", 0), "scenes", "/scene")
        sc = d.item("scenes", s)
        rs = sc.get("nodes", [])
        if not isinstance(rs, list):
            raise d.error(f"/scenes/{s}/nodes", f"is {_kind(rs)}, not an array", "an array of node indices")
        roots = [d.ref(r, "nodes", f"/scenes/{s}/nodes/{j}") for j, r in enumerate(rs)]
        for r in roots:
            if r in parent:
                raise d.error(f"/scenes/{s}/nodes", f"lists node {r}, which is a child of node {parent[r]}",
                              "root nodes only")
    out, seen = [], set()
    stack = [(r, np.eye(4)) for r in reversed(roots)]
    while stack:
        i, P = stack.pop()
        if i in seen:
            raise d.error("/nodes", f"node {i} is reached twice (a cycle, or listed twice)", "a tree of nodes")
        seen.add(i)
        M = P @ _node_matrix(d, nodes[i], f"/nodes/{i}")
        out.append((i, M))
        stack.extend((k, M) for k in reversed(children[i]))
    d._walk = out
    return out


def _singular(M: np.ndarray) -> bool:
    A = M[:3, :3]
    scale = max(float(np.abs(A).max()), 1e-300)
    return abs(float(np.linalg.det(A / scale))) < 1e-12


# ------------------------------------------------------------------------------- geometry

def _triangles(d: GltfDocument, idx: np.ndarray, mode: int, ptr: str) -> np.ndarray:
    n = len(idx)
    if mode == 4:
        if n % 3:
            raise d.error(ptr, f"has {n} vertex indices, not a multiple of 3", "3 indices per triangle (mode 4)")
        return idx.reshape(-1, 3)
    if n < 3:
        return np.zeros((0, 3), dtype=np.int64)
    i = np.arange(n - 2)
    if mode == 5:  # strip: p_i = (v_i, v_{i+1+i%2}, v_{i+2-i%2})
        return np.stack([idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]], axis=1)
    return np.stack([idx[i + 1], idx[i + 2], np.full_like(i, idx[0])], axis=1)  # fan


def _primitives(d: GltfDocument, mi: int) -> list:
    """The triangle primitives of mesh ``mi``, in its own frame: (V, F, N or None, material
    index or None, pointer) each; ``None`` for a skipped (point or line) primitive."""
    if mi in d._meshes:
        return d._meshes[mi]
    mptr = f"/meshes/{mi}"
    mesh = d.item("meshes", mi)
    prims = mesh.get("primitives")
    if not isinstance(prims, list) or not prims:
        raise d.error(f"{mptr}/primitives", "is missing or empty", "an array of primitives")
    if "weights" in mesh or any(isinstance(p, dict) and "targets" in p for p in prims):
        d.note("morph targets are ignored; using the base shape")
    out = []
    for pi in range(len(prims)):
        ptr = f"{mptr}/primitives/{pi}"
        p = d.obj(prims[pi], ptr)
        mode = d.integer(p.get("mode", 4), f"{ptr}/mode", lo=0, hi=6)
        exts = p.get("extensions")
        if isinstance(exts, dict) and COMPRESSION_EXTENSIONS & set(exts):
            raise d.error(f"{ptr}/extensions", "holds compressed geometry, which photometria cannot decode",
                          "uncompressed geometry")
        attrs = d.obj(p.get("attributes"), f"{ptr}/attributes")
        material = None if p.get("material") is None else d.ref(p["material"], "materials", f"{ptr}/material")
        if mode < 4 or "POSITION" not in attrs:
            out.append(None)
            continue
        V = d.accessor(d.ref(attrs["POSITION"], "accessors", f"{ptr}/attributes/POSITION"),
                       f"{ptr}/attributes/POSITION", ("VEC3",))
        check_vertices(V, source=d.path, key=f"{ptr}/attributes/POSITION")
        N = None
        if "NORMAL" in attrs:
            N = d.accessor(d.ref(attrs["NORMAL"], "accessors", f"{ptr}/attributes/NORMAL"),
                           f"{ptr}/attributes/NORMAL", ("VEC3",))
            if len(N) != len(V):
                raise d.error(f"{ptr}/attributes/NORMAL", f"has {len(N)} normals for {len(V)} positions",
                              "one normal per position")
            check_vertices(N, source=d.path, key=f"{ptr}/attributes/NORMAL", what="normal")
        if any(k.startswith("COLOR_") for k in attrs):
            d.note("vertex colours (COLOR_n) are ignored")
        if "JOINTS_0" in attrs:
            d.note("skins are ignored; using the bind pose")
        if "indices" in p:
            iptr = f"{ptr}/indices"
            ai = d.ref(p["indices"], "accessors", iptr)
            ctype = d.item("accessors", ai).get("componentType")
            if ctype not in INDEX_TYPES:
                raise d.error(iptr, f"refers to an accessor of componentType {_show(ctype)}",
                              "indices of componentType 5121, 5123 or 5125 (unsigned)")
            idx = d.accessor(ai, iptr, ("SCALAR",)).reshape(-1)
            if idx.size and int(idx.max()) >= len(V):
                raise d.error(iptr, f"refers to vertex {int(idx.max())}, but POSITION has {len(V)}",
                              f"vertex indices 0..{len(V) - 1}")
        else:
            idx = np.arange(len(V), dtype=np.int64)
        F = _triangles(d, idx, mode, ptr)
        out.append((V, F, N, material, ptr, attrs))
    d._meshes[mi] = out
    return out


def _material(d: GltfDocument, index: Optional[int]) -> Optional[Material]:
    if index is None:
        return None
    if index not in d._materials:
        d._materials[index] = pbr_material(d, index)
    return d._materials[index]


def pbr_material(d: GltfDocument, index: int) -> Material:
    """glTF material ``index`` of ``d`` as a photometria Material (mapping in the module docstring)."""
    ptr = f"/materials/{index}"
    m = d.item("materials", index)
    pbr = d.obj(m.get("pbrMetallicRoughness", {}), f"{ptr}/pbrMetallicRoughness")
    b = d.unit_numbers(pbr.get("baseColorFactor", [1, 1, 1, 1]), 4, f"{ptr}/pbrMetallicRoughness/baseColorFactor")[:3]
    emissive = d.unit_numbers(m.get("emissiveFactor", [0, 0, 0]), 3, f"{ptr}/emissiveFactor")
    strength_ext = d.extension(m, EMISSIVE_EXT, ptr)
    strength = 1.0 if strength_ext is None else d.number(
        strength_ext.get("emissiveStrength", 1.0), f"{ptr}/extensions/{EMISSIVE_EXT}/emissiveStrength", lo=0)
    double = m.get("doubleSided", False)
    if not isinstance(double, bool):
        raise d.error(f"{ptr}/doubleSided", f"= {_show(double)} is not true or false", "true or false")
    others = sorted(k for k in _TEXTURE_KEYS if k != "baseColorTexture" and (k in pbr or k in m))
    if others:
        d.note(f"textures are ignored except baseColorTexture ({', '.join(others)}); using the colour factors")
    texture = None
    if "baseColorTexture" in pbr:
        texture = _base_color_texture(d, pbr["baseColorTexture"], f"{ptr}/pbrMetallicRoughness/baseColorTexture")
    emission = tuple(e * strength for e in emissive)
    kw = dict(emission=emission if max(emission) > 0 else None, two_sided=double, kd_texture=texture,
              name=m.get("name") if isinstance(m.get("name"), str) else f"material {index}")
    if "metallicFactor" not in pbr and "roughnessFactor" not in pbr:
        return Material(model="lambert", kd=b, **kw)
    metal = d.unit_numbers([pbr.get("metallicFactor", 1.0)], 1, f"{ptr}/pbrMetallicRoughness/metallicFactor")[0]
    rough = d.unit_numbers([pbr.get("roughnessFactor", 1.0)], 1, f"{ptr}/pbrMetallicRoughness/roughnessFactor")[0]
    kd = tuple(c * (1.0 - metal) for c in b)
    ks = tuple(F0_DIELECTRIC * (1.0 - metal) + c * metal for c in b)
    r4 = rough ** 4
    p = P_MAX if r4 <= 2.0 / (P_MAX + 2.0) else min(P_MAX, max(P_MIN, 2.0 / r4 - 2.0))
    ka = tuple(min(1.0, x + y) for x, y in zip(kd, ks))
    return Material(model="blinn-phong", kd=kd, ks=ks, ka=ka, p=p, **kw)


_IMAGE_EXTENSIONS = ("EXT_texture_webp", "KHR_texture_basisu", "MSFT_texture_dds")
_WRAPS = (10497, 33071, 33648)


def _base_color_texture(d: GltfDocument, info, ptr: str):
    """The Texture of a ``baseColorTexture`` textureInfo (None, with a note, where it cannot be
    used: another texCoord set, no PNG or JPEG source). A missing or unreadable image file is an error."""
    from ..shading.texture import decode_image

    info = d.obj(info, ptr)
    ti = d.ref(info.get("index"), "textures", f"{ptr}/index")
    tex_coord = d.integer(info.get("texCoord", 0), f"{ptr}/texCoord")
    if tex_coord != 0:
        d.note(f"{ptr} uses TEXCOORD_{tex_coord}; only TEXCOORD_0 is supported, so it is drawn untextured")
        return None
    if isinstance(info.get("extensions"), dict) and "KHR_texture_transform" in info["extensions"]:
        d.note("KHR_texture_transform is ignored")
    tptr = f"/textures/{ti}"
    t = d.item("textures", ti)
    wrap_s = wrap_t = 10497
    if t.get("sampler") is not None:
        si = d.ref(t["sampler"], "samplers", f"{tptr}/sampler")
        sampler = d.item("samplers", si)
        for axis in ("wrapS", "wrapT"):
            w = sampler.get(axis, 10497)
            if isinstance(w, bool) or w not in _WRAPS:
                raise d.error(f"/samplers/{si}/{axis}", f"= {_show(w)} is not a wrap mode",
                              "10497 (REPEAT), 33071 (CLAMP_TO_EDGE) or 33648 (MIRRORED_REPEAT)")
        wrap_s, wrap_t = sampler.get("wrapS", 10497), sampler.get("wrapT", 10497)
    if t.get("source") is None:
        exts = sorted(set(t.get("extensions") or {}) & set(_IMAGE_EXTENSIONS)) if isinstance(t.get("extensions"), dict) else []
        d.note(f"{tptr} has no PNG or JPEG source" + (f" (only {', '.join(exts)})" if exts else "")
               + "; drawn untextured")
        return None
    ii = d.ref(t["source"], "images", f"{tptr}/source")
    key = (ii, wrap_s, wrap_t)
    if key in d._textures:
        return d._textures[key]
    iptr = f"/images/{ii}"
    image = d.item("images", ii)
    uri = image.get("uri")
    source = d.path
    if uri is not None:
        if not isinstance(uri, str):
            raise d.error(f"{iptr}/uri", f"= {_show(uri)} is not a string", "a data: URI or a relative file name")
        if uri.startswith("data:"):
            data = d.data_uri(uri, f"{iptr}/uri", "data:image/png;base64,...")
        else:
            if "://" in uri or uri.startswith(("/", "\\")):
                raise d.error(f"{iptr}/uri", f"= {_show(uri)} is not a relative file name",
                              "a data: URI or a file name relative to the glTF file")
            p = d.path.parent / urllib.parse.unquote(uri)
            if not p.is_file():
                # A missing file is bad input (docs/errors.md), not a silently untextured material.
                raise d.error(f"{iptr}/uri", f"= {_show(uri)}: texture image "
                              + ("is a folder" if p.is_dir() else "not found"),
                              "an image file relative to the glTF file's folder")
            source = p
            try:
                data = p.read_bytes()
            except OSError as e:
                raise PhotometriaError(f"cannot read the texture image: {e.strerror or e}", "a readable PNG or JPEG image",
                                       file=p) from None
    elif image.get("bufferView") is not None:
        view, _ = d.view(d.ref(image["bufferView"], "bufferViews", f"{iptr}/bufferView"))
        data = bytes(view)
    else:
        raise d.error(iptr, "has neither a uri nor a bufferView", "an image with a uri or a bufferView")
    try:
        tex = decode_image(data, source, wrap_s=wrap_s, wrap_t=wrap_t)
    except PhotometriaError as e:
        if source == d.path and e.key is None:
            e.key = iptr
        raise
    d._textures[key] = tex
    return tex


def _texcoords(d: GltfDocument, attrs: dict, n: int, ptr: str):
    """A primitive's TEXCOORD_0 (n, 2) float64, or None (with a note) where it has none."""
    if "TEXCOORD_0" not in attrs:
        d.note(f"{ptr} has a base colour texture but no TEXCOORD_0; drawn untextured")
        return None
    aptr = f"{ptr}/attributes/TEXCOORD_0"
    UV = d.accessor(d.ref(attrs["TEXCOORD_0"], "accessors", aptr), aptr, ("VEC2",))
    if len(UV) != n:
        raise d.error(aptr, f"has {len(UV)} texture coordinates for {n} positions", "one per position")
    check_vertices(UV, source=d.path, key=aptr, what="texture coordinate")
    return UV


def _part_name(d: GltfDocument, node_index: int, node: dict, mi: int, pi: int, n_prims: int) -> str:
    name = node.get("name")
    if not isinstance(name, str) or not name:
        mname = d.item("meshes", mi).get("name")
        name = mname if isinstance(mname, str) and mname else f"node {node_index}"
    return name if n_prims == 1 else f"{name} [{pi}]"


def _mesh_parts(d: GltfDocument) -> list:
    from ..geometry.transforms import flip_faces, flips_winding, transform_normals, transform_points

    nodes = d.array("nodes")
    out, skipped, hidden = [], 0, 0
    for ni, M in scene_nodes(d):
        node = nodes[ni]
        if node.get("mesh") is None:
            continue
        mi = d.ref(node["mesh"], "meshes", f"/nodes/{ni}/mesh")
        prims = _primitives(d, mi)
        if _singular(M):
            hidden += 1
            continue
        for pi, prim in enumerate(prims):
            if prim is None:
                skipped += 1
                continue
            V, F, N, mat, ptr, attrs = prim
            P = transform_points(M, V)
            Nw = None if N is None else transform_normals(M, N)
            Fw = flip_faces(F) if flips_winding(M) else F
            material = _material(d, mat)
            UV = None
            if material is not None and material.kd_texture is not None:
                UV = _texcoords(d, attrs, len(V), ptr)
                if UV is None:
                    material = replace(material, kd_texture=None)
            out.append((P, Fw, Nw, material, _part_name(d, ni, node, mi, pi, len(prims)), ptr, UV))
    d.skipped = []
    if skipped:
        d.skipped.append(f"skipped {skipped} point, line or position-less primitive{'s' if skipped != 1 else ''}")
    if hidden:
        d.skipped.append(f"skipped {hidden} mesh node{'s' if hidden != 1 else ''} with a zero scale (hidden)")
    for message in d.skipped:
        d.note(message)
    return out


def gltf_mesh_parts(path) -> list:
    """The triangle geometry of a glTF file's scene, for :func:`photometria.io.meshes.load_mesh`:
    ``(vertices, faces, normals or None, material or None, name, key)`` per placed primitive,
    in world space (metres), counter-clockwise. Warns about what it ignores."""
    d = read_gltf(path)
    parts = _mesh_parts(d)
    if not parts:
        # One line: what was skipped is part of the error, not a warning before it.
        why = "; ".join(d.skipped)
        raise d.error("/meshes" if d.array("meshes") else "/",
                      "the scene has no triangle primitives" + (f": {why}" if why else ""),
                      "a mesh node with triangles in the scene")
    d.flush_notes()
    return parts


# ------------------------------------------------------------------------------- lights

def _light_definitions(d: GltfDocument) -> Optional[list]:
    """The file's lights in their own frame (at the origin, pointing along −Z); None when the
    file has no root ``KHR_lights_punctual`` extension."""
    ext = d.extension(d.json, LIGHTS_EXT, "")
    if ext is None:
        return None
    base = f"/extensions/{LIGHTS_EXT}/lights"
    lights = ext.get("lights")
    if not isinstance(lights, list):
        raise d.error(base, "is missing or not an array", "an array of lights")
    out = []
    for i, L in enumerate(lights):
        ptr = f"{base}/{i}"
        L = d.obj(L, ptr)
        kind = L.get("type")
        types = ("directional", "point", "spot")
        if kind not in types:
            hint = did_you_mean(kind, types) if isinstance(kind, str) else ""
            raise d.error(f"{ptr}/type", ("is missing" if kind is None else f"= {_show(kind)} is not a light type")
                          + (f", {hint}" if hint else ""), 'one of "directional", "point", "spot"')
        color = d.numbers(L.get("color", [1, 1, 1]), 3, f"{ptr}/color", lo=0)
        intensity = d.number(L.get("intensity", 1.0), f"{ptr}/intensity", lo=0)
        rng = None
        if "range" in L:
            if kind == "directional":
                d.note(f"{ptr}: a directional light has no range; range ignored", scene=True)
            else:
                rng = d.number(L["range"], f"{ptr}/range", lo=0, lo_open=True)
        if kind == "point":
            out.append(PointLight(position=(0, 0, 0), color=color, intensity=intensity, range=rng))
        elif kind == "directional":
            out.append(DirectionalLight(direction=(0, 0, -1), color=color, intensity=intensity))
        else:
            if "spot" not in L:
                raise d.error(ptr, 'is a spot light without a "spot" object',
                              '"spot": {"innerConeAngle": ..., "outerConeAngle": ...} (radians)')
            spot = d.obj(L["spot"], f"{ptr}/spot")
            inner = d.number(spot.get("innerConeAngle", 0.0), f"{ptr}/spot/innerConeAngle", lo=0, hi=math.pi / 2)
            outer = d.number(spot.get("outerConeAngle", math.pi / 4), f"{ptr}/spot/outerConeAngle",
                             lo=0, hi=math.pi / 2, lo_open=True)
            if inner > outer:
                raise d.error(f"{ptr}/spot", f"innerConeAngle {inner:g} exceeds outerConeAngle {outer:g}",
                              "innerConeAngle <= outerConeAngle, in radians")
            out.append(SpotLight(position=(0, 0, 0), direction=(0, 0, -1), color=color, intensity=intensity,
                                 range=rng, outer_angle=math.degrees(outer), inner_angle=math.degrees(inner)))
    return out


def gltf_lights(path) -> list:
    """The ``KHR_lights_punctual`` light definitions of a file, checked, as photometria lights in
    the light's own frame (at the origin, pointing along −Z); [] when it has none."""
    d = read_gltf(path)
    return _light_definitions(d) or []


def _place_light(d: GltfDocument, light, M: np.ndarray, ptr: str):
    """``light`` (own frame) as seen through node matrix M, or None for a zero-scale node."""
    pos = M[:3, 3]
    if not np.all(np.isfinite(pos)) or np.abs(pos).max() > LIMIT:
        raise d.error(ptr, f"places its light at {pos.tolist()}, not a finite point", f"coordinates within {LIMIT:g}")
    if isinstance(light, PointLight):
        return replace(light, position=tuple(pos))
    direction = M[:3, :3] @ np.array([0.0, 0.0, -1.0])
    length = float(np.linalg.norm(direction))
    if not math.isfinite(length) or length < 1e-12:
        return None
    direction = tuple(direction / length)
    if isinstance(light, DirectionalLight):
        return replace(light, direction=direction)
    return replace(light, position=tuple(pos), direction=direction)


# ------------------------------------------------------------------------------- cameras

def _camera(d: GltfDocument, ci: int, M: np.ndarray, ptr: str):
    """(Camera, aspect ratio or None) of camera ``ci`` on a node with world matrix M."""
    cptr = f"/cameras/{ci}"
    c = d.item("cameras", ci)
    kind = c.get("type")
    if kind not in ("perspective", "orthographic"):
        raise d.error(f"{cptr}/type", f"= {_show(kind)} is not a camera type", '"perspective" or "orthographic"')
    if kind not in c:
        raise d.error(cptr, f'is a {kind} camera without a "{kind}" object', f'"{kind}": {{...}}')
    p = d.obj(c[kind], f"{cptr}/{kind}")
    eye = M[:3, 3]
    if not np.all(np.isfinite(eye)) or np.abs(eye).max() > LIMIT:
        raise d.error(ptr, f"places its camera at {eye.tolist()}, not a finite point", f"coordinates within {LIMIT:g}")
    f = M[:3, :3] @ np.array([0.0, 0.0, -1.0])
    up = M[:3, :3] @ np.array([0.0, 1.0, 0.0])
    fl = float(np.linalg.norm(f))
    if not math.isfinite(fl) or fl < 1e-12:
        raise d.error(ptr, "has a zero scale, so its camera has no view direction", "a camera node with non-zero scale")
    f = f / fl
    up = up - np.dot(up, f) * f
    ul = float(np.linalg.norm(up))
    if not math.isfinite(ul) or ul < 1e-9:
        raise d.error(ptr, "gives its camera no up direction (its +Y collapses onto the view direction)",
                      "a camera node with a rotation and scale that keep +Y and −Z apart")
    up = up / ul
    reach = max(1.0, float(np.abs(eye).max()))
    common = dict(position=tuple(eye), look_at=tuple(eye + f * reach), up=tuple(up))
    if kind == "perspective":
        yfov = d.number(p.get("yfov"), f"{cptr}/perspective/yfov", lo=0, hi=math.pi, lo_open=True, hi_open=True)
        aspect = None
        if "aspectRatio" in p:
            aspect = d.number(p["aspectRatio"], f"{cptr}/perspective/aspectRatio", lo=0, lo_open=True)
        return Camera(fov=math.degrees(yfov), **common), aspect
    xmag = d.number(p.get("xmag"), f"{cptr}/orthographic/xmag", lo=0, lo_open=True)
    ymag = d.number(p.get("ymag"), f"{cptr}/orthographic/ymag", lo=0, lo_open=True)
    return Camera(projection="orthographic", height=2.0 * ymag, **common), xmag / ymag


def image_size(width, height, aspect):
    """(width, height): the ones given, a missing one from the camera's aspect ratio (width/height,
    from a width of 640 when neither is given), else RenderSettings' defaults."""
    if width is not None and height is not None:
        return width, height
    if aspect is None:
        base = RenderSettings()
        return (base.width if width is None else width), (base.height if height is None else height)
    clamp = lambda x: int(min(MAX_SIZE, max(1, round(x))))  # noqa: E731
    if width is None and height is None:
        width = DEFAULT_WIDTH
    if height is None:
        return width, clamp(width / aspect)
    return clamp(height * aspect), height
